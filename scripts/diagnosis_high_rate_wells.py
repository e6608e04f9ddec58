"""Rebuild the high-rate wells the shipped card models are also trained on.

    PYTHONPATH=src python scripts/diagnosis_high_rate_wells.py --out FILE.parquet
        [--wells 150] [--seed 51] [--rate 80,300] [--per-well 4] [--start 0]

The wells and why: :func:`rodpump.states.extra_wells.high_rate_samples` (the pump sized for
a gross liquid rate log-uniform in 80-300 m^3/d, the population's other draws unchanged; 4
of the nine common states a well).  The Parquet file is what ``rodpump diagnose train
--extra-data`` reads (scripts/train_builtin_models.py: 150 wells, seed 51).
"""

from __future__ import annotations

import math
import sys

from rodpump.cli import check_out_file_writable, int_in, run_script, script_parser
from rodpump.states.extra_wells import COMMON_STATES, RATE_HIGH, high_rate_samples, write_rows
from rodpump.states.population import PRODUCTION_RANGE_M3D


def main(argv=None):
    ap = script_parser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--wells", type=int_in(1, 100000), default=150)
    ap.add_argument("--seed", type=int_in(0, 2**32 - 1), default=51)
    ap.add_argument("--start", type=int_in(0, 100000), default=0)
    ap.add_argument("--rate", default=",".join(f"{v:g}" for v in RATE_HIGH))
    ap.add_argument("--per-well", type=int_in(1, len(COMMON_STATES)), default=4)
    a = ap.parse_args(argv)
    check_out_file_writable("--out", a.out)  # before the simulations, not after them
    lo_r, hi_r = PRODUCTION_RANGE_M3D
    try:
        lo, hi = (float(v) for v in a.rate.split(","))
    except ValueError:
        ap.error(f"--rate = {a.rate!r}: two numbers lo,hi [m^3/d]")
    if math.isnan(lo + hi) or not (lo_r <= lo < hi <= hi_r):
        ap.error(f"--rate = {a.rate!r}: need {lo_r:g} <= lo < hi <= {hi_r:g} m^3/d")
    if not 1 <= a.per_well <= len(COMMON_STATES):
        ap.error(f"--per-well = {a.per_well}: 1 to {len(COMMON_STATES)}")
    if a.wells < 1:
        ap.error(f"--wells = {a.wells}: at least 1")
    rows, failed = high_rate_samples(a.wells, a.seed, (lo, hi), a.per_well, a.start)
    print(write_rows(a.out, rows, failed))


if __name__ == "__main__":
    sys.exit(run_script(main))
