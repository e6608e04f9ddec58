"""Measured files at the edge: dynamometer cards and motor power curves as fields write them.

One reader for every command that takes a measured card or power curve (``rodpump diagnose
predict``, ``rodpump analyze``, the GUI's upload), so that they accept the same files and
refuse the same files with the same one-line messages.  The format is found from the
content, not the file name.

What a field file may look like (all of these are read):

* delimited text: comma, semicolon, tab or whitespace; a decimal comma with ``;``, tab or
  whitespace delimiters (``1,25;4567,8``) or in quoted cells; thousands separators in
  quoted cells (``"12,345.6"``); a trailing delimiter; UTF-8 (with or without BOM) or
  Latin-1/Windows-1252 text;
* JSON: an object of equal-length arrays (``{"position_in": [...], "load_lb": [...]}``,
  nested one level, e.g. ``{"well": "A", "card": {...}}``), a list of records
  (``[{"t_s": 0, "power_kW": 11.2}, ...]``), pandas' ``split`` layout (``columns`` +
  ``data``) or a list of ``[position, load]`` pairs; top-level scalars are metadata and a
  ``units`` object gives column units (``{"position": "in", "load": "lb"}``);
* Excel ``.xlsx`` (every sheet holding a table; read with openpyxl); NumPy ``.npy`` /
  ``.npz``, MATLAB ``.mat`` (scipy.io) and Parquet (pandas) files of named arrays;
* comment lines starting with ``#``, ``//`` or ``!``; ``key: value`` / ``key = value`` /
  ``key,value`` metadata lines before the table (``SPM``, ``Stroke: 86 in``, ``Period``,
  ``Sample rate: 100 Hz`` / ``Sampling interval: 10 ms``, ``Units: field``,
  ``Load unit: klb`` ... are used; all are kept in :attr:`Measured.meta`);
* a header row naming the columns, with or without units: ``position_m``,
  ``Position (in)``, ``POS_IN``, ``Polished Rod Position [ft]``, ``Displacement [m]``,
  ``x``, ``Load, lbs``, ``LOAD_KLB``, ``Force [kN]``, ``F``, ``PRL``, ``Time (s)``,
  ``t_ms``, ``Timestamp``, ``Power (kW)``, ``Crank angle [deg]``, ``Sample`` ...; surface
  (polished rod) columns are preferred to downhole/pump ones;
* or no header: two numeric columns (position and load for a card, time and power for a
  power curve: a strictly increasing first column is a time base), or three (time,
  position, load), a first column of sample numbers is skipped; one column of power with a
  sampling rate;
* the card written row-wise (``Position (in),0,1.2,...`` then ``Load (lb),...``);
* time as numbers or as date-times / times of day (``2024-03-01T12:00:00.125``,
  ``01.03.2024 12:00:00,125``, ``12:00:00.125``, ``00:07.5``); or a sample number with the
  sampling rate in a metadata line (or ``sample_rate_Hz=``);
* loads in N, kN, daN, lb, klb, kgf, tf; positions in m, cm, mm, in, ft or as a fraction /
  percent of the stroke (scaled by a ``Stroke`` line when there is one); power in W, kW,
  hp (negative power: regeneration, kept); time in s, ms, min;
* empty cells and ``nan`` / ``NA`` / ``null`` are missing samples (kept as NaN: the consumer
  decides what to do with them);
* a card record with more than one stroke (or a stroke and a bit): the last complete cycle,
  bottom to bottom, is the card (``meta["cycles_in_file"]``: the record's length in
  cycles).

Units: an override (``position_unit=`` ...) wins, then a unit in the column name, then a
metadata line, then ``units="field"`` (in, lb) / ``"si"`` (m, N); with no unit anywhere the
unit is guessed from physically possible values (a polished-rod stroke of 0.23-9 m, a
peak load of a few kN to a few MN; ranges up to 9 are m, 9-400 in, 400-12000
mm), a motor drawing more than 500 W, a sampling interval
below 0.5 s) and the guess is recorded: ``meta["units_guessed"]`` (e.g. ``"in, lb"``)
and a sentence in ``meta["notes"]``.  Everything returned is SI; every conversion goes
through :func:`rodpump.units.parse_quantity`.
"""

from __future__ import annotations

import csv
import datetime as _dt
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rodpump.errors import ParameterError
from rodpump.units import parse_quantity

MAX_BYTES = 50_000_000

ACCEPTED = ("accepted: CSV/TSV/text tables, JSON, .xlsx, .mat, .npy/.npz or Parquet with "
            "position and load columns (a card) or time and power columns (a power curve); "
            "see docs/diagnosis.md, 'Input files'")

#: column names (normalised: lower case, words joined by "_") -> quantity
_NAMES = {
    "position": ("position", "pos", "polished_rod_position", "surface_position", "displacement",
                 "disp", "stroke_position", "rod_position", "prp", "x", "s", "position_polished_rod",
                 "polished_rod_displacement", "surface_displacement", "dist", "distance",
                 "stroke", "travel", "depl", "displ", "desp", "dsp"),
    "load": ("load", "polished_rod_load", "surface_load", "force", "prl", "rod_load", "f",
             "weight", "wt", "load_polished_rod", "polished_rod_force", "surface_force",
             "pr_load", "tension", "dyn_load", "dynamometer_load", "ld", "load_cell"),
    "time": ("t", "time", "elapsed", "elapsed_time", "seconds", "sec", "timestamp",
             "datetime", "date_time", "time_stamp", "clock", "sample_time", "relative_time",
             "time_of_day"),
    "power": ("power", "p", "active_power", "motor_power", "input_power", "motor_active_power",
              "real_power", "pw", "kw", "p_motor", "motor_input_power", "electrical_power",
              "active_power_total", "p_active", "watts"),
    "angle": ("crank_angle", "angle", "theta", "crank", "crank_position"),
    "index": ("", "sample", "samples", "sample_no", "sample_number", "sample_nr", "sample_index",
              "n", "no", "nr", "num", "number", "index", "idx", "point", "pt", "pts", "k", "i",
              "point_no", "pt_no", "row", "record", "count"),
}
#: the same in a few languages of oilfield exports (accents folded: "posición" -> "posicion")
_NAMES_INTL = {
    "position": ("posicion", "desplazamiento", "carrera", "posicao", "deslocamento", "curso",
                 "weg", "hub", "deplacement", "course", "перемещение", "ход",
                 "положение", "位移", "冲程", "位置"),
    "load": ("carga", "fuerza", "last", "kraft", "charge", "effort", "нагрузка", "усилие",
             "载荷", "负荷", "荷载", "悬点载荷", "力"),
    "time": ("tiempo", "hora", "fecha_hora", "tempo", "zeit", "uhrzeit", "datum_zeit", "temps",
             "heure", "время", "时间", "时刻"),
    "power": ("potencia", "potencia_activa", "potencia_kw", "leistung", "wirkleistung",
              "puissance", "мощность", "功率", "有功功率"),
    "index": ("muestra", "punto", "ponto", "amostra", "punkt", "nr.", "точка", "序号", "点"),
}
for _q, _n in _NAMES_INTL.items():
    _NAMES[_q] = _NAMES[_q] + _n
#: words of columns that are no signal of the cycle (scalars, settings, counters)
_NOT_A_SIGNAL = {"factor", "counter", "count", "per", "spm", "limit", "setpoint", "avg", "mean",
                 "average", "peak", "max", "maximum", "minimum", "status", "flag", "alarm",
                 "rated", "nominal", "rating", "capacity", "target", "threshold", "rms"}
#: words marking a downhole (pump) card column: surface columns are preferred
_DOWNHOLE = {"pump", "downhole", "dh", "bottom", "plunger", "calculated", "calc"}
#: unit spellings seen in field files -> rodpump.units names ("frac" / "%": of the stroke)
_UNIT_ALIASES = {
    "m": "m", "meter": "m", "meters": "m", "metre": "m", "metres": "m", "mm": "mm", "cm": "cm",
    "in": "in", "inch": "in", "inches": "in", '"': "in", "ins": "in",
    "ft": "ft", "feet": "ft", "foot": "ft", "'": "ft",
    "n": "N", "newton": "N", "newtons": "N", "kn": "kN", "dan": "daN",
    "lb": "lb", "lbs": "lb", "lbf": "lb", "pound": "lb", "pounds": "lb", "#": "lb",
    "klb": "klb", "klbs": "klb", "kip": "klb", "kips": "klb", "klbf": "klb", "mlbs": "klb",
    "kgf": "kgf", "kg": "kgf", "kp": "kgf", "tf": "tf", "t": "tf", "tonf": "tf", "ton": "tf",
    "tonnes": "tf", "tonne": "tf",
    "s": "s", "sec": "s", "secs": "s", "second": "s", "seconds": "s", "ms": "ms", "msec": "ms",
    "min": "min", "h": "h",
    "w": "W", "kw": "kW", "hp": "hp", "watt": "W", "watts": "W",
    "rad": "rad", "deg": "deg", "degree": "deg", "degrees": "deg", "°": "deg",
    "%": "%", "pct": "%", "percent": "%", "%_stroke": "%", "%_of_stroke": "%",
    "frac": "frac", "fraction": "frac", "norm": "frac", "normalized": "frac",
    "normalised": "frac", "pu": "frac", "p.u.": "frac", "-": "frac",
    "hz": "Hz", "khz": "kHz",
    # Cyrillic and Chinese spellings
    "м": "m", "мм": "mm", "см": "cm", "дюйм": "in", "н": "N", "кн": "kN", "дан": "daN",
    "кгс": "kgf", "тс": "tf", "т": "tf", "с": "s", "сек": "s", "мс": "ms", "мин": "min",
    "вт": "W", "квт": "kW", "лс": "hp", "米": "m", "毫米": "mm", "厘米": "cm", "牛": "N",
    "千牛": "kN", "吨": "tf", "秒": "s", "毫秒": "ms", "分": "min", "瓦": "W",
    "千瓦": "kW", "度": "deg",
}
_DIM = {"position": "m", "load": "N", "time": "s", "power": "W", "angle": "rad"}
_META = re.compile(r"^\s*([A-Za-z][A-Za-z0-9_ ./()\[\]#%-]*?)\s*[:=]\s*(.*?)\s*[,;\t]*\s*$")
_KEYVAL = re.compile(r"^\s*[A-Za-z][\w .()\[\]/#%-]*?\s*(?:=|:\s)")
_MISSING = ("", "nan", "na", "n/a", "null", "none", "-", "--", "#n/a", "nil", "?")
_TS = re.compile(
    r"^(?:(?:(\d{4})[-/.](\d{1,2})[-/.](\d{1,2})|(\d{1,2})[./](\d{1,2})[./](\d{4}))[T ]?)?"
    r"(\d{1,4}):(\d{2})(?::(\d{2}))?(?:[.,](\d+))?\s*([AaPp][Mm])?\s*(Z|[+-]\d{2}:?\d{2})?$")
_THOUSANDS = re.compile(r"^[-+]?\d{1,3}(,\d{3})+(\.\d*)?$")
_THOUSANDS_DC = re.compile(r"^[-+]?\d{1,3}(\.\d{3})+(,\d*)?$")


@dataclass(frozen=True)
class Measured:
    """A measured card or power curve, SI.

    Attributes
    ----------
    kind : {"card", "power"}
    position_m, load_N : ndarray or None  Card samples [m], [N] (``meta["position_normalised"]``:
        position as a fraction of an unknown stroke [-]).
    t_s : ndarray or None  Time of each sample [s] (cards may have one too).
    power_W : ndarray or None  Motor active power [W] (negative: regeneration).
    crank_angle_rad : ndarray or None  [rad].
    meta : dict  Format, columns, units found or guessed (``units``, ``units_guessed``,
        ``notes``), metadata lines (``spm``, ``stroke_m``, ``sample_rate_Hz`` ...).
    """
    kind: str
    position_m: np.ndarray | None = None
    load_N: np.ndarray | None = None
    t_s: np.ndarray | None = None
    power_W: np.ndarray | None = None
    crank_angle_rad: np.ndarray | None = None
    meta: dict = field(default_factory=dict)

    @property
    def units_note(self) -> str | None:
        """``"units guessed: in, lb"`` when a unit was guessed, else None."""
        g = self.meta.get("units_guessed")
        return f"units guessed: {g}" if g else None


# ---------------------------------------------------------------------------------------
# units
# ---------------------------------------------------------------------------------------
def canonical_unit(unit: str | None) -> str | None:
    """A unit as written in a file (``"lbs"``, ``"KN"``, ``"inches"``) -> its
    :mod:`rodpump.units` name (``"lb"``, ``"kN"``, ``"in"``), or ``"%"`` / ``"frac"``
    (of the stroke); unknown spellings are returned stripped."""
    if unit is None:
        return None
    u = unit.strip().strip(".")
    low = re.sub(r"\s+", "_", u.lower())
    if low in _UNIT_ALIASES:
        return _UNIT_ALIASES[low]
    if u.lower().rstrip(".") in _UNIT_ALIASES:
        return _UNIT_ALIASES[u.lower().rstrip(".")]
    return u


_MULT = re.compile(r"^(?:x\s*)?(\d+(?:\.\d*)?(?:[eE]\d+)?)\s*\*?\s*([^\d\s].*)$|"
                   r"^([^\d\s].*?)\s*[x*]\s*(\d+(?:\.\d*)?(?:[eE]\d+)?)$")


def _factor(unit: str, dim: str, what: str) -> float:
    """SI factor of ``unit`` for dimension ``dim`` (through :func:`parse_quantity`); a
    multiplier is allowed: ``1000 lb``, ``x1000 lbs``, ``lbs x 1000``, ``10^3 lb``."""
    m = _MULT.match(str(unit).strip().replace("10^3", "1000").replace("10³", "1000"))
    if m:
        k, rest = (m.group(1), m.group(2)) if m.group(1) else (m.group(4), m.group(3))
        return float(k) * _factor(rest, dim, what)
    u = canonical_unit(unit)
    if u in ("%", "frac"):
        raise ParameterError(f"{what}: unit '{unit}' is a fraction, expected a {dim} unit")
    try:
        return parse_quantity(f"1 {u}", what, dim)
    except ParameterError as e:
        if "unknown unit" in str(e):
            hint = ("; kVA/VA is apparent power, the diagnosis needs active power (W)"
                    if str(u).lower().endswith("va") else "")
            raise ParameterError(f"{what}: unknown unit '{unit}' (known: "
                                 f"{', '.join(_KNOWN[dim])}{hint})") from None
        m = re.search(r"is a (\S+) unit", str(e))
        raise ParameterError(f"{what}: unit '{unit}' is a {m.group(1) if m else 'different'} "
                             f"unit, expected a {dim} unit") from None


_KNOWN = {"m": ("m", "cm", "mm", "in", "ft", "% or fraction of the stroke"),
          "N": ("N", "kN", "daN", "lb", "klb", "kgf", "tf"),
          "s": ("s", "ms", "min", "h"), "W": ("W", "kW", "hp"), "rad": ("rad", "deg"),
          "Hz": ("Hz",)}


def _fold(s: str) -> str:
    """Latin accents off (``"posición"`` -> ``"posicion"``); other scripts kept."""
    import unicodedata

    return "".join(c for c in unicodedata.normalize("NFKD", s)
                   if not unicodedata.combining(c))


def split_column_name(col: str) -> tuple[str, str | None]:
    """``'Position (in)'`` -> ``('position', 'in')``; ``'load_lb'`` -> ``('load', 'lb')``;
    ``'Load, lbs'`` -> ``('load', 'lbs')``; ``'PRL'`` -> ``('prl', None)``."""
    c = str(col).strip().strip('"').strip("'").strip()
    m = re.match(r"^(.*?)\s*[\[(]\s*([^\])]*?)\s*[\])]\s*$", c)
    if m:
        base, unit = m.group(1), m.group(2) or None
    else:
        m = re.match(r"^(.*?)\s*,\s*(\S+)\s*$", c) or re.match(r"^(.*?)\s+in\s+(\S+)\s*$", c)
        if m:
            base, unit = m.group(1), m.group(2)
        else:
            base, unit = c, None
    if unit is None:
        m = re.match(r"^(.*?[A-Za-z])\s*(%)$", base)   # "Position %"
        if m:
            base, unit = m.group(1), "%"
    base = re.sub(r"(?<=[a-z])(?=[A-Z][a-z])", "_", base)     # camelCase: SurfacePosition
    norm = re.sub(r"[^\w°#%]+", "_", _fold(base.lower())).strip("_")
    if norm == "#":
        return "", None
    if unit is None:
        # a unit suffix: position_in, load_lbs, t_ms, "position in"
        parts = norm.split("_")
        if len(parts) > 1 and parts[-1] in _UNIT_ALIASES:
            return "_".join(parts[:-1]), parts[-1]
    return norm, unit


def _quantity_of(base: str) -> str | None:
    for q, names in _NAMES.items():
        if base in names:
            return q
    # longer names containing a known word: "polished_rod_load_lbs", "motor_power_kw"
    words = set(base.split("_"))
    for q in ("load", "position", "power", "time", "angle"):
        if any(n in words for n in _NAMES[q] if len(n) > 2):
            return q
    for q in ("load", "position", "power", "time"):
        # scripts written without spaces: "悬点位移" (polished-rod displacement)
        if any(n in base for n in _NAMES[q] if len(n) >= 2 and not n.isascii()
               and not n.isalpha() or (len(n) >= 2 and ord(n[0]) > 0x2e80 and n in base)):
            return q
    if words & {"sample", "index", "point"}:
        return "index"
    # per-phase and total powers: "p_l1", "power_phase_a", "pb", "p_total", "total_kw"
    m = re.fullmatch(r"(.+?)_(?:phase_)?(l[123]|[abc123])", base) or \
        re.fullmatch(r"(p)([abc123])", base)
    if m and m.group(1) in _NAMES["power"]:
        return "power"
    rest = "_".join(w for w in base.split("_") if w not in ("total", "sum", "tot", "3ph",
                                                            "three", "phase", "3"))
    if rest != base and rest in _NAMES["power"]:
        return "power"
    return None


# ---------------------------------------------------------------------------------------
# cells
# ---------------------------------------------------------------------------------------
def _timestamp(s: str) -> float | None:
    """Seconds of a date-time / time-of-day cell (absolute, for differences), else None."""
    m = _TS.match(s)
    if not m:
        return None
    y, mo, d, d2, mo2, y2, hh, mi, ss, frac, ampm, tz = m.groups()
    try:
        if y:
            day = _dt.date(int(y), int(mo), int(d)).toordinal()
        elif y2:
            day = _dt.date(int(y2), int(mo2), int(d2)).toordinal()
        else:
            day = 0
    except ValueError:
        return None
    h, mn = int(hh), int(mi)
    if ss is None and frac is not None and not y and not y2:
        sec = mn + float("0." + frac)       # "07:12.5": minutes and seconds
        h, mn = 0, h
    else:
        sec = (int(ss) if ss is not None else 0) + (float("0." + frac) if frac else 0.0)
    if ampm:
        if not 1 <= h <= 12:
            return None
        h = h % 12 + (12 if ampm.lower() == "pm" else 0)
    if (h > 23 and (y or y2 or ampm)) or mn > 59 or sec >= 61:
        return None             # (hours above 23 without a date: an elapsed time)
    off = 0.0
    if tz and tz != "Z":
        t = tz.replace(":", "")
        off = (1 if t[0] == "+" else -1) * (int(t[1:3]) * 3600 + int(t[3:5]) * 60)
    return day * 86400.0 + h * 3600.0 + mn * 60.0 + sec - off


def _num(c, decimal_comma: bool) -> float | None:
    """float of a cell; None if it is not a number; NaN if it is a missing sample;
    a date-time / time of day gives seconds (see :func:`_timestamp`)."""
    if isinstance(c, (int, float)) and not isinstance(c, bool):
        return float(c)
    if type(c) is str and "_" not in c:    # the common case first: a plain number
        try:
            v = float(c.replace(",", ".") if decimal_comma and "." not in c else c)
            if v - v == 0:
                return v
        except ValueError:
            pass
    s = str(c).strip().strip('"').strip()
    if s.lower() in _MISSING:
        return math.nan
    if s.endswith("%") and len(s) > 1:     # "42.5 %" (a position as percent of the stroke)
        s = s[:-1].strip()
    t = s
    if decimal_comma:
        if _THOUSANDS_DC.match(t):
            t = t.replace(".", "")
        t = t.replace(",", ".")
    elif _THOUSANDS.match(t):
        t = t.replace(",", "")
    try:
        v = float(t)
    except ValueError:
        return _timestamp(s) if ":" in s else None
    if math.isinf(v) and t.lower().strip("+-") not in ("inf", "infinity"):
        return None
    return v


def _is_timestamp(c) -> bool:
    s = str(c).strip().strip('"').strip()
    return ":" in s and _timestamp(s) is not None


def _join_datetime(line: str) -> str:
    """Whitespace-delimited lines: keep ``2024-03-01 12:00:00`` and ``1:02:03 PM`` one cell."""
    line = re.sub(r"(\d{4}-\d{1,2}-\d{1,2}|\d{1,2}[./]\d{1,2}[./]\d{4}) +(?=\d{1,2}:\d{2})",
                  r"\1T", line)
    return re.sub(r"(\d:\d{2}(?:[.,]\d+)?) +([AaPp][Mm])\b", r"\1\2", line)


def _cells(line: str, delim: str | None) -> list[str]:
    if delim is None:
        return _join_datetime(line).split()
    try:
        return next(csv.reader([line], delimiter=delim))
    except (csv.Error, StopIteration):
        return line.split(delim)


def _sniff(lines: list[str]) -> tuple[str | None, bool]:
    """Delimiter and decimal-comma flag: the choice under which most of the file's last
    lines (the table) are rows of at least two numbers of one width (or one number a row);
    rows with a text cell (a well-name column) count only when no choice gives rows of
    numbers alone."""
    tail = lines[-30:]
    split = {d: [_cells(ln, d) for ln in tail] for d in (",", ";", "\t", None)}

    def best_for(strict):
        best, best_score = (None, False), (-1, -1, 0, 0)
        for d in (",", ";", "\t", None):
            comma = d != "," and any("," in c for cells in split[d] for c in cells)
            for dec in (False, True):
                widths = []
                for cells in split[d]:
                    while len(cells) > 1 and not cells[-1].strip():
                        cells = cells[:-1]     # a trailing delimiter
                    nums = [v for v in (_num(c, dec) for c in cells) if v is not None]
                    ok = len(nums) == len(cells) if strict else \
                        2 * len(nums) >= len(cells) + (len(cells) > 1)
                    if cells and ok and any(not math.isnan(v) for v in nums):
                        widths.append(len(cells))
                if not widths:
                    continue
                mode = max(sorted(set(widths), reverse=True), key=widths.count)
                # a comma inside cells: decimal when ',' is not the delimiter, else thousands
                pref = 1 if dec == comma else 0
                score = (widths.count(mode) if mode >= 2 else 0, widths.count(mode), pref,
                         1 if d is not None else 0)
                if score > best_score:
                    best, best_score = (d, dec), score
        return best, best_score

    best, sc = best_for(True)
    rbest, rsc = best_for(False)
    if sc[1] < 0 or rsc[0] > max(2, 2 * sc[0]):
        best, sc = rbest, rsc
    if sc[1] < 0:  # no numeric table: the most frequent delimiter (for the message)
        counts = {d: sum(ln.count(d) for ln in tail) for d in (",", ";", "\t")}
        d = max(counts, key=counts.get)
        best = (d if counts[d] else None, False)
    return best


# ---------------------------------------------------------------------------------------
# file formats -> (header or None, data [n, width], meta)
# ---------------------------------------------------------------------------------------
@dataclass
class _Table:
    header: list[str] | None
    data: np.ndarray
    meta: dict
    first_line: int = 1       # file line of the first data row (messages)


def _decode(raw: bytes, name: str) -> str:
    if raw[:2] in (b"\xff\xfe", b"\xfe\xff"):
        try:
            return raw.decode("utf-16")
        except UnicodeDecodeError:
            raise ParameterError(f"{name} is not a text (CSV) file; {ACCEPTED}") from None
    if b"\x00" in raw[:4096]:
        raise ParameterError(f"{name} is not a text (CSV) file; {ACCEPTED}")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        text = raw.decode("cp1252", errors="replace")
        if text.count("\ufffd") > max(3, len(text) // 100):
            raise ParameterError(f"{name} is not a text (CSV) file; {ACCEPTED}") from None
        return text


def _row_is_numeric(cells, dec) -> bool:
    vals = [_num(c, dec) for c in cells]
    return bool(vals) and all(v is not None for v in vals) and not all(math.isnan(v) for v in vals)


def _table_from_rows(rows: list[tuple[int, str, list]], dec: bool, name: str,
                     single_ok: bool) -> _Table:
    """The table in a list of (line number, raw line, cells) rows: metadata rows, the
    header, the first run of numeric rows (a later table or trailer is ignored)."""
    transposed = _transposed(rows, dec)
    if transposed is not None:
        return transposed
    rows, text_cols, text_vals = _blank_text_columns(rows, dec)
    start = None
    min_w = 1 if single_ok else 2
    for i, (_, _, cells) in enumerate(rows):
        if len(cells) >= min_w and _row_is_numeric(cells, dec):
            # a lone number after a text line is a metadata value only if more follow
            if len(cells) == 1 and not (i + 1 < len(rows) and len(rows[i + 1][2]) == 1
                                        and _row_is_numeric(rows[i + 1][2], dec)):
                continue
            start = i
            break
    if start is None:
        for k, _, cells in rows[1:]:
            if len(cells) >= 2 and any(_num(c, dec) is not None and not math.isnan(_num(c, dec))
                                       for c in cells):
                j = next(i for i, c in enumerate(cells) if _num(c, dec) is None)
                raise ParameterError(f"{name} line {k}, column {j + 1}: "
                                     f"{str(cells[j]).strip()!r} is not a number")
        raise ParameterError(f"{name} has no rows of numbers (expected columns such as "
                             f"position_m, load_N or t_s, power_W; {ACCEPTED})")
    meta: dict = {}
    width0 = len(rows[start][2])
    header = None
    pre = rows[:start]
    # the header: the last row before the table with as many cells as the table and no
    # number (one fewer when the table's rows end with an empty cell: a trailing delimiter)
    need = width0 - 1 if width0 >= 2 and not str(rows[start][2][-1]).strip() else width0
    for i, (_k, raw, cells) in reversed(list(enumerate(pre))):
        if (len(cells) >= max(need, 1) or (i == len(pre) - 1 and len(cells) >= 2)) \
                and not any(_num(c, dec) is not None and not math.isnan(_num(c, dec))
                            for c in cells if str(c).strip()) \
                and not str(cells[0]).strip().endswith(":") \
                and not (len(cells) == 1 and _META.match(raw)) \
                and not _KEYVAL.match(raw):
            header = [str(c).strip() for c in cells]
            break
    units_row = None
    if header is not None and all(_is_unit_token(c) for c in header) \
            and any(str(c).strip() for c in header):
        # a row of units under the names ("Position,Load" / "in,lb"): merge the two
        units_row = header
        idx = next(i for i in range(len(pre) - 1, -1, -1)
                   if [str(c).strip() for c in pre[i][2]] == units_row)
        names = pre[idx - 1][2] if idx >= 1 else None
        if names is not None and len(names) >= 2 and not _row_is_numeric(names, dec):
            header = [f"{str(nm).strip()} [{str(u).strip().strip('[]()')}]"
                      if str(u).strip() and split_column_name(str(nm))[1] is None
                      else str(nm).strip()
                      for nm, u in zip(list(names) + [""] * (len(units_row) - len(names)),
                                       units_row, strict=False)]
            meta["units_row"] = True
        else:
            header = None
    for _k, raw, cells in pre:
        if header is not None and [str(c).strip() for c in cells] in (header, units_row):
            continue
        if meta.get("units_row") and _META.match(raw) is None and len(cells) >= 2 \
                and not str(cells[0]).strip().endswith(":") \
                and [str(c).strip().split(" [")[0] for c in cells] == \
                [h.split(" [")[0] for h in header]:
            continue
        m = _META.match(raw)
        if m:
            _keep_meta(meta, m.group(1), m.group(2))
        elif len(cells) >= 2 and str(cells[0]).strip():
            _keep_meta(meta, str(cells[0]).strip().rstrip(":"), str(cells[1]).strip())
    width = len(header) if header else width0
    if not text_cols and len(rows) - start > 200:
        fast = _fast_block(rows[start:], dec, width)
        if fast is not None:
            return _Table(header, fast, {**meta, "_ts_cols": set()}, rows[start][0])
    body = []
    end = len(rows)
    for i in range(start, len(rows)):
        k, raw, cells = rows[i]
        vals = [_num(c, dec) for c in cells]
        if not any(v is not None and not math.isnan(v) for v in vals):
            # a text row: the end of the table (a trailer, or a second table: ignored)
            end = i
            break
        body.append((k, cells, vals))
    if text_cols and header:
        # text under a quantity's name is a bad cell, not a label column
        for i, j in enumerate(text_cols):
            q = _quantity_of(split_column_name(header[j])[0]) if j < len(header) else None
            if q in ("position", "load", "time", "power", "angle"):
                k0 = next(k for k, _, _ in body if k in text_vals)
                raise ParameterError(f"{name} line {k0}, column {j + 1}: "
                                     f"{text_vals[k0][i]!r} is not a number")
    later = sum(1 for _, _, c in rows[end:] if _row_is_numeric(c, dec))
    if later:
        meta["tables_in_file"] = "more than one; the first was read"
        # a downhole (pump) card first and the surface card after it: the surface card
        nxt = next((i for i in range(end, len(rows)) if _row_is_numeric(rows[i][2], dec)),
                   None)
        before = " ".join(r[1] for r in rows[max(0, start - 3):start]).lower()
        between = " ".join(r[1] for r in rows[end:nxt]).lower() if nxt else ""
        if nxt and re.search(r"downhole|pump|plunger|calculated", before) \
                and re.search(r"surface|polished", between) \
                and not re.search(r"downhole|pump|plunger", between):
            t2 = _table_from_rows(rows[end:], dec, name, single_ok)
            t2.meta = {**meta, **t2.meta,
                       "tables_in_file": "more than one; the surface card was read"}
            return t2
    width = len(header) if header else width0
    wide = sum(1 for _, c, _ in body if len(c) > width and any(str(x).strip() for x in c[width:]))
    if header and wide > len(body) / 2:
        raise ParameterError(f"{name}: the rows have more cells than the header names "
                             f"({max(len(c) for _, c, _ in body)} > {width}; a decimal comma "
                             f"with ',' between columns? use ';' or tab between columns)")
    data = np.full((len(body), width), np.nan)
    for i, (k, cells, vals) in enumerate(body):
        if len(cells) < width:
            raise ParameterError(f"{name} line {k}: {len(cells)} columns, expected {width}")
        for j in range(width):
            v = vals[j]
            if v is None:
                raise ParameterError(f"{name} line {k}, column {j + 1}: "
                                     f"{str(cells[j]).strip()!r} is not a number")
            data[i, j] = v
    meta["_ts_cols"] = {j for j in range(width) if _is_timestamp(body[0][1][j])}
    meta["_pct_cols"] = {j for j in range(width) if str(body[0][1][j]).strip().endswith("%")}
    if text_cols:
        data = _select_group(data, [text_vals.get(k) for k, _, _ in body], text_cols, header,
                             meta)
    return _Table(header, data, meta, rows[start][0])


def _fast_block(rows, dec, width):
    """The table's numbers in one numpy conversion when every row from the first is plain
    numbers of one width (the usual large file); None otherwise (the checked slow path
    then names any bad cell)."""
    cells = [c for _, _, c in rows]
    if len({len(c) for c in cells}) != 1 or len(cells[0]) != width:
        return None
    if dec:
        cells = [[x.replace(",", ".") for x in c] for c in cells]
    try:
        a = np.array(cells, dtype=float)
    except (ValueError, TypeError):
        return None
    if np.isinf(a).any():
        return None
    return a


def _blank_text_columns(rows, dec):
    """Columns of the table that hold text (a well name, a card type, a date, a status):
    their cells are blanked in the table's rows (so the numbers are read) and returned per
    line, for :func:`_select_group`."""
    stats, raws = {}, {}
    step = max(1, len(rows) // 3000)       # a sample of the rows tells the column types
    for _, _, cells in rows[::step]:
        vals = [_num(c, dec) for c in cells]
        if any(v is not None and not math.isnan(v) for v in vals):
            stats.setdefault(len(cells), []).append(vals)
            raws.setdefault(len(cells), []).append(cells)
    if not stats:
        return rows, [], {}
    w = max(stats, key=lambda k: len(stats[k]))
    grid = stats[w]
    # the names above the table (to keep a column named as the time out of the keys)
    names = None
    for _, _, cells in rows:
        if len(cells) == w and not any(_num(c, dec) is not None and not math.isnan(_num(c, dec))
                                       for c in cells):
            names = cells
        elif len(cells) == w:
            break
    text = []
    for j in range(w):
        n_num = sum(1 for r in grid if r[j] is not None and not math.isnan(r[j]))
        n_txt = sum(1 for r in grid if r[j] is None)
        if n_txt > max(1, n_num) and n_txt >= 0.5 * len(grid):
            text.append(j)
        elif len(grid) >= 8 and _is_timestamp(raws[w][0][j]) \
                and len({r[j] for r in grid}) <= len(grid) / 8 \
                and not (names and _quantity_of(split_column_name(str(names[j]))[0]) == "time"):
            text.append(j)            # a card's date-time repeated on its rows: a record key
    if not text or w - len(text) < 1:
        return rows, [], {}
    out, vals = [], {}
    for k, raw, cells in rows:
        if len(cells) == w:
            nums = [_num(c, dec) for i, c in enumerate(cells) if i not in text]
            if any(v is not None and not math.isnan(v) for v in nums):
                vals[k] = tuple(str(cells[j]).strip() for j in text)
                cells = ["" if i in text else c for i, c in enumerate(cells)]
        out.append((k, raw, cells))
    return out, text, vals


def _select_group(data, keys, text_cols, header, meta):
    """A table whose text columns change along it holds several records (cards of several
    dates, a surface and a downhole card): the surface one if they are labelled so, else
    the last one.  Constant text columns are kept in ``meta["text_columns"]``."""
    names = [(header[j] if header and j < len(header) and header[j] else f"column {j + 1}")
             for j in text_cols]
    keys = [k if k is not None else ("",) * len(text_cols) for k in keys]
    const = {n: keys[0][i] for i, n in enumerate(names) if len({k[i] for k in keys}) == 1}
    if const:
        meta["text_columns"] = const
    if len(set(keys)) == 1:
        return data
    runs = []                         # (key, start, stop) of consecutive equal keys
    for i, k in enumerate(keys):
        if runs and runs[-1][0] == k:
            runs[-1][2] = i + 1
        else:
            runs.append([k, i, i + 1])
    if len(runs) > 200 or max(r[2] - r[1] for r in runs) < 4:
        return data                   # a text column that changes every row: not records
    pick = runs[-1]
    low = [" ".join(r[0]).lower() for r in runs]
    if any(w in t for t in low for w in ("downhole", "pump", "dh")):
        surf = [r for r, t in zip(runs, low, strict=True) if "surface" in t
                or not any(w in t for w in ("downhole", "pump", "dh"))]
        if surf:
            pick = surf[-1]
    meta["records_in_file"] = len(runs)
    meta["record_used"] = ", ".join(f"{n} = {v}" for n, v in zip(names, pick[0], strict=True)
                                    if n not in const)
    return data[pick[1]:pick[2]]


_UNIT_CANON = {"m", "cm", "mm", "in", "ft", "N", "kN", "daN", "lb", "klb", "kgf", "tf", "s",
               "ms", "min", "h", "W", "kW", "hp", "rad", "deg", "%", "frac", "Hz"}


def _is_unit_token(c) -> bool:
    """A cell of a units row: ``in``, ``[lb]``, ``(kW)``, ``lbs``, or empty."""
    t = str(c).strip().strip('"')
    if not t:
        return True
    t = t.strip("[]()").strip()
    return canonical_unit(t) in _UNIT_CANON and t not in ("-", "1")


def _transposed(rows, dec) -> _Table | None:
    """A card written row-wise: ``Position (in),0,1.2,...`` / ``Load (lb),12000,...``."""
    found = []
    for k, _raw, cells in rows:
        if len(cells) >= 17 and _num(cells[0], dec) is None and str(cells[0]).strip() \
                and all(_num(c, dec) is not None for c in cells[1:]):
            base, _ = split_column_name(str(cells[0]))
            if _quantity_of(base) in ("position", "load", "time", "power", "angle"):
                found.append((k, cells))
    if len(found) < 2:
        return None
    n = min(len(c) - 1 for _, c in found)
    header = [str(c[0]).strip() for _, c in found]
    data = np.array([[_num(x, dec) for x in c[1:n + 1]] for _, c in found], dtype=float).T
    meta: dict = {"layout": "row-wise (one row per quantity)"}
    keys = {k for k, _ in found}
    for k, raw, cells in rows:
        if k in keys:
            continue
        m = _META.match(raw)
        if m:
            _keep_meta(meta, m.group(1), m.group(2))
        elif len(cells) >= 2:
            _keep_meta(meta, str(cells[0]).strip().rstrip(":"), str(cells[1]).strip())
    return _Table(header, data, meta, found[0][0])


def _split_header(cells: list[str], line: str, width: int) -> list[str]:
    """A whitespace-delimited header whose names hold spaces (``Position (in)  Load (lb)``)."""
    if len(cells) == width:
        return cells
    two = [c for c in re.split(r"\s{2,}|\t", line.strip()) if c]
    if len(two) == width:
        return two
    merged: list[str] = []
    for c in cells:     # "(in)" / "[lb]" belong to the name before them
        if merged and re.match(r"^[\[(].*[\])]$", c):
            merged[-1] += " " + c
        else:
            merged.append(c)
    if len(merged) != width:
        # "Pos in Load lbs": bare unit words belong to the name before them
        m2: list[str] = []
        for c in cells:
            if m2 and canonical_unit(c) in _UNIT_CANON and c.lower() not in ("t", "s", "x"):
                m2[-1] += f" ({c})"
            else:
                m2.append(c)
        if len(m2) == width:
            return m2
    return merged


def _text_table(text: str, name: str, single_ok: bool) -> _Table:
    rows_raw = [(k, ln) for k, ln in enumerate(text.splitlines(), start=1)
                if ln.strip() and not ln.lstrip().startswith(("#", "//", "!"))]
    if not rows_raw:
        raise ParameterError(f"{name} is empty")
    delim, dec = _sniff([ln for _, ln in rows_raw])
    parsed = None
    if delim is not None:
        try:      # one csv reader for the whole file (per line when a quote spans lines)
            parsed = list(csv.reader([ln for _, ln in rows_raw], delimiter=delim))
        except csv.Error:
            parsed = None
        if parsed is not None and len(parsed) != len(rows_raw):
            parsed = None
    if parsed is None:
        parsed = [_cells(ln, delim) for _, ln in rows_raw]
    rows = [(k, ln, c) for (k, ln), c in zip(rows_raw, parsed, strict=True)]
    if delim is None:
        # header names with spaces: re-split non-numeric rows against the table width
        def mostly(c):     # numbers in at least half the cells (a text column allowed)
            v = [_num(x, dec) for x in c]
            return 2 * sum(x is not None for x in v) >= len(c) + (len(c) > 1) \
                and any(x is not None and not math.isnan(x) for x in v)

        nums = [len(c) for _, _, c in rows if mostly(c)]
        if nums:
            w = max(set(nums), key=nums.count)
            rows = [(k, ln, c if mostly(c) else _split_header(c, ln, w))
                    for k, ln, c in rows]
    t = _table_from_rows(rows, dec, name, single_ok)
    # comment lines before the table: "# SPM: 8" metadata, and a commented header
    # ("# t_s,power_W", as numpy.savetxt writes it) when the table has none
    comments = [(k, ln.lstrip().lstrip("#/!").strip())
                for k, ln in enumerate(text.splitlines(), start=1)
                if k < t.first_line and ln.lstrip().startswith(("#", "//", "!"))]
    extra: dict = {}
    for _, c in comments:
        m = _META.match(c)
        if m:
            _keep_meta(extra, m.group(1), m.group(2))
    for key, v in extra.items():
        t.meta.setdefault(key, v)
    if t.header is None and comments:
        c = comments[-1][1]
        cells = [x.strip() for x in (_split_header(_cells(c, delim), c, t.data.shape[1])
                                     if delim is None else _cells(c, delim))]
        if len(cells) == t.data.shape[1] and not _META.match(c) \
                and any(_quantity_of(split_column_name(x)[0]) for x in cells):
            t.header = cells
            t.meta["header_from_comment"] = True
    t.meta["format"] = "text"
    t.meta["delimiter"] = {",": "comma", ";": "semicolon", "\t": "tab", None: "whitespace"}[delim]
    if dec:
        t.meta["decimal_comma"] = True
    return t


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


def _json_records(text: str, name: str) -> list[tuple[str | None, _Table]]:
    """The tables of a JSON file: one, or one per card of a list of card objects
    (``[{"position": [...], "load": [...]}, ...]`` or ``{"cards": [...]}``)."""
    try:
        obj = json.loads(text)
    except (ValueError, RecursionError) as e:
        raise ParameterError(f"{name} is not valid JSON ({str(e).splitlines()[0][:80]})") \
            from None

    def is_card_list(v):
        return isinstance(v, list) and v and all(
            isinstance(r, dict) and any(isinstance(x, list) and len(x) >= 2 for x in r.values())
            for r in v)

    lst, top = None, {}
    if is_card_list(obj):
        lst = obj
    elif isinstance(obj, dict):
        keys = [k for k, v in obj.items() if is_card_list(v)]
        if len(keys) == 1 and not any(isinstance(v, list) and v and not isinstance(v[0], dict)
                                      for v in obj.values()):
            lst = obj[keys[0]]
            top = {k: v for k, v in obj.items() if k != keys[0]}
    if lst is None:
        return [(None, _json_table(obj, name))]
    out = []
    for i, rec in enumerate(lst):
        d = {**{k: v for k, v in top.items() if not isinstance(v, (list, dict))
                or k.lower() in ("units", "unit")}, **rec}
        label = f"record {i + 1}"
        for key in ("id", "card_id", "name", "date", "timestamp", "well"):
            if isinstance(rec.get(key), (str, int)) and not isinstance(rec.get(key), bool):
                label += f" ({key} {rec[key]})"
                break
        try:
            out.append((label, _json_table(d, f"{name} {label}")))
        except ParameterError as e:      # one bad card of the list: its own refusal
            out.append((label, e))
    return out


def _json_table(obj, name: str) -> _Table:
    meta: dict = {"format": "json"}
    units: dict = {}

    def scalars(d):
        for k, v in d.items():
            if isinstance(v, (int, float, str)) and not isinstance(v, bool):
                _keep_meta(meta, str(k), str(v))
            elif k.lower() in ("units", "unit") and isinstance(v, dict):
                units.update({str(a).lower(): str(b) for a, b in v.items()})

    def columns_of(d):
        cols = {k: v for k, v in d.items() if isinstance(v, list) and v
                and all(isinstance(x, (int, float, str)) or x is None for x in v[:50])}
        if len(cols) >= 1:
            n = max(len(v) for v in cols.values())
            cols = {k: v for k, v in cols.items() if len(v) == n}
            if n >= 2:
                return cols
        return None

    header, rows = None, None
    if isinstance(obj, dict):
        scalars(obj)
        if isinstance(obj.get("columns"), list) and isinstance(obj.get("data"), list):
            header = [str(c) for c in obj["columns"]]
            rows = obj["data"]
        else:
            cols = columns_of(obj)
            obj2 = None
            if cols is None:
                # deeper: {"card": {...}}, {"data": {"surface": {...}}} (breadth first, 4 levels)
                queue = [(str(k), v) for k, v in obj.items()]
                for _ in range(400):
                    if not queue:
                        break
                    k, v = queue.pop(0)
                    if isinstance(v, dict):
                        scalars(v)
                        cols = columns_of(v)
                        if cols is not None:
                            meta["json_key"] = k
                            break
                        if k.count("/") < 3:
                            queue += [(f"{k}/{a}", b) for a, b in v.items()]
                    elif isinstance(v, list) and v and isinstance(v[0], (list, dict)):
                        obj2 = v
                        meta["json_key"] = k
                        break
                if cols is None and obj2 is None:
                    raise ParameterError(f"{name}: no arrays of numbers found in the JSON "
                                         f"(expected e.g. {{\"position_in\": [...], "
                                         f"\"load_lb\": [...]}}; {ACCEPTED})")
                if cols is None:
                    obj = obj2
            if cols is not None:
                header = list(cols)
                n = len(next(iter(cols.values())))
                rows = [[cols[h][i] for h in header] for i in range(n)]
    if rows is None:
        if not isinstance(obj, list) or not obj:
            raise ParameterError(f"{name}: no arrays of numbers found in the JSON; {ACCEPTED}")
        if all(isinstance(r, dict) for r in obj):
            header = []
            for r in obj:
                for k in r:
                    if k not in header:
                        header.append(k)
            rows = [[r.get(h) for h in header] for r in obj]
        elif all(isinstance(r, list) for r in obj):
            rows = obj
        else:
            raise ParameterError(f"{name}: the JSON list mixes records and values; {ACCEPTED}")
    if units and header:
        header = [f"{h} [{units[h.lower()]}]" if h.lower() in units
                  and split_column_name(h)[1] is None else h for h in header]
    width = len(header) if header else max(len(r) for r in rows if isinstance(r, list))
    data = np.full((len(rows), width), np.nan)
    for i, r in enumerate(rows):
        if not isinstance(r, list) or len(r) < width:
            raise ParameterError(f"{name}: record {i + 1} has "
                                 f"{len(r) if isinstance(r, list) else 'no'} values, "
                                 f"expected {width}")
        for j in range(width):
            v = r[j]
            x = None if isinstance(v, (bool, dict, list)) else (
                math.nan if v is None else _num(v, False))
            if x is None:
                col = header[j] if header else j + 1
                raise ParameterError(f"{name}: record {i + 1}, column {col!r}: {v!r} is not "
                                     f"a number")
            data[i, j] = x
    meta["_ts_cols"] = {j for j in range(width) if rows and _is_timestamp(rows[0][j])}
    return _Table(header, data, meta)


# ---------------------------------------------------------------------------------------
# metadata lines
# ---------------------------------------------------------------------------------------
_QV = re.compile(r"^\s*([-+]?(?:\d+[.,]?\d*|[.,]\d+)(?:[eE][-+]?\d+)?)\s*([^\s\d].*?)?\s*$")


def _keep_meta(meta: dict, key: str, value: str) -> None:
    k, unit = split_column_name(key)
    value = str(value).strip().strip('"')
    m = _QV.match(value)
    v = None
    if m:
        try:
            v = float(m.group(1).replace(",", "."))
        except ValueError:
            v = None
        if v is not None and m.group(2):
            unit = unit or m.group(2).strip()
    if k in ("units", "unit", "unit_system", "units_system", "system_of_units"):
        meta["units_declared"] = value.lower()
        return
    um = re.match(r"^(position|load|force|power|time|displacement|stroke)_units?$", k)
    if um and value:
        q = {"force": "load", "displacement": "position", "stroke": "position"}.get(
            um.group(1), um.group(1))
        meta[f"declared_{q}_unit"] = value
        return
    if v is None or not math.isfinite(v):
        if k:
            meta.setdefault(k, value)
        return
    try:
        if k in ("spm", "strokes_per_minute", "speed", "pumping_speed", "stroke_rate",
                 "spm_strokes_per_minute"):
            if unit and canonical_unit(unit) not in ("spm", "SPM", "1/min", "frac"):
                meta[k] = value
            else:
                meta["spm"] = v
        elif k in ("stroke", "stroke_length", "surface_stroke", "stroke_len", "polished_rod_stroke",
                   "sl", "surface_stroke_length"):
            if unit:
                meta["stroke_m"] = v * _factor(unit, "m", key)
            else:
                meta["stroke"] = v      # unit unknown: a hint for the position unit
        elif k in ("period", "cycle_time", "stroke_period", "cycle_period"):
            meta["period_s"] = v * (_factor(unit, "s", key) if unit else 1.0)
        elif k in ("sample_rate", "sampling_rate", "sampling_frequency", "sample_frequency",
                   "fs", "rate", "sample_rate_hz", "sampling_rate_hz", "frequency_of_sampling",
                   "samples_per_second", "scan_rate"):
            f = 1.0
            if unit and canonical_unit(unit) == "kHz":
                f = 1e3
            elif unit and canonical_unit(unit) not in ("Hz", "1/s", "samples/s", "sps", "/s"):
                f = 1.0 / _factor(unit, "s", key) if canonical_unit(unit) in ("s", "ms") \
                    else 1.0
            meta["sample_rate_Hz"] = v * f
        elif k in ("sample_interval", "sampling_interval", "sample_period", "sampling_period",
                   "dt", "time_step", "interval", "delta_t", "timestep", "sample_time"):
            meta["sample_interval_s"] = v * (_factor(unit, "s", key) if unit else 1.0)
        else:
            meta[k or key] = v
    except ParameterError:
        meta[k or key] = value


# ---------------------------------------------------------------------------------------
# the reader
# ---------------------------------------------------------------------------------------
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
    card and the power curve."""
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
    if raw[:4] == b"PK\x03\x04" and b"xl/" in raw[:4096] or raw[:4] == b"PK\x03\x04" \
            and b".npy" not in raw[:4096]:
        tables = [r for lab, t in _xlsx_tables(p, name, True)
                  for r in _relabel(lab, _wide_records(t))]
    elif raw[:4] == b"PK\x03\x04" or raw[:6] == b"\x93NUMPY" \
            or raw[:10] == b"MATLAB 5.0" or raw[:4] == b"PAR1":
        tables = _binary_tables(p, raw, name)
    elif raw[:8] == b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1":
        raise ParameterError(f"{name} is an old Excel .xls workbook: save it as .xlsx or CSV")
    else:
        text = _decode(raw, name)
        head = text.lstrip()[:200]
        if head[:1] == "{" or re.match(r"\[\s*(?:[\[{\]\d\-\"]|$)", head):
            tables = _json_records(text, name)
            if len(tables) == 1:
                if isinstance(tables[0][1], ParameterError):
                    raise tables[0][1]
                tables = _wide_records(tables[0][1])
        else:
            tables = _wide_records(_text_table(text, name, True))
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


def _binary_tables(p: Path, raw: bytes, name: str) -> list:
    """NumPy ``.npy`` / ``.npz``, MATLAB ``.mat`` (v5-v7; v7.3 is HDF5: refused) and
    Parquet files: named arrays -> tables (see :func:`_arrays_tables`)."""
    import io

    arrays: dict = {}
    fmt = None
    try:
        if raw[:6] == b"\x93NUMPY":
            fmt = "npy"
            arrays = {"": np.load(io.BytesIO(raw), allow_pickle=False)}
        elif raw[:4] == b"PK\x03\x04":
            fmt = "npz"
            with np.load(io.BytesIO(raw), allow_pickle=False) as z:
                arrays = {k: z[k] for k in z.files}
        elif raw[:10] == b"MATLAB 5.0":
            fmt = "mat"
            if b"HDF" in raw[:200] or raw[124:128] == b"\x00\x02IM":
                raise ParameterError(f"{name} is a MATLAB v7.3 (HDF5) file: save it with "
                                     f"save(..., '-v7') or as CSV")
            import scipy.io

            arrays = {k: v for k, v in scipy.io.loadmat(io.BytesIO(raw), squeeze_me=True).items()
                      if not k.startswith("__")}
        else:
            fmt = "parquet"
            import pandas as pd

            df = pd.read_parquet(io.BytesIO(raw))
            arrays = {str(c): df[c].to_numpy() for c in df.columns}
    except ParameterError:
        raise
    except Exception as e:  # noqa: BLE001 - a damaged binary file: one line
        raise ParameterError(f"{name} is not a readable {fmt} file ({type(e).__name__}); "
                             f"{ACCEPTED}") from None
    try:
        return _arrays_tables(arrays, name, fmt)
    except ParameterError:
        raise
    except (TypeError, ValueError, IndexError) as e:
        raise ParameterError(f"{name}: the arrays of the {fmt} file are no card or power "
                             f"curve ({type(e).__name__}); {ACCEPTED}") from None


def _arrays_tables(arrays: dict, name: str, fmt: str) -> list:
    """Named arrays -> [(label, table)]: equal-length 1-D numeric arrays are the columns of
    one table; a lone 2-D array with 2-4 columns (or rows) a headerless table; 2-D arrays
    named as position and load (``k x n``) or object columns holding arrays (a rodpump
    dataset shard, a DataFrame of cards) give one card per row; scalars are metadata."""
    meta: dict = {"format": fmt}
    cols: dict = {}
    mats: dict = {}
    objs: dict = {}
    for k, v in arrays.items():
        a = np.asarray(v)
        if a.dtype == object and a.ndim == 1 and a.size and all(
                isinstance(x, (list, np.ndarray)) for x in a[:5]):
            objs[k] = a
        elif a.ndim == 0:
            _keep_meta(meta, str(k), str(a.item()))
        elif a.ndim == 1 and a.dtype.kind in "fiub":
            cols[k] = a.astype(float)
        elif a.ndim == 2 and a.dtype.kind in "fiub":
            mats[k] = a.astype(float)
        elif a.ndim == 1 and a.dtype.kind in "OUS" and a.size:
            try:
                cols[k] = np.array([_num(x, False) if _num(x, False) is not None else np.nan
                                    for x in a], dtype=float)
                if np.isnan(cols[k]).all():
                    del cols[k]
            except (TypeError, ValueError):
                pass
    if objs:
        names = list(objs)
        n = len(objs[names[0]])
        out = []
        for i in range(n):
            d = {}
            for k in names:
                try:
                    d[k] = list(np.asarray(objs[k][i], dtype=float))
                except (TypeError, ValueError):
                    continue          # an array of labels, not of numbers
            d.update({k: cols[k][i] for k in cols})
            try:
                tb = _json_table(d, f"{name} row {i + 1}")
                tb.meta["format"] = fmt
                out.append((f"row {i + 1}", tb))
            except ParameterError as e:
                out.append((f"row {i + 1}", e))
        return out if len(out) > 1 else [(None, out[0][1])]
    if cols:
        nmax = max(len(v) for v in cols.values())
        cols = {k: v for k, v in cols.items() if len(v) == nmax}
        if nmax >= 2:
            header = list(cols)
            return [(None, _Table(header, np.column_stack([cols[h] for h in header]), meta))]
    if len(mats) == 1:
        (k, a), = mats.items()
        if a.shape[1] > 4 and a.shape[0] <= 4:
            a = a.T
        if a.shape[1] <= 4:
            return [(None, _Table(None, a, {**meta, "array": k or "(unnamed)"}))]
    if mats:
        qs = {k: _quantity_of(split_column_name(k)[0]) or next(
            (q for q, v in _WIDE_NAMES.items() if k.lower() in v), None) for k in mats}
        pk = [k for k, q in qs.items() if q == "position"]
        lk = [k for k, q in qs.items() if q == "load"]
        if pk and lk and mats[pk[0]].shape == mats[lk[0]].shape:
            X, Y = mats[pk[0]], mats[lk[0]]
            if X.shape[0] > X.shape[1]:
                X, Y = X.T, Y.T
            return [(f"row {i + 1}", _Table([pk[0], lk[0]], np.column_stack([X[i], Y[i]]),
                                            dict(meta))) for i in range(X.shape[0])]
    raise ParameterError(f"{name}: no card or power-curve arrays found in the {fmt} file "
                         f"(arrays: {', '.join(f'{k} {np.shape(v)}' for k, v in arrays.items())[:200]};"
                         f" expected e.g. position and load vectors of equal length)")


_COLUMN_QUANTITIES = ("position", "load", "time", "power", "angle")


def parse_columns(spec: str | None, opt: str = "--columns") -> dict | None:
    """``"position=2,load=3"`` / ``"time=Zeit,power=Kanal 2"`` -> ``{"position": 2, ...}``
    (1-based column numbers or header names)."""
    if spec is None:
        return None
    out: dict = {}
    for part in str(spec).split(","):
        if not part.strip():
            continue
        if "=" not in part:
            raise ParameterError(f"{opt} = {spec!r}: '{part.strip()}' is not QUANTITY=COLUMN "
                                 f"(e.g. position=2,load=3 or time=Zeit,power='Kanal 2')")
        q, c = (x.strip().strip("'\"") for x in part.split("=", 1))
        q = {"x": "position", "f": "load", "t": "time", "p": "power"}.get(q.lower(), q.lower())
        if q not in _COLUMN_QUANTITIES:
            raise ParameterError(f"{opt} = {spec!r}: '{q}' is not one of "
                                 f"{', '.join(_COLUMN_QUANTITIES)}")
        if not c:
            raise ParameterError(f"{opt} = {spec!r}: no column given for {q}")
        out[q] = int(c) if c.isdigit() else c
        if isinstance(out[q], int) and out[q] < 1:
            raise ParameterError(f"{opt} = {spec!r}: column numbers start at 1")
    return out or None


def _apply_columns(tb: _Table, columns: dict, name: str) -> _Table:
    """The user's column choice (:func:`parse_columns`) as the table's header names."""
    width = tb.data.shape[1]
    header = list(tb.header) if tb.header is not None else [f"column {j + 1}"
                                                            for j in range(width)]
    header += [f"column {j + 1}" for j in range(len(header), width)]
    chosen = {}
    for q, c in columns.items():
        if isinstance(c, int):
            if c > width:
                raise ParameterError(f"{name}: --columns {q}={c}: the table has {width} "
                                     f"column{'s' if width != 1 else ''}")
            j = c - 1
        else:
            hits = [j for j, h in enumerate(header) if h.strip().lower() == c.lower()]
            if not hits:
                hits = [j for j, h in enumerate(header)
                        if split_column_name(h)[0] == split_column_name(c)[0]]
            if not hits:
                raise ParameterError(f"{name}: --columns {q}={c!r}: no such column (the "
                                     f"header: {', '.join(header)[:200]})")
            j = hits[0]
        chosen[j] = q
    new = []
    for j, h in enumerate(header):
        unit = split_column_name(h)[1]
        if j in chosen:
            new.append(chosen[j] + (f" [{unit}]" if unit else ""))
        elif _quantity_of(split_column_name(h)[0]) in columns:
            new.append(f"ignored {j + 1}")        # the user picked another column
        else:
            new.append(h)
    meta = dict(tb.meta)
    meta["columns_given"] = {q: header[j] for j, q in chosen.items()}
    return _Table(new, tb.data, meta, tb.first_line)


def _relabel(lab, recs):
    if lab is None:
        return recs
    return [(lab if r is None else f"{lab} {r}", t) for r, t in recs]


_WIDE = re.compile(r"^(.*?)_?(\d+)$")
_WIDE_NAMES = {"position": ("d", "s", "x", "u"), "load": ("l", "f", "y", "w")}


def _column_pairs(tb: _Table):
    """Cards side by side: ``Card 1 Position (in), Card 1 Load (lb), Card 2 Position ...``
    (surface columns only; a surface/downhole pair is one card) -> one table per pair."""
    pos, load, tcol = [], [], None
    for j, h in enumerate(tb.header):
        base, _ = split_column_name(h)
        q = _quantity_of(base)
        if set(base.split("_")) & (_DOWNHOLE | _NOT_A_SIGNAL):
            continue
        if q == "position":
            pos.append(j)
        elif q == "load":
            load.append(j)
        elif q == "time" and tcol is None:
            tcol = j
    if len(pos) < 2 or len(pos) != len(load):
        return None
    if not all(p < ld for p, ld in zip(pos, load, strict=True)) \
            or any(ld > pos[i + 1] for i, ld in enumerate(load[:-1])):
        return None                  # not in position, load, position, load ... order
    out = []
    for p, ld in zip(pos, load, strict=True):
        cols = ([tcol] if tcol is not None else []) + [p, ld]
        d = tb.data[:, cols]
        keep = np.isfinite(d[:, -2]) | np.isfinite(d[:, -1])   # columns of unequal length
        meta = {k: v for k, v in tb.meta.items() if not k.startswith("_")}
        if tcol is not None and tcol in tb.meta.get("_ts_cols", set()):
            meta["_ts_cols"] = {0}
        meta["layout"] = "cards side by side (column pairs)"
        label = re.sub(r"\s*(position|pos|displacement|disp|x)\b.*$", "", tb.header[p],
                       flags=re.I).strip(" _-:") or f"columns {p + 1}-{ld + 1}"
        out.append((label, _Table([tb.header[c] for c in cols], d[keep], meta)))
    return out


def _wide_records(tb: _Table) -> list[tuple[str | None, _Table]]:
    """A table with one card per row (numbered position and load columns: ``x1..x200,
    y1..y200``, ``pos_001..``, ``Load 1..``) -> one two-column table per row; any other
    table unchanged."""
    if tb.header is None:
        return [(None, tb)]
    pairs = _column_pairs(tb)
    if pairs is not None:
        return pairs
    if tb.data.shape[1] < 32:
        return [(None, tb)]
    groups: dict[str, list[tuple[int, int]]] = {}
    unit: dict[str, str | None] = {}
    for j, h in enumerate(tb.header):
        base, u = split_column_name(h)
        m = _WIDE.match(base)
        if not m:
            continue
        pre = m.group(1).strip("_")
        q = _quantity_of(pre)
        if q is None:
            q = next((k for k, v in _WIDE_NAMES.items() if pre in v), None)
        if q in ("position", "load"):
            groups.setdefault(q, []).append((int(m.group(2)), j))
            unit.setdefault(q, u)
    if not all(len(groups.get(q, ())) >= 16 for q in ("position", "load")):
        return [(None, tb)]
    gx = [j for _, j in sorted(groups["position"])]
    gF = [j for _, j in sorted(groups["load"])]
    n = min(len(gx), len(gF))
    hx = "position" + (f" [{unit['position']}]" if unit.get("position") else "")
    hF = "load" + (f" [{unit['load']}]" if unit.get("load") else "")
    out = []
    for i in range(tb.data.shape[0]):
        d = np.column_stack([tb.data[i, gx[:n]], tb.data[i, gF[:n]]])
        meta = {k: v for k, v in tb.meta.items() if not k.startswith("_")}
        meta["layout"] = "one card per row"
        out.append((f"row {i + 1}", _Table([hx, hF], d, meta)))
    return out


def _pick_columns(header: list[str]) -> tuple[dict, dict]:
    """quantity -> column index, quantity -> unit in the name; surface before downhole."""
    found: dict[str, list] = {}
    for j, h in enumerate(header):
        base, unit = split_column_name(h)
        q = _quantity_of(base)
        if q is None or set(base.split("_")) & _NOT_A_SIGNAL:
            continue            # "Power factor", "Stroke counter", "Peak load", "Load limit"
        if unit is None and q == "power" and base in ("kw", "w", "hp", "watts"):
            unit = base         # a column named just "kW"
        downhole = bool(set(base.split("_")) & _DOWNHOLE)
        exact = 0 if base in _NAMES[q] else 1          # "Position" before "Stroke position"
        found.setdefault(q, []).append((downhole, exact, j, unit))
    # a column of unknown name but a unit of the missing quantity ("Motor (kW)", "A (in)")
    dims = {"m": "position", "N": "load", "W": "power", "s": "time"}
    for j, h in enumerate(header):
        base, unit = split_column_name(h)
        if unit is None or _quantity_of(base) is not None:
            continue
        try:
            dim = next(d for d in dims if _dim_of(unit) == d)
        except StopIteration:
            continue
        q = dims[dim]
        if q not in found and not set(base.split("_")) & _DOWNHOLE:
            found[q] = [(False, 1, j, unit)]
    cols, col_units = {}, {}
    for q, c in found.items():
        c.sort(key=lambda e: (e[0], e[1], e[2]))
        cols[q], col_units[q] = c[0][2], c[0][3]
    bases = [split_column_name(h) for h in header]
    if "load" not in cols and "position" in cols and bases[cols["position"]][0] == "x":
        ys = [j for j, (b, _) in enumerate(bases) if b == "y"]
        if ys:                                       # a digitised card: "x, y"
            cols["load"], col_units["load"] = ys[0], bases[ys[0]][1]
    if "power" in cols:
        # per-phase powers (P_L1, P_L2, P_L3 / Pa, Pb, Pc) and no total: their sum
        ph = [(j, u) for j, (b, u) in enumerate(bases) if _quantity_of(b) == "power"
              and _phase_of(b) is not None]
        total = [j for j, (b, u) in enumerate(bases) if _quantity_of(b) == "power"
                 and _phase_of(b) is None]
        if len(ph) >= 2 and not total and len({_phase_of(bases[j][0]) for j, _ in ph}) == len(ph):
            cols["power_phases"] = [j for j, _ in ph]
            cols["power"], col_units["power"] = ph[0][0], ph[0][1]
        elif ph and total:           # a total beside the phases: the total
            cols["power"], col_units["power"] = total[0], bases[total[0]][1]
    return cols, col_units


def _dim_of(unit: str) -> str | None:
    """SI dimension of a unit as written (``"lbs"`` -> ``"N"``), None if unknown or a
    fraction."""
    u = canonical_unit(unit)
    if u in ("%", "frac"):
        return None
    for d in ("m", "N", "W", "s"):
        try:
            parse_quantity(f"1 {u}", "unit", d)
            return d
        except ParameterError:
            continue
    return None


def _phase_of(base: str) -> str | None:
    """``"p_l1"`` / ``"power_phase_a"`` / ``"pa"`` -> the phase, else None."""
    m = re.search(r"(?:^|_)(?:phase_?)?(l[123]|[abc]|[123]|r|s|t)$", base) or \
        re.fullmatch(r"p([abc123])", base)
    if not m or base in ("p", "power", "t", "s"):
        return None
    return m.group(1)


def _spread_repeated_stamps(t: np.ndarray, meta: dict) -> np.ndarray:
    """Time stamps coarser than the sampling (``12:00:01`` on 50 samples, then
    ``12:00:02`` ...): the samples of each run are spread evenly up to the next stamp."""
    ok = np.isfinite(t)
    if ok.sum() < 8:
        return t
    f = t[ok]
    d = np.diff(f)
    if np.any(d < 0) or np.mean(d == 0) < 0.2 or not np.any(d > 0):
        return t
    starts = np.r_[0, np.nonzero(d > 0)[0] + 1]          # first sample of each run
    lens = np.diff(np.r_[starts, f.size])
    step = np.r_[np.diff(f[starts]), np.median(np.diff(f[starts])) if starts.size > 1 else 0]
    pos = np.arange(f.size) - np.repeat(starts, lens)
    g = f + pos / np.repeat(lens, lens) * np.repeat(step, lens)
    out = t.copy()
    out[ok] = g
    meta["time_stamps"] = (f"repeated stamps (about {float(np.mean(lens)):.0f} samples a "
                           f"stamp) spread evenly")
    return out


def _load_first(a: np.ndarray, b: np.ndarray) -> bool:
    """Headerless ``load, position`` columns: a polished-rod load stays far from zero (the
    rods' weight: its minimum is a good part of its range or more), a position record is
    zeroed at the bottom of the stroke (minimum ~ 0)."""
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    if a.size < 8 or b.size < 8 or np.ptp(a) <= 0 or np.ptp(b) <= 0:
        return False
    ra, rb = np.min(a) / np.ptp(a), np.min(b) / np.ptp(b)
    return bool(ra > 0.25 and abs(rb) < 0.02)


def _angle_like(v: np.ndarray) -> bool:
    """A crank-angle record: within 0-360 (or 0-2 pi), rising, wrapping at most a few
    times."""
    f = v[np.isfinite(v)]
    if f.size < 8 or f.min() < -1e-9:
        return False
    top = 360.0 if f.max() > 2 * math.pi + 0.1 else 2 * math.pi
    if f.max() > top + 1e-6:
        return False
    d = np.diff(f)
    wraps = int(np.sum(d < -0.5 * top))
    return float(np.mean(d >= 0)) > 0.9 and wraps <= max(1, f.size // 20)


def _is_index(v: np.ndarray) -> bool:
    f = v[np.isfinite(v)]
    return f.size > 2 and bool(np.all(np.diff(f) == 1)) and bool(np.all(f == np.round(f)))


def _interpret(tb: _Table, name, source, units, position_unit, load_unit, time_unit,
               power_unit, sample_rate_Hz, stroke_m, single_ok) -> Measured:
    data, meta, header = tb.data, tb.meta, tb.header
    n, width = data.shape
    if n == 0 or width == 0:
        raise ParameterError(f"{name} has no rows of numbers (expected columns such as "
                             f"position_m, load_N or t_s, power_W; {ACCEPTED})")
    notes: list[str] = []
    guessed: list[str] = []
    cols: dict[str, int] = {}
    col_units: dict[str, str | None] = {}
    if header is not None:
        cols, col_units = _pick_columns(header)
        has_card = "position" in cols and "load" in cols
        has_power = "power" in cols
        if not (has_card or has_power) and width == 1 and source != "card" \
                and "index" not in cols:
            cols = {"power": 0}
            has_power = True
            notes.append(f"the one column {header[0]!r} was taken as power")
        if (source == "card" and not has_card) or (source == "power" and not has_power) \
                or not (has_card or has_power):
            want = {"card": "position and load", "power": "time and power"}.get(
                source, "position and load (a card) or time and power (a power curve)")
            raise ParameterError(
                f"{name}: cannot find the {want} columns in the header "
                f"{', '.join(h or '(empty)' for h in header)[:200]} (name them e.g. "
                f"position_m, load_N or 'Position (in)', 'Load (lb)'; t_s, power_W or "
                f"'Time (ms)', 'Power (kW)'; or say which is which: --columns "
                f"position=1,load=2)")
        kind = source or ("card" if has_card else "power")
    else:
        if width == 1 and source == "card":
            raise ParameterError(f"{name} has one column; a card needs two (position, load)")
        if width > 4:
            raise ParameterError(
                f"{name} has {width} columns and no header: name them (e.g. 'Position (in)', "
                f"'Load (lb)'; 'Time (s)', 'Power (kW)'; or x1..xN, y1..yN for one card a row)")
        work = list(range(width))
        rate_known = bool(sample_rate_Hz or meta.get("sample_rate_Hz")
                          or meta.get("sample_interval_s"))
        if (width >= 3 or (width == 2 and rate_known and source != "card")) \
                and _is_index(data[:, 0]):
            cols["index"] = 0
            work = work[1:]
        first = data[:, work[0]][np.isfinite(data[:, work[0]])]
        dfirst = np.diff(first)
        # a time base: never decreasing (a logger with coarse stamps repeats them)
        increasing = first.size > 2 and bool(np.all(dfirst >= 0)) \
            and float(np.mean(dfirst > 0)) > 0.25
        w = len(work)
        if w >= 3 and increasing and source != "card" and _angle_like(data[:, work[2]]):
            source = "power"          # time, power, crank angle
        if w == 1:
            kind = "power"
            cols["power"] = work[0]
        else:
            kind = source or ("power" if increasing and w == 2 else "card")
            if kind == "card" and w >= 3 and increasing:
                cols.update(time=work[0], position=work[1], load=work[2])
            elif kind == "card":
                cols.update(position=work[0], load=work[1])
                if str(meta.get("order", "")).replace(" ", "").lower() in ("load,position",
                                                                         "load/position"):
                    cols.update(position=work[1], load=work[0])   # a .DYN ORDER line
                elif _load_first(data[:, work[0]], data[:, work[1]]):
                    cols.update(position=work[1], load=work[0])
                    notes.append("columns taken as load, position: the first column never "
                                 "comes near its zero (a rod load), the second starts at it "
                                 "(a position); give a header to be sure")
            elif increasing:
                cols.update(time=work[0], power=work[1])
                if w >= 3:
                    cols["angle"] = work[2]
            else:
                cols.update(power=work[0])
        meta["columns_guessed"] = ", ".join(q for q in cols)
        notes.append("no header: columns taken as " + ", ".join(
            f"{j + 1}={q}" for q, j in sorted(cols.items(), key=lambda e: e[1])))
    meta["n_samples"] = int(n)
    if header is not None:
        meta["columns"] = {q: header[j] for q, j in cols.items() if isinstance(j, int)}
        if kind == "card" and any(set(split_column_name(header[cols[q]])[0].split("_"))
                                  & _DOWNHOLE for q in ("position", "load") if q in cols):
            meta["downhole_card"] = True
            notes.append("warning: the columns are named as a downhole (pump) card; the "
                         "card diagnosis is trained on surface (polished-rod) cards")
    declared = meta.pop("units_declared", None)
    if declared is not None and units is None:
        if declared in ("field", "english", "imperial", "us", "oilfield", "in/lb", "in, lb",
                        "in,lb", "lb/in"):
            units = "field"
        elif declared in ("si", "metric", "m/n", "m, n", "m,n", "n/m"):
            units = "si"
        else:
            notes.append(f"'Units: {declared}' not understood (field or SI)")
    unit_used: dict[str, str] = {}

    def raw(q):
        if q == "power" and "power_phases" in cols:
            meta["power_phases_summed"] = [header[j] for j in cols["power_phases"]]
            return data[:, cols["power_phases"]].sum(axis=1)
        return None if q not in cols else data[:, cols[q]].copy()

    def conv(q, v, unit, how, opt):
        f = _factor(unit, _DIM[q], opt)
        unit_used[q] = canonical_unit(unit)
        meta[f"{q}_unit"] = canonical_unit(unit) + ("" if how != "guessed" else " (guessed)")
        if how == "guessed":
            guessed.append(canonical_unit(unit))
        return v * f

    pct_cols = meta.pop("_pct_cols", set())

    def explicit(q, override):
        if override or col_units.get(q) or meta.get(f"declared_{q}_unit"):
            return override or col_units.get(q) or meta.get(f"declared_{q}_unit")
        if q == "position" and cols.get(q) in pct_cols:
            return "%"              # the cells say "42.5%"
        return None

    out: dict = dict(kind=kind, meta=meta)
    # ---- time ----------------------------------------------------------------------------
    t = raw("time")
    ts_cols = meta.pop("_ts_cols", set())
    if t is not None:
        u = explicit("time", time_unit)
        if cols["time"] in ts_cols:
            unit_used["time"] = "s"
            meta["time_unit"] = "s (date-times)"
            d = np.diff(t)
            if t.size and np.nanmax(t) < 86400.0 and (d < -43200.0).any():
                t = t + 86400.0 * np.concatenate([[0], np.cumsum(d < -43200.0)])  # midnight
        elif u:
            t = conv("time", t, u, "given", "--time-unit" if time_unit else f"{name} time unit")
        else:
            d = np.diff(t[np.isfinite(t)])
            med = float(np.median(d)) if d.size else 0.0
            fin = t[np.isfinite(t)]
            if fin.size and 20000.0 <= fin.min() and fin.max() <= 80000.0 and 0 < med < 0.01:
                t = t * 86400.0
                unit_used["time"] = "s"
                meta["time_unit"] = "days (spreadsheet serial date-times)"
                notes.append("time column read as spreadsheet serial days (1900 date system)")
            elif med > 0.5:
                t = conv("time", t, "ms", "guessed", "time")
                notes.append(f"time unit guessed: ms (a median step of {med:g} s would be "
                             f"too slow for a pumping cycle); give --time-unit")
            else:
                unit_used["time"] = "s"
                meta["time_unit"] = "s (guessed)"
                guessed.append("s")
        t = _spread_repeated_stamps(t, meta)
        fin = t[np.isfinite(t)]
        if fin.size:
            t = t - fin[0]
    else:
        rate = sample_rate_Hz or meta.get("sample_rate_Hz")
        if rate is None and meta.get("sample_interval_s"):
            rate = 1.0 / meta["sample_interval_s"]
        if rate is not None and (not math.isfinite(rate) or rate <= 0):
            raise ParameterError(f"{name}: sampling rate {rate!r} must be a positive number")
        if rate is not None:
            idx = raw("index")
            if idx is None or not np.all(np.isfinite(idx)):
                idx = np.arange(n, dtype=float)
            t = (idx - idx[0]) / rate
            meta["time_from"] = f"sample number / {rate:g} Hz"
        elif kind == "power" and header is None and width == 1:
            raise ParameterError(
                f"{name} has one column of numbers; expected two (position, load or time, "
                f"power), or one of power with the sampling rate (a 'Sample rate: 100 Hz' "
                f"line or --sample-rate)")
        elif kind == "power" and "angle" not in cols:
            raise ParameterError(
                f"{name} has power but no time column: name one (t_s, 'Time (ms)', "
                f"'Timestamp') or give the sampling rate (a 'Sample rate: 100 Hz' line or "
                f"--sample-rate)")
    if kind == "power":
        P = raw("power")
        u = explicit("power", power_unit)
        if u:
            P = conv("power", P, u, "given", "--power-unit" if power_unit else f"{name} power unit")
        else:
            peak = float(np.nanmax(np.abs(P))) if np.isfinite(P).any() else 0.0
            if 0 < peak < 500.0:
                P = conv("power", P, "kW", "guessed", "power")
                notes.append(f"power unit guessed: kW (a peak of {peak:.3g} W is no pumping "
                             f"motor); give --power-unit")
            else:
                P = conv("power", P, "W", "guessed", "power")
        if np.isfinite(P).any() and np.nanmin(P) < 0:
            meta["negative_power"] = "yes (regeneration: the motor is driven by the load)"
        ang = raw("angle")
        if ang is not None:
            u = col_units.get("angle")
            if u:
                ang = conv("angle", ang, u, "given", f"{name} angle unit")
            elif np.isfinite(ang).any() and np.nanmax(np.abs(ang)) > 7.0:
                ang = conv("angle", ang, "deg", "guessed", "angle")
        if t is None and ang is not None:
            # no time: the crank angle gives the phase; the period from SPM / Period lines
            T = meta.get("period_s") or (60.0 / meta["spm"] if meta.get("spm") else None)
            a = np.unwrap(np.where(np.isfinite(ang), ang, np.nanmean(ang)))
            t = np.abs(a - a[0]) / (2 * math.pi) * (T or 1.0)
            meta["time_from"] = "crank angle" + (f" and a {T:g} s period" if T else
                                                 " (period unknown: 1 s a revolution)")
        if np.isfinite(P).any():
            pk = float(np.nanmax(np.abs(P)))
            if not 50.0 <= pk <= 2e6:
                notes.append(f"warning: a peak power of {pk:.4g} W is no pumping motor's "
                             f"(50 W to 2 MW): check the unit (--power-unit)")
        out.update(t_s=t, power_W=P, crank_angle_rad=ang)
    else:
        x, F = raw("position"), raw("load")
        x, F = _card_units(name, x, F, explicit("position", position_unit),
                           explicit("load", load_unit), units, meta, stroke_m, unit_used,
                           guessed, notes, position_unit, load_unit)
        n_rec = len(x)
        x, F, t, n_cyc = last_full_cycle(x, F, t)
        if len(x) < n_rec:
            meta["cycles_in_file"] = round(n_rec / max(len(x) - 1, 1), 1)
            meta["cycle_used"] = "the last complete cycle (bottom to bottom)"
        out.update(position_m=x, load_N=F)
        if t is not None:
            out["t_s"] = t
    meta["units"] = unit_used
    if guessed:
        meta["units_guessed"] = ", ".join(dict.fromkeys(guessed))
    if notes:
        meta["notes"] = notes
    return Measured(**out)


def _card_units(name, x, F, xu, Fu, units, meta, stroke_m, unit_used, guessed, notes,
                position_unit, load_unit):
    """Position and load in SI from the units given, declared or guessed (see module doc)."""
    stroke = stroke_m or meta.get("stroke_m")
    fin = np.isfinite(x)
    rng = float(np.ptp(x[fin])) if fin.any() else 0.0
    lo = float(np.min(x[fin])) if fin.any() else 0.0
    hi = float(np.max(x[fin])) if fin.any() else 0.0
    xopt = "--position-unit" if position_unit else f"{name} position unit"
    Fopt = "--load-unit" if load_unit else f"{name} load unit"
    system = None
    xu = canonical_unit(xu) if xu else None
    if xu is None and units == "field":
        xu, how = "in", "given"
    elif xu is None and units == "si":
        xu, how = "m", "given"
    else:
        how = "given"
    if xu is None:
        how = "guessed"
        if stroke and rng > 0:
            # the unit that makes the recorded range the stroke of the metadata line
            cands = {"m": 1.0, "in": 0.0254, "ft": 0.3048, "cm": 0.01, "mm": 0.001}
            best = min(cands, key=lambda u: abs(math.log(rng * cands[u] / stroke)))
            if 0.75 <= rng * cands[best] / stroke <= 1.25:
                xu = best
                notes.append(f"position unit: {best}, from the stroke line "
                             f"({stroke:.3g} m)")
            elif abs(lo) <= 0.01 and abs(hi - 1.0) <= 0.01:
                xu = "frac"
            elif abs(lo) <= 1.0 and abs(hi - 100.0) <= 1.0:
                xu = "%"
        if xu is None:
            if abs(lo) <= 0.005 and abs(hi - 1.0) <= 0.005:
                xu = "frac"
                notes.append("position 0 to 1: taken as a fraction of the stroke (a 1 m "
                             "stroke would look the same: give --position-unit m)")
            elif rng <= 9.0:
                xu = "m"
                notes.append(f"position unit guessed: m (range {rng:.4g}; no polished-rod "
                             f"stroke is above 9 m, none is below 9 in)")
            elif rng <= 400.0:
                xu = "in"
                notes.append(f"position unit guessed: in (range {rng:.4g}: a {rng * 0.0254:.2f}"
                             f" m stroke; in m it would be above 9 m)")
            elif rng <= 12000.0:
                xu = "mm"
                notes.append(f"position unit guessed: mm (range {rng:.4g})")
            else:
                raise ParameterError(
                    f"{name}: a position range of {rng:.4g} is no polished-rod stroke in m, "
                    f"in or mm; give the unit in the header ('Position (in)') or "
                    f"--position-unit")
    if xu in ("%", "frac"):
        x = x * (0.01 if xu == "%" else 1.0)
        unit_used["position"] = xu
        if stroke:
            x = x * stroke
            meta["position_unit"] = f"{xu} of the stroke ({stroke:.4g} m)"
        else:
            meta["position_unit"] = f"{xu} of the stroke (stroke unknown)"
            meta["position_normalised"] = True
            notes.append("position is a fraction of the stroke and no stroke length is "
                         "given: the card's shape is used as it is (give a 'Stroke: 86 in' "
                         "line or --stroke for the length)")
        if how == "guessed":
            guessed.append(xu)
        system = "field" if units == "field" else None
    else:
        f = _factor(xu, "m", xopt)
        x = x * f
        unit_used["position"] = xu
        meta["position_unit"] = xu + (" (guessed)" if how == "guessed" else "")
        if how == "guessed":
            guessed.append(xu)
        system = "field" if xu in ("in", "ft") else "si"
    if units == "field":
        system = "field"
    elif units == "si":
        system = "si"
    Fu = canonical_unit(Fu) if Fu else None
    if Fu is None and units is not None:
        Fu = "lb" if units == "field" else "N"
        how = "given"
    elif Fu is not None:
        how = "given"
    else:
        how = "guessed"
        peak = float(np.nanmax(np.abs(F))) if np.isfinite(F).any() else 0.0
        if system == "field":
            Fu = "klb" if 0 < peak < 200.0 else "lb"
            notes.append(f"load unit guessed: {Fu} (inch positions; peak {peak:.4g})")
        else:
            Fu = "kN" if 0 < peak < 2000.0 else "N"
            if system is None and peak >= 2000.0:
                Fu = "lb" if peak < 60000 else "N"
            notes.append(f"load unit guessed: {Fu} (peak {peak:.4g}; a rod string's peak load "
                         f"is a few kN to a few MN)")
    F = F * _factor(Fu, "N", Fopt)
    if not meta.get("position_normalised") and np.isfinite(x).any():
        st_m = float(np.nanmax(x) - np.nanmin(x))
        if not 0.05 <= st_m <= 12.0:
            notes.append(f"warning: a stroke of {st_m:.4g} m is no polished rod's (0.05-12 m): "
                         f"check the position unit (--position-unit)")
    if np.isfinite(F).any():
        pk = float(np.nanmax(np.abs(F)))
        if not 300.0 <= pk <= 3e6:
            notes.append(f"warning: a peak load of {pk:.4g} N is no rod string's (300 N to 3 MN):"
                         f" check the load unit (--load-unit)")
    unit_used["load"] = canonical_unit(Fu)
    meta["load_unit"] = canonical_unit(Fu) + (" (guessed)" if how == "guessed" else "")
    if how == "guessed":
        guessed.append(canonical_unit(Fu))
    return x, F


def stroke_bottoms(position) -> np.ndarray:
    """Indices of the bottoms of the strokes in a position record (one per cycle).

    A bottom is the lowest sample of each excursion below 10 % of the stroke that lies
    between two excursions above 90 % (or the record's ends: there only if it comes within
    2 % of the stroke of the lowest sample, so that a record cut on its way down does not
    make a bottom); noise and small dips near the top or bottom do not count.  Missing
    samples (NaN) are skipped.
    """
    x = np.asarray(position, dtype=float)
    ok = np.isfinite(x)
    if ok.sum() < 4:
        return np.array([], dtype=int)
    lo, hi = np.nanmin(x), np.nanmax(x)
    if not hi > lo:
        return np.array([], dtype=int)
    u = np.where(ok, (x - lo) / (hi - lo), np.nan)
    bottoms, state, best, best_i = [], None, np.inf, -1
    edge = False       # the excursion began at the record's start
    for i, v in enumerate(u):
        if not np.isfinite(v):
            continue
        if v < 0.1:
            if state != "low":
                edge = state is None
                state, best, best_i = "low", v, i
            elif v < best:
                best, best_i = v, i
        elif v > 0.9:
            if state == "low" and (not edge or best <= 0.02):
                bottoms.append(best_i)
            state = "high"
    # an excursion cut by the record's end (or start) is a bottom only if it reached it
    if state == "low" and best <= 0.02:
        bottoms.append(best_i)
    return np.asarray(bottoms, dtype=int)


def last_full_cycle(position, load, t=None):
    """The last complete cycle of a card record that holds more than one stroke.

    Field systems sometimes write several strokes, or a stroke and a bit, into one file;
    a card is one cycle.  When the record has two or more stroke bottoms
    (:func:`stroke_bottoms`) with a full up-and-down excursion between them, the samples
    from the second-to-last bottom to the last one are returned (the closing sample
    included); otherwise (and for a record of about one cycle: at most 6 % longer than
    the cycle found, e.g. one started just before a bottom) the record unchanged.

    Returns
    -------
    (position, load, t, n_cycles) : the cycle's arrays (``t`` None if not given) and the
    number of complete cycles found in the record (0 or 1: the record was used as it is).
    """
    x = np.asarray(position, dtype=float)
    F = np.asarray(load, dtype=float)
    b = stroke_bottoms(x)
    # a spike (a sensor glitch to the top and back) makes two bottoms close together:
    # bottoms less than 40 % of the longest spacing after the previous one are dropped
    while len(b) >= 2:
        sp = np.diff(b)
        short = np.nonzero(sp < max(8, 0.4 * sp.max()) if len(b) > 2 else
                           sp < max(16, 0.25 * x.size))[0]
        if short.size == 0:
            break
        b = np.delete(b, short[0] + 1)
    if len(b) < 2:
        return x, F, t, min(len(b), 1)
    fin = x[np.isfinite(x)]
    lo, hi = float(fin.min()), float(fin.max())
    if len(b) >= 3 and (fin[-1] - lo) < 0.1 * (hi - lo):
        # the record ends on its way into a bottom (cut there, perhaps just before it):
        # the last cycle between two bottoms inside the record
        b = b[:-1]
    i0, i1 = int(b[-2]), int(b[-1])
    if x.size - (i1 - i0) <= max(2, 0.06 * (i1 - i0)):
        # about one cycle (e.g. started just before the bottom): the record is the card
        return x, F, t, 1
    sl = slice(i0, i1 + 1)
    return x[sl], F[sl], (None if t is None else np.asarray(t, dtype=float)[sl]), len(b) - 1


def as_card(m: Measured, name: str = "input") -> tuple[np.ndarray, np.ndarray]:
    """Position and load of a card [m], [N]; refuses a power curve in one line."""
    if m.kind != "card":
        raise ParameterError(f"{name} holds a power curve (time, power), not a card "
                             f"(position, load)")
    return m.position_m, m.load_N


__all__ = ["ACCEPTED", "Measured", "as_card", "canonical_unit", "last_full_cycle",
           "parse_columns", "read_measured", "read_measured_all", "split_column_name",
           "stroke_bottoms"]
