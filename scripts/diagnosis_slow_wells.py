"""Rebuild the slow, well-damped wells the shipped card model is also trained on.

    PYTHONPATH=src python scripts/diagnosis_slow_wells.py --out FILE.parquet [--wells 200]
        [--seed 41] [--nn0 0.03,0.12] [--damping 0.3,0.8] [--per-well 4] [--min-spm 2.5]
        [--start 0]

The wells and why: :func:`rodpump.states.extra_wells.slow_samples` (N/N_0 0.03-0.12, not
below 2.5 strokes/min; Gibbs damping 0.3-0.8; 4 of the nine common states a well).  The
Parquet file is what ``rodpump diagnose train --extra-data`` reads
(scripts/train_builtin_models.py: 150 wells, seed 41; seed 42 for a held-out check).
"""

from __future__ import annotations

import math
import sys

from rodpump.cli import check_out_file_writable, float_in, int_in, run_script, script_parser
from rodpump.states.extra_wells import (
    COMMON_STATES,
    DAMPING_SLOW,
    MIN_SPM_SLOW,
    NN0_SLOW,
    slow_samples,
    write_rows,
)


def _pair(ap, name, text, lo_max=1e9):
    try:
        lo, hi = (float(v) for v in text.split(","))
    except ValueError:
        ap.error(f"{name} = {text!r}: two numbers lo,hi")
    if math.isnan(lo + hi) or not (0.0 < lo < hi < lo_max):
        ap.error(f"{name} = {text!r}: need 0 < lo < hi" + (f" < {lo_max:g}" if lo_max < 1e9 else ""))
    return lo, hi


def main(argv=None):
    ap = script_parser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--wells", type=int_in(1, 100000), default=200)
    ap.add_argument("--seed", type=int_in(0, 2**32 - 1), default=41)
    ap.add_argument("--start", type=int_in(0, 100000), default=0)
    ap.add_argument("--nn0", default=",".join(map(str, NN0_SLOW)))
    ap.add_argument("--damping", default=",".join(map(str, DAMPING_SLOW)))
    ap.add_argument("--per-well", type=int_in(1, len(COMMON_STATES)), default=4)
    ap.add_argument("--min-spm", type=float_in(0, 60, "1/min", lo_open=True), default=MIN_SPM_SLOW)
    a = ap.parse_args(argv)
    check_out_file_writable("--out", a.out)  # before the simulations, not after them
    nn0 = _pair(ap, "--nn0", a.nn0, 1.0)
    damping = _pair(ap, "--damping", a.damping, 5.0)
    if not 1 <= a.per_well <= len(COMMON_STATES):
        ap.error(f"--per-well = {a.per_well}: 1 to {len(COMMON_STATES)}")
    if a.wells < 1:
        ap.error(f"--wells = {a.wells}: at least 1")
    if not (0.0 < a.min_spm < 20.0):
        ap.error(f"--min-spm = {a.min_spm}: 0 to 20 strokes/min")
    rows, failed = slow_samples(a.wells, a.seed, nn0, damping, a.per_well, a.min_spm, a.start)
    print(write_rows(a.out, rows, failed))


if __name__ == "__main__":
    sys.exit(run_script(main))
