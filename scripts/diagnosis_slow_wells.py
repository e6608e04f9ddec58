"""A labelled set of SLOW, WELL-DAMPED wells (N/N_0 0.03-0.12, Gibbs damping 0.3-0.8) for the card model.

    PYTHONPATH=src python scripts/diagnosis_slow_wells.py --out FILE.pkl [--wells 200]
        [--seed 41] [--nn0 0.03,0.12] [--damping 0.3,0.8] [--per-well 4] [--min-spm 2.5]
        [--start 0]

Why: every card of the default population (rodpump.states.population, frozen this stop)
rings -- its Gibbs damping factor is log-uniform 0.04-0.4 and few wells are slow for their
depth -- so the textbook rigid-rod parallelogram of a NORMAL surface card
(scripts/diagnosis_field_proxy.py) is answered normal only 23 % of the time, though slow,
shallow, well-damped wells, whose field cards look close to it, are common in the field.

What: wells ``sample_well(seed, i)`` with
* the crank slowed (gear ratio scaled) to ``N = r N_0`` with ``r`` uniform in ``--nn0``
  (default 0.03-0.12: slow for the depth; the population's own draw is lognormal around
  ~0.2), but not below ``--min-spm`` strokes/min (2.5; the slowest beam units run 2-3 SPM):
  where ``N_0`` is low, ``r`` is drawn in ``[max(lo, min_spm / N_0), hi]`` and a well whose
  ``hi N_0`` is below ``min_spm`` is refused;
* the Gibbs damping factor replaced by a log-uniform draw in ``--damping`` (default
  0.3-0.8, the Couette term included): the upper part of the literature range and above it,
  as in wells with viscous or emulsified fluid, paraffin, or deviated strings whose
  rod-tubing drag acts as equivalent viscous damping (Gibbs' design value is ~0.05-0.1 for
  light oil in vertical wells; field-fitted factors of 0.3-1 are reported for viscous and
  deviated wells).  This is a physically plausible range, NOT fitted to the field proxy;
* ``--per-well`` (4) of the nine common states at random severities, simulated to periodic
  steady state and measured by the field sensor models, exactly as
  scripts/diagnosis_fast_wells.py does (its ``fast_samples``).

Rows: the columns of a rodpump.dataset sample plus ``nn0``, ``damping_factor``;
``well_id`` = 910,000,000 + 100,000 seed + i (apart from the population sets' and the fast
wells' ids), a pickle that ``rodpump diagnose train --extra-data`` reads.  Seeds: 41 for
training, 42 for the held-out check (never 9/10, the final sets' seeds; 31/32 are the fast
wells').
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from diagnosis_fast_wells import COMMON, fast_samples, write_rows  # noqa: E402

NN0 = (0.03, 0.12)
DAMPING = (0.3, 0.8)
MIN_SPM = 2.5


def slow_well_id(seed: int, i: int) -> int:
    """Integer well id of slow well ``i`` of ``seed``."""
    return 910_000_000 + int(seed) * 100_000 + int(i)


def slow_samples(n_wells, seed, nn0=NN0, damping=DAMPING, per_well=4, min_spm=MIN_SPM,
                 start=0, progress=True):
    """Rows and refused runs of ``n_wells`` slow, well-damped wells (see the module doc)."""
    return fast_samples(n_wells, seed, nn0, start, progress, damping=damping, tag="slow",
                        well_id=slow_well_id, min_spm=min_spm, per_well=per_well)


def _pair(ap, name, text, lo_max=1e9):
    try:
        lo, hi = (float(v) for v in text.split(","))
    except ValueError:
        ap.error(f"{name} = {text!r}: two numbers lo,hi")
    if math.isnan(lo + hi) or not (0.0 < lo < hi < lo_max):
        ap.error(f"{name} = {text!r}: need 0 < lo < hi" + (f" < {lo_max:g}" if lo_max < 1e9 else ""))
    return lo, hi


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--wells", type=int, default=200)
    ap.add_argument("--seed", type=int, default=41)
    ap.add_argument("--start", type=int, default=0)
    ap.add_argument("--nn0", default=",".join(map(str, NN0)))
    ap.add_argument("--damping", default=",".join(map(str, DAMPING)))
    ap.add_argument("--per-well", type=int, default=4)
    ap.add_argument("--min-spm", type=float, default=MIN_SPM)
    a = ap.parse_args(argv)
    nn0 = _pair(ap, "--nn0", a.nn0, 1.0)
    damping = _pair(ap, "--damping", a.damping, 5.0)
    if not 1 <= a.per_well <= len(COMMON):
        ap.error(f"--per-well = {a.per_well}: 1 to {len(COMMON)}")
    if a.wells < 1:
        ap.error(f"--wells = {a.wells}: at least 1")
    if not (0.0 < a.min_spm < 20.0):
        ap.error(f"--min-spm = {a.min_spm}: 0 to 20 strokes/min")
    rows, failed = slow_samples(a.wells, a.seed, nn0, damping, a.per_well, a.min_spm, a.start)
    write_rows(a.out, rows, failed)


if __name__ == "__main__":
    main()
