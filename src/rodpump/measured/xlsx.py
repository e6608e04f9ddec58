"""Excel ``.xlsx`` workbooks (openpyxl): every sheet that holds a table, read as text rows."""

from __future__ import annotations

import datetime as _dt
from pathlib import Path

from rodpump.errors import ParameterError
from rodpump.measured.base import ACCEPTED, _Table
from rodpump.measured.cells import _num
from rodpump.measured.meta import _QV
from rodpump.measured.text import _table_from_rows


def _cell_text(v) -> str:
    if v is None:
        return ""
    if isinstance(v, (_dt.datetime, _dt.date, _dt.time)):
        return v.isoformat()
    if isinstance(v, _dt.timedelta):
        return repr(v.total_seconds())
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _xlsx_tables(path: Path, name: str, single_ok: bool) -> list[tuple[str | None, _Table]]:
    """The tables of a workbook: one per sheet that holds one (labelled by the sheet when
    there are several)."""
    tabs = _xlsx_table(path, name, single_ok, every=True)
    if len(tabs) == 1:
        return [(None, tabs[0])]
    return [(f"sheet {t.meta['sheet']!r}", t) for t in tabs]


def _xlsx_table(path: Path, name: str, single_ok: bool, every: bool = False):
    try:
        import openpyxl
    except ImportError:  # pragma: no cover - a declared dependency
        raise ParameterError(f"{name} is an Excel file and openpyxl is not installed "
                             f"(pip install openpyxl), or save it as CSV") from None
    import io
    import warnings

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            wb = openpyxl.load_workbook(io.BytesIO(path.read_bytes()), read_only=True,
                                        data_only=True)
    except Exception as e:  # noqa: BLE001 - whatever a damaged workbook raises: one line
        raise ParameterError(f"{name} is not a readable .xlsx workbook ({type(e).__name__}); "
                             f"{ACCEPTED}") from None
    first_err = None
    found = []
    try:
        for ws in wb.worksheets:
            rows = []
            for k, r in enumerate(ws.iter_rows(values_only=True), start=1):
                if k > 200_000:
                    break
                cells = [_cell_text(v) for v in r]
                if not any(c.strip() for c in cells):
                    continue
                if cells[0].lstrip().startswith(("#", "//", "!")):
                    continue
                ne = [c for c in cells if c.strip()]
                # a two-cell "key, value" row is metadata: "SPM | 8.5", "Well: | X-9"
                kv = len(ne) == 2 and _num(ne[0], False) is None and (
                    ne[0].strip().endswith(":") or _QV.match(ne[1]) is not None)
                raw = f"{ne[0].rstrip(':')}: {ne[1]}" if kv else "\t".join(cells)
                rows.append((k, raw, cells))
            if not rows:
                continue
            try:
                t = _table_from_rows(rows, False, f"{name} sheet {ws.title!r}", single_ok)
            except ParameterError as e:
                first_err = first_err or e
                continue
            t.meta["format"] = "xlsx"
            t.meta["sheet"] = ws.title
            if not every:
                return t
            found.append(t)
    finally:
        wb.close()
    if found:
        return found
    if first_err is not None:
        raise first_err
    raise ParameterError(f"{name} is empty (no sheet holds a table)")
