"""Tables without a header: which column is which, told from the values alone (a time base
never decreases, a sample-number column counts by one, a crank angle wraps within a turn, a
rod load stays far from zero while a position starts at it)."""

from __future__ import annotations

import math

import numpy as np

from rodpump.errors import ParameterError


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


def _headerless_columns(data: np.ndarray, meta: dict, source, sample_rate_Hz, name: str,
                        notes: list) -> tuple[dict, str]:
    """Columns of a table without a header, told from the values.

    Parameters
    ----------
    data : ndarray [n, width]  The table's numbers (as written, units unknown).
    meta : dict  The file's metadata (a sampling rate, a .DYN ``order`` line);
        ``columns_guessed`` is set.
    source : {"card", "power"} or None  What the file holds, if the caller knows.
    sample_rate_Hz : float or None  The sampling rate given by the caller [Hz].
    name : str  The file in error messages.
    notes : list  Sentences for the user; the guess is appended (always reported).

    Returns
    -------
    (cols, kind) : quantity -> column index (0-based), and ``"card"`` or ``"power"``.
    """
    width = data.shape[1]
    cols: dict[str, int] = {}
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
    return cols, kind
