"""How real a simulated surface card looks: card-shape statistics and real-card reading.

Small pure functions used by ``bench/field_realism.py`` to compare simulated cards with
measured field cards of the same working state (issue "real field cards"), and by the
tests on synthetic cards of known shape.

Every statistic is computed on one cycle of a surface card, ``x`` the polished-rod
position and ``F`` the load, in time order, rolled to start at the bottom of the stroke
(the lowest position), normalised to the unit square::

    u = (x - min x) / (max x - min x),   f = (F - min F) / (max F - min F)

The upstroke runs from the bottom to the highest position, the downstroke back.  The
*levels* are the medians of ``f`` over the middle of each line (``0.3 <= u <= 0.7``):
``f_up`` (upper, fluid load on the rods) and ``f_dn`` (lower).  :func:`card_stats` gives

* ``load_ratio`` = (upper - lower level) / lower level, on the loads in newtons [-]
  (the fluid load over the buoyant rod weight seen at the polished rod);
* ``min_max`` = min F / max F [-];
* ``pickup_width``: stroke fraction the upstroke takes to go from 10 % to 90 % of the
  level change (``f_dn + 0.1 (f_up - f_dn)`` to ``f_dn + 0.9 (...)``) [-];
* ``unload_width``: the same on the downstroke, from 10 % to 90 % of the fall [-];
* ``ripple_rms``: RMS of the load lines about a quadratic trend in time, over the part
  of each line after its load change (pick-up or unloading done) and before the last
  5 % of the stroke, as a fraction of the load range [-];
* ``ripple_freq``: the dominant frequency of that residual (Hann window, zero-padded
  FFT) in cycles per pumping cycle [1/cycle], of the line with the more ripple energy;
* ``hf_share``: share of the load's variance above the 12th harmonic of the cycle [-];
* ``knock_pos``: where on the downstroke the load falls fastest (3-sample mean slope),
  as the fraction of the downstroke travelled (0 at the top, 1 at the bottom) [-];
* ``corner_rounding``: mean distance, in the unit square, from the four corners of the
  level rectangle (0, f_dn), (0, f_up), (1, f_up), (1, f_dn) to the card's contour [-]
  (0 for a rectangle); ``corner_top_right`` the same for the top-right corner alone;
* ``fill``: card area over the level rectangle's area ``(f_up - f_dn)`` [-].

Cards of the field set are read by :func:`read_ts` (the sktime ``.ts`` text format:
positions in m, loads in kN, trailing padding of zero position and zero load dropped) and
their labels mapped to the project's states by :data:`FIELD_LABELS`.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from rodpump.errors import ParameterError
from rodpump.units import parse_quantity

#: the 12 labels of the field set and the project's state of each
FIELD_LABELS = {
    "REGULAR_WORK": "normal",
    "GAS_EFFECTIVE": "gas_interference",
    "LIQUID_NOT_ENOUGH": "fluid_pound",
    "TRAVELLING_VALVE_LEAKAGE": "travelling_valve_leak",
    "STATIC_VALVE_LEAKAGE": "standing_valve_leak",
    "DOUBLE_VALVE_LEAKAGE": "double_valve_leak",
    "PUMP_UP_BANG": "hitting_top",
    "PUMP_DOWN_BANG": "hitting_bottom",
    "ROD_BROKEN": "rod_parting",
    "OIL_ROD_LEAKAGE": "tubing_leak",
    "OIL_TO_DENSE": "heavy_oil",
    "WORK_WITH_FLOAT": "flowing_well",
}
#: the nine common pump states, in the field set's order
NINE_STATES = tuple(list(FIELD_LABELS.values())[:9])
#: the twelve states the field set has
TWELVE_STATES = tuple(FIELD_LABELS.values())
#: names of :func:`card_stats`, in print order
STAT_NAMES = ("load_ratio", "min_max", "pickup_width", "unload_width", "ripple_rms",
              "ripple_freq", "hf_share", "knock_pos", "corner_rounding", "corner_top_right",
              "fill")


def read_ts(path):
    """Cards of an sktime ``.ts`` file of two dimensions (position, load) and a label.

    Parameters
    ----------
    path : path  The ``.ts`` file: header lines (``#``, ``@``), then after ``@data`` one
        card a line, ``p0,p1,...:L0,L1,...:LABEL``, positions [m], loads [kN].

    Returns
    -------
    list of (position_m, load_N, label)
        Position [m] and load [N] arrays (trailing padding samples with both position 0
        and load 0 dropped) and the label string.  A malformed line raises its
        :class:`ParameterError` (:func:`ts_records` keeps it and goes on).
    """
    out = []
    for _, rec in ts_records(path):
        if isinstance(rec, ParameterError):
            raise rec
        out.append(rec)
    return out


def ts_records(path):
    """``(line number, record)`` of every card line of a ``.ts`` file (see :func:`read_ts`):
    the record ``(position_m, load_N, label)``, or the :class:`ParameterError` of a line that
    is malformed (not three ``:``-fields, a non-numeric value, positions and loads of
    different lengths), so that one bad line does not hide the others."""
    kn = parse_quantity("1 kN", "load", "N")
    data = False
    try:
        text = Path(path).read_text()
    except (OSError, UnicodeDecodeError) as e:
        raise ParameterError(f"{path}: cannot be read as a .ts text file ({e})") from None
    for ln, line in enumerate(text.splitlines(), 1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        if not data:
            if s.lower().startswith("@data"):
                data = True
            continue
        parts = s.split(":")
        if len(parts) != 3:
            yield ln, ParameterError(f"{path}: line {ln} has {len(parts)} ':'-fields, "
                                     "expected 3 (positions:loads:label)")
            continue
        try:
            x = np.array([float(v) for v in parts[0].split(",")])
            F = np.array([float(v) for v in parts[1].split(",")])
        except ValueError:
            yield ln, ParameterError(f"{path}: line {ln} holds a non-numeric value")
            continue
        if x.size != F.size:
            yield ln, ParameterError(f"{path}: line {ln} has {x.size} positions and {F.size} "
                                     "loads (the same number is needed)")
            continue
        x, F = strip_padding(x, F)
        yield ln, (x, F * kn, parts[2].strip())


def strip_padding(x, F):
    """``x, F`` without the trailing samples where both are exactly 0 (record padding)."""
    x, F = np.asarray(x, float), np.asarray(F, float)
    pad = (x == 0.0) & (F == 0.0)
    n = x.size
    while n > 0 and pad[n - 1]:
        n -= 1
    return x[:n], F[:n]


def normalized(x, F):
    """One card rolled to start at its lowest position and scaled to the unit square.

    Parameters
    ----------
    x, F : array  Position [any length unit] and load [any force unit] over one cycle, in
        time order.

    Returns
    -------
    (u, f, i_top)
        ``u`` in [0, 1] (0 at the bottom), ``f`` in [0, 1], and the index of the top of
        the stroke (end of the upstroke).
    """
    x, F = np.asarray(x, float), np.asarray(F, float)
    if x.ndim != 1 or x.size != F.size or x.size < 8:
        raise ParameterError(f"a card needs position and load arrays of the same length >= 8, "
                             f"got {x.shape} and {F.shape}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(F))):
        raise ParameterError("the card holds non-finite values")
    if np.ptp(x) <= 0 or np.ptp(F) <= 0:
        raise ParameterError("the card spans no stroke or no load range")
    # the bottom: the first sample of the lowest position (several samples may share it)
    i0 = int(np.argmin(x))
    x, F = np.roll(x, -i0), np.roll(F, -i0)
    u = (x - x.min()) / np.ptp(x)
    f = (F - F.min()) / np.ptp(F)
    i_top = int(np.argmax(u))
    return u, f, i_top


def levels(u, f, i_top, lo: float = 0.3, hi: float = 0.7):
    """Upper and lower load levels: medians of ``f`` over ``lo <= u <= hi`` on the upstroke
    (``0..i_top``) and on the downstroke (``i_top..end``) [same unit as ``f``]."""
    up = slice(0, i_top + 1)
    dn = slice(i_top, None)
    mu = (u[up] >= lo) & (u[up] <= hi)
    md = (u[dn] >= lo) & (u[dn] <= hi)
    fu = float(np.median(f[up][mu])) if mu.any() else float(np.max(f[up]))
    fd = float(np.median(f[dn][md])) if md.any() else float(np.min(f[dn]))
    return fu, fd


def _crossing(u, g, level):
    """Position where ``g`` first reaches ``level`` going up (linear interpolation between
    samples) and the index after it; (nan, None) when it never does."""
    k = np.nonzero(g >= level)[0]
    if k.size == 0:
        return math.nan, None
    j = int(k[0])
    if j == 0:
        return float(u[0]), 0
    g0, g1 = g[j - 1], g[j]
    w = (level - g0) / (g1 - g0) if g1 != g0 else 1.0
    return float(u[j - 1] + w * (u[j] - u[j - 1])), j


def transition_width(u, f, rising: bool, f_from: float, f_to: float):
    """Stroke fraction from 10 % to 90 % of a load change along one line.

    Parameters
    ----------
    u, f : array  Normalised position and load of one line, in time order [-].
    rising : bool  True for a pick-up (load rises from ``f_from`` to ``f_to``), False for
        an unloading (falls).
    f_from, f_to : float  The levels before and after the change [-].

    Returns
    -------
    (width, j90)
        ``|u(90 %) - u(10 %)|`` [-] and the index where 90 % is reached (None if never).
    """
    d = f_to - f_from
    g = f if rising else -f
    a = f_from + 0.1 * d
    b = f_from + 0.9 * d
    if not rising:
        a, b = -a, -b
    if (b - a) <= 0:
        return math.nan, None
    u10, j10 = _crossing(u, g, a)
    if j10 is None:
        return math.nan, None
    u90, j90 = _crossing(u[j10:], g[j10:], b)
    if j90 is None:
        return math.nan, None
    return abs(u90 - u10), j10 + j90


def _ripple_segment(f_seg, n_cycle):
    """Residual of one line segment about a quadratic trend in time, its mean square and
    dominant frequency [1/cycle] (``n_cycle`` samples per cycle)."""
    m = f_seg.size
    if m < 8:
        return None, math.nan, math.nan
    t = np.arange(m, dtype=float)
    r = f_seg - np.polyval(np.polyfit(t, f_seg, 2), t)
    w = np.hanning(m)
    nfft = 16 * max(64, 1 << int(math.ceil(math.log2(m))))
    P = np.abs(np.fft.rfft((r - r.mean()) * w, nfft)) ** 2
    fr = np.fft.rfftfreq(nfft)  # cycles per sample
    # below one period over the segment a peak is the trend's leftover, not a ripple
    ok = fr >= 1.0 / m
    k = int(np.argmax(np.where(ok, P, -1.0)))
    return r, float(np.mean(r**2)), float(fr[k] * n_cycle)


def ripple(u, f, i_top, j_up=None, j_dn=None, tail: float = 0.05):
    """Ripple of the load lines: (RMS [fraction of the load range], dominant frequency
    [cycles per pumping cycle]).

    The upstroke from ``j_up`` (pick-up done; default 0) to where ``u`` exceeds
    ``1 - tail``, the downstroke from ``i_top + j_dn`` to where ``u`` falls below ``tail``;
    each about a quadratic trend in time.  The frequency is that of the line with the
    larger residual energy.
    """
    n = f.size
    up_u, up_f = u[:i_top + 1], f[:i_top + 1]
    dn_u, dn_f = u[i_top:], f[i_top:]
    a = j_up or 0
    e = np.nonzero(up_u[a:] >= 1.0 - tail)[0]
    seg_up = up_f[a:a + (int(e[0]) if e.size else up_f.size - a)]
    b = j_dn or 0
    e = np.nonzero(dn_u[b:] <= tail)[0]
    seg_dn = dn_f[b:b + (int(e[0]) if e.size else dn_f.size - b)]
    res = [_ripple_segment(s, n) for s in (seg_up, seg_dn)]
    ms = [(r[1], len(r[0]), r[2]) for r in res if r[0] is not None]
    if not ms:
        return math.nan, math.nan
    tot = sum(v * m for v, m, _ in ms) / sum(m for _, m, _ in ms)
    best = max(ms, key=lambda z: z[0] * z[1])
    return math.sqrt(tot), best[2]


def hf_share(F, harmonic: int = 12):
    """Share of the load's variance above ``harmonic`` of the cycle (uniform time samples
    of one periodic cycle) [-]."""
    F = np.asarray(F, float)
    P = np.abs(np.fft.rfft(F - F.mean())) ** 2
    tot = P[1:].sum()
    return float(P[harmonic + 1:].sum() / tot) if tot > 0 else math.nan


def knock_position(u, f, i_top):
    """Fraction of the downstroke travelled (0 top, 1 bottom) where the load falls fastest
    per sample (3-sample moving mean of the slope) [-]."""
    dn_u, dn_f = u[i_top:], f[i_top:]
    if dn_f.size < 4:
        return math.nan
    d = np.diff(dn_f)
    d = np.convolve(d, np.ones(3) / 3.0, mode="same")
    k = int(np.argmin(d))
    return float(1.0 - 0.5 * (dn_u[k] + dn_u[k + 1]))


def _point_segment_distance(p, a, b):
    """Distances from point ``p`` (2,) to the segments ``a[i] -> b[i]`` ((n, 2) each)."""
    ab = b - a
    L2 = np.einsum("ij,ij->i", ab, ab)
    t = np.where(L2 > 0, np.einsum("ij,ij->i", p - a, ab) / np.where(L2 > 0, L2, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    q = a + t[:, None] * ab
    return np.sqrt(np.einsum("ij,ij->i", p - q, p - q))


def corner_distances(u, f, f_up, f_dn):
    """Distances [-] from the corners (0, f_dn), (0, f_up), (1, f_up), (1, f_dn) of the
    level rectangle to the closed contour (bottom-left, top-left, top-right, bottom-right)."""
    P = np.column_stack([u, f])
    a, b = P, np.roll(P, -1, axis=0)
    return tuple(float(_point_segment_distance(np.array(c, float), a, b).min())
                 for c in ((0.0, f_dn), (0.0, f_up), (1.0, f_up), (1.0, f_dn)))


def card_stats(position, load) -> dict:
    """The card-shape statistics of the module docstring for one cycle of a surface card.

    Parameters
    ----------
    position : array  Polished-rod position over one cycle, time order [m].
    load : array  Polished-rod load, same instants [N] (``load_ratio`` and ``min_max`` are
        ratios of loads, so any force unit gives the same numbers).

    Returns
    -------
    dict
        :data:`STAT_NAMES` -> float (nan where a statistic is undefined on this card, e.g.
        ``load_ratio`` of a card whose lower level is not above zero).
    """
    x, F = np.asarray(position, float), np.asarray(load, float)
    u, f, i_top = normalized(x, F)
    i0 = int(np.argmin(x))
    Fr = np.roll(F, -i0)
    f_up, f_dn = levels(u, f, i_top)
    lo_N = float(Fr.min() + f_dn * np.ptp(Fr))
    up_N = float(Fr.min() + f_up * np.ptp(Fr))
    pw, j_up = transition_width(u[:i_top + 1], f[:i_top + 1], True, f_dn, f_up)
    uw, j_dn = transition_width(u[i_top:], f[i_top:], False, f_up, f_dn)
    rms, freq = ripple(u, f, i_top, j_up, j_dn)
    c = corner_distances(u, f, f_up, f_dn)
    area = 0.5 * abs(float(np.dot(u, np.roll(f, -1)) - np.dot(f, np.roll(u, -1))))
    box = f_up - f_dn
    return {
        "load_ratio": (up_N - lo_N) / lo_N if lo_N > 0 else math.nan,
        "min_max": float(F.min() / F.max()) if F.max() > 0 else math.nan,
        "pickup_width": pw,
        "unload_width": uw,
        "ripple_rms": rms,
        "ripple_freq": freq,
        "hf_share": hf_share(F),
        "knock_pos": knock_position(u, f, i_top),
        "corner_rounding": float(np.mean(c)),
        "corner_top_right": c[2],
        "fill": area / box if box > 0 else math.nan,
    }


def summarize(values):
    """(median, first quartile, third quartile) of the finite ``values`` (nan if none)."""
    v = np.asarray([a for a in values if a is not None and np.isfinite(a)], float)
    if v.size == 0:
        return math.nan, math.nan, math.nan
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    return float(med), float(q1), float(q3)
