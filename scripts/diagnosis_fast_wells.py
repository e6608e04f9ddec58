"""Rebuild the near-resonant wells (N/N_0 0.3-0.5) the shipped card model is also trained on.

    PYTHONPATH=src python scripts/diagnosis_fast_wells.py --out FILE.parquet [--wells 120]
        [--seed 31] [--nn0 0.3,0.5] [--start 0]

The wells and why: :func:`rodpump.states.extra_wells.fast_samples`.  The Parquet file is what
``rodpump diagnose train --extra-data`` reads (scripts/train_builtin_models.py: 200 wells,
seed 31; seed 32 for a held-out check).  Progress on stderr; the file is written
atomically at the end (plus ``FILE.failed.json``: the runs refused); ``--start`` resumes
a run in parts.
"""

from __future__ import annotations

import math
import sys

from rodpump.cli import check_out_file_writable, int_in, run_script, script_parser
from rodpump.states.extra_wells import NN0_FAST, fast_samples, write_rows


def main(argv=None):
    ap = script_parser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--wells", type=int_in(1, 100000), default=120)
    ap.add_argument("--seed", type=int_in(0, 2**32 - 1), default=31)
    ap.add_argument("--start", type=int_in(0, 100000), default=0)
    ap.add_argument("--nn0", default=",".join(map(str, NN0_FAST)))
    a = ap.parse_args(argv)
    check_out_file_writable("--out", a.out)  # before the simulations, not after them
    try:
        lo, hi = (float(v) for v in a.nn0.split(","))
    except ValueError:
        ap.error(f"--nn0 = {a.nn0!r}: two ratios lo,hi with 0 < lo < hi < 1")
    if not (0.0 < lo < hi < 1.0) or math.isnan(lo + hi):
        ap.error(f"--nn0 = {a.nn0!r}: two ratios 0 < lo < hi < 1")
    rows, failed = fast_samples(a.wells, a.seed, (lo, hi), a.start)
    print(write_rows(a.out, rows, failed))


if __name__ == "__main__":
    sys.exit(run_script(main))
