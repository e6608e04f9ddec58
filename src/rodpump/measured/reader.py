"""The entry points: :func:`read_measured` (one record) and :func:`read_measured_all` (every
record of a file); the container is found from the file's content, not its name."""

from __future__ import annotations

import math
import re
from pathlib import Path

from rodpump.errors import ParameterError
from rodpump.measured.base import MAX_BYTES, Measured, _Table
from rodpump.measured.binary import _binary_tables
from rodpump.measured.columns import _apply_columns, _pick_columns
from rodpump.measured.interpret import _interpret
from rodpump.measured.jsonfile import _json_records
from rodpump.measured.layouts import _relabel, _wide_records
from rodpump.measured.text import _decode, _text_table
from rodpump.measured.xlsx import _xlsx_tables


def read_measured(path, *, source: str | None = None, units: str | None = None,
                  position_unit: str | None = None, load_unit: str | None = None,
                  time_unit: str | None = None, power_unit: str | None = None,
                  sample_rate_Hz: float | None = None, stroke_m: float | None = None,
                  what: str = "input", columns: dict | None = None) -> Measured:
    """Read a measured card or power curve (see the module docstring for what is accepted).

    Parameters
    ----------
    path : str or Path
    source : {"card", "power"} or None  What the file holds, when the header does not say.
    units : {"si", "field"} or None  Units of columns without a unit in their name.
    position_unit, load_unit, time_unit, power_unit : str, optional
        Units that override the file's (``"in"``, ``"lb"``, ``"ms"``, ``"kW"``; a position
        may also be ``"%"`` or ``"frac"`` of the stroke).
    sample_rate_Hz : float, optional  Sampling rate [Hz] of a record without a time column.
    stroke_m : float, optional  Stroke [m] of a card whose position is a fraction of it.
    what : str  Name of the input in error messages (``"CARD"``, ``"input"``).
    columns : dict, optional  Which column is which when the names do not say:
        ``{"position": 2, "load": "Kanal 3"}`` (1-based numbers or header names;
        :func:`parse_columns` reads ``"position=2,load=3"``).

    Returns
    -------
    Measured

    Raises
    ------
    ParameterError
        One line naming the file and what is wrong with it.
    """
    ms = read_measured_all(path, source=source, units=units, position_unit=position_unit,
                           load_unit=load_unit, time_unit=time_unit, power_unit=power_unit,
                           sample_rate_Hz=sample_rate_Hz, stroke_m=stroke_m, what=what,
                           errors="keep", columns=columns)
    ok = [m for m in ms if isinstance(m, Measured)]
    if not ok:
        raise ms[0]
    m = ok[-1]
    if len(ms) > 1:
        m.meta["records_in_file"] = len(ms)
        m.meta["record_used"] = f"the last ({m.meta.get('record')})"
    return m


def read_measured_all(path, *, source: str | None = None, units: str | None = None,
                      position_unit: str | None = None, load_unit: str | None = None,
                      time_unit: str | None = None, power_unit: str | None = None,
                      sample_rate_Hz: float | None = None, stroke_m: float | None = None,
                      what: str = "input", errors: str = "raise", both: bool = False,
                      columns: dict | None = None) -> list:
    """Every record of a file holding several cards (one card per row: ``x1..x200,
    y1..y200`` / ``pos_1..``, ``load_1..`` columns; card column pairs ``Card 1 Position,
    Card 1 Load, Card 2 Position ...``; a JSON list of card objects; sheets of a workbook),
    in file order, each with ``meta["record"]`` naming it; a file of one record gives a list
    of one.  Same parameters as :func:`read_measured` (which returns the last record);
    ``errors="keep"`` puts a record's :class:`ParameterError` in its place (attribute
    ``record``) instead of raising it; ``both=True`` (and no ``source``) gives a file holding
    a card and the motor power (time, position, load, power columns) as two records, the
    card and the power curve.

    Parameters
    ----------
    path, source, units, position_unit, load_unit, time_unit, power_unit, sample_rate_Hz,
    stroke_m, what, columns
        As :func:`read_measured` (``sample_rate_Hz`` [Hz], ``stroke_m`` [m]).
    errors : {"raise", "keep"}  A refused record raises, or stands in the list.
    both : bool  A card and a power curve from one table when it holds both.

    Returns
    -------
    list of Measured (or ParameterError with ``errors="keep"``), in file order.

    Raises
    ------
    ParameterError
        The file itself is refused (missing, too large, unreadable, an unknown container,
        a bad option value), or a record is with ``errors="raise"``.
    """
    if source not in (None, "card", "power"):
        raise ParameterError(f"--source = {source!r} is not one of card, power")
    if units not in (None, "si", "field"):
        raise ParameterError(f"--units = {units!r} is not one of si, field")
    for opt, v in (("--sample-rate", sample_rate_Hz), ("--stroke", stroke_m)):
        if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ParameterError(f"{opt} = {v!r} must be a positive number")
    p = Path(path)
    name = f"{what} {str(path)!r}"
    if p.is_dir():
        raise ParameterError(f"{name} is a directory, not a file")
    if not p.is_file():
        raise ParameterError(f"{name} does not exist")
    if p.stat().st_size > MAX_BYTES:
        raise ParameterError(f"{name} is {p.stat().st_size / 1e6:.0f} MB, outside the allowed "
                             f"size (<= {MAX_BYTES / 1e6:.0f} MB)")
    try:
        raw = p.read_bytes()
    except OSError as e:
        raise ParameterError(f"{name} cannot be read ({e.strerror or e})") from None
    single_ok = sample_rate_Hz is not None or source == "power"
    tables = _file_tables(p, raw, name)
    out: list = []
    if columns:
        tables = [(lab, tb if isinstance(tb, ParameterError) else _apply_columns(tb, columns,
                                                                                   name))
                  for lab, tb in tables]
    for label, table in tables:
        nm = name if label is None else f"{name} {label}"
        if isinstance(table, ParameterError):
            if errors == "raise":
                raise table
            table.record = label
            out.append(table)
            continue
        spare = _Table(table.header, table.data, dict(table.meta), table.first_line) \
            if both else None        # _interpret consumes the table's meta
        try:
            m = _interpret(table, nm, source, units, position_unit, load_unit, time_unit,
                           power_unit, sample_rate_Hz, stroke_m, single_ok)
        except ParameterError as e:
            if errors == "raise":
                raise
            e.record = label
            out.append(e)
            continue
        except (ValueError, FloatingPointError, ZeroDivisionError) as e:  # pragma: no cover
            raise ParameterError(f"{nm} cannot be read ({e})") from None
        if label is not None:
            m.meta["record"] = label
        out.append(m)
        if both and source is None and m.kind == "card" and table.header is not None \
                and "power" in _pick_columns(table.header)[0]:
            # a card and the motor power in one export: the power curve too
            try:
                mp = _interpret(spare, nm, "power", units, position_unit, load_unit,
                                time_unit, power_unit, sample_rate_Hz, stroke_m, single_ok)
            except ParameterError as e:
                mp = e
            lab = "power curve" if label is None else f"{label} power curve"
            m.meta["record"] = "card" if label is None else f"{label} card"
            if isinstance(mp, Measured):
                mp.meta["record"] = lab
            else:
                mp.record = lab
            out.append(mp)
    ok = [m for m in out if isinstance(m, Measured)]
    if ok and len(ok) < len(out):
        # sheets / records that are no card or power curve at all (an info sheet) are
        # dropped when others are
        out = [m for m in out if isinstance(m, Measured) or "cannot find the" not in str(m)]
    return out


def _file_tables(p: Path, raw: bytes, name: str) -> list:
    """The records of a file: ``[(label or None, _Table or ParameterError)]``.

    The container is found from the content, not the name: a ZIP holding ``xl/`` (or no
    ``.npy``) is a workbook, other ZIPs, ``.npy``, MATLAB 5 and Parquet magic are binary
    arrays, an OLE2 header is an old ``.xls`` (refused), text opening with ``{`` or ``[`` is
    JSON, any other text a delimited table.
    """
    if raw[:4] == b"PK\x03\x04" and b"xl/" in raw[:4096] or raw[:4] == b"PK\x03\x04" \
            and b".npy" not in raw[:4096]:
        return [r for lab, t in _xlsx_tables(p, name, True)
                for r in _relabel(lab, _wide_records(t))]
    if raw[:4] == b"PK\x03\x04" or raw[:6] == b"\x93NUMPY" \
            or raw[:10] == b"MATLAB 5.0" or raw[:4] == b"PAR1":
        return _binary_tables(p, raw, name)
    if raw[:8] == b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1":
        raise ParameterError(f"{name} is an old Excel .xls workbook: save it as .xlsx or CSV")
    text = _decode(raw, name)
    head = text.lstrip()[:200]
    if head[:1] == "{" or re.match(r"\[\s*(?:[\[{\]\d\-\"]|$)", head):
        tables = _json_records(text, name)
        if len(tables) == 1:
            if isinstance(tables[0][1], ParameterError):
                raise tables[0][1]
            tables = _wide_records(tables[0][1])
        return tables
    return _wide_records(_text_table(text, name, True))
