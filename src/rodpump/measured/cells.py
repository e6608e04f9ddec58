"""Cells of a text table: numbers (decimal comma, thousands, percent), missing samples,
date-times and times of day [s], and the delimiter / decimal-comma sniffing of a text file.
"""

from __future__ import annotations

import csv
import datetime as _dt
import math
import re

_MISSING = ("", "nan", "na", "n/a", "null", "none", "-", "--", "#n/a", "nil", "?")
_TS = re.compile(
    r"^(?:(?:(\d{4})[-/.](\d{1,2})[-/.](\d{1,2})|(\d{1,2})[./](\d{1,2})[./](\d{4}))[T ]?)?"
    r"(\d{1,4}):(\d{2})(?::(\d{2}))?(?:[.,](\d+))?\s*([AaPp][Mm])?\s*(Z|[+-]\d{2}:?\d{2})?$")
_THOUSANDS = re.compile(r"^[-+]?\d{1,3}(,\d{3})+(\.\d*)?$")
_THOUSANDS_DC = re.compile(r"^[-+]?\d{1,3}(\.\d{3})+(,\d*)?$")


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
