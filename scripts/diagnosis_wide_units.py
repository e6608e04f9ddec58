"""Rebuild a labelled set of wells on pumping units of other proportions (power model).

    PYTHONPATH=src python scripts/diagnosis_wide_units.py --out FILE.parquet [--wells 450]
        [--seed 41] [--per-well 4] [--start 0]

The wells and why: :func:`rodpump.states.extra_wells.wide_samples` (A/C 0.80-1.80, P/C
1.00-1.55, counterweight re-balanced).  The shipped models are trained without them
(scripts/train_builtin_models.py ``--power-wide-units 0``); ``--power-wide-units N`` runs
this script first and trains both power CNNs also on its Parquet file.  How a power model reads
such wells: docs/studies/wide_units.py.
"""

from __future__ import annotations

import sys

from rodpump.cli import check_out_file_writable, int_in, run_script, script_parser
from rodpump.states.extra_wells import COMMON_STATES, wide_samples, write_rows


def main(argv=None):
    ap = script_parser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--wells", type=int_in(1, 100000), default=450)
    ap.add_argument("--seed", type=int_in(0, 2**32 - 1), default=41)
    ap.add_argument("--per-well", type=int_in(1, len(COMMON_STATES)), default=4)
    ap.add_argument("--start", type=int_in(0, 100000), default=0)
    a = ap.parse_args(argv)
    check_out_file_writable("--out", a.out)  # before the simulations, not after them
    if a.wells < 1 or not 1 <= a.per_well <= len(COMMON_STATES):
        ap.error(f"--wells = {a.wells} (>= 1), --per-well = {a.per_well} (1-9)")
    rows, failed = wide_samples(a.wells, a.seed, a.per_well, a.start)
    print(write_rows(a.out, rows, failed))


if __name__ == "__main__":
    sys.exit(run_script(main))
