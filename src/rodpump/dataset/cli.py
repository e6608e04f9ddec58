"""``rodpump dataset generate | info``."""

from __future__ import annotations

import json
import sys

from rodpump.cli import int_in


def _fmt_bytes(b: int) -> str:
    for unit in ("B", "kB", "MB", "GB"):
        if b < 1024 or unit == "GB":
            return f"{b:.0f} {unit}" if unit == "B" else f"{b:.1f} {unit}"
        b /= 1024
    return f"{b} B"


def _cmd_generate(args) -> int:
    from rodpump.cli import say_if_link
    from rodpump.dataset.generate import generate

    say_if_link("--out", args.out)
    try:
        rep = generate(args.n, args.out, seed=args.seed, states=args.states,
                       workers=args.workers, scheduler=args.scheduler, n_points=args.points,
                       per_well=args.per_well, n_elements=args.elements,
                       max_cycles=args.max_cycles, measurement=not args.no_measurement,
                       shard_size=args.shard_size, progress=not args.quiet)
    except KeyboardInterrupt:
        print(f"rodpump: interrupted; the finished shards in {args.out} are kept: rerun the same "
              f"command to resume", file=sys.stderr)
        return 130
    m = rep.manifest
    print(f"{rep.out}: {m['n_samples']} samples, {m['n_failed']} failed "
          f"({m['n_settled']} of {m['n_requested']} settled{'' if m['complete'] else ', INCOMPLETE'})"
          f"; this run {rep.n_new} new, {rep.n_skipped} already there, {rep.wall_s:.1f} s "
          f"({rep.samples_per_min:.0f} samples/min, {rep.executor})")
    if m["n_failed"]:
        print(f"  failures by error: {m['failures_per_error']} (reasons in manifest.json)")
    return 0


def _cmd_info(args) -> int:
    from rodpump.dataset.info import info

    inf = info(args.dir)
    if args.json:
        print(json.dumps(inf.to_dict(), indent=1))
        return 0
    print(f"{inf.out}: {inf.n_samples} samples, {inf.n_failed} failed, "
          f"{'complete' if inf.complete else 'INCOMPLETE'} ({inf.n_samples + inf.n_failed} of "
          f"{inf.n_requested} settled); {inf.n_wells} wells; {inf.n_points} points per cycle; "
          f"seed {inf.seed}")
    print(f"  size {_fmt_bytes(inf.bytes)} in {inf.n_shards} shards; states from "
          f"{inf.states_source}; physics {inf.physics_hash}")
    print("  samples per state:")
    w = max([len(k) for k in inf.counts_per_state] + [5])
    for k, v in inf.counts_per_state.items():
        print(f"    {k:{w}s} {v:7d}")
    combos = {k: v for k, v in inf.counts_per_combination.items() if "+" in k}
    if combos:
        print("  combinations:")
        for k, v in combos.items():
            print(f"    {k} {v}")
    if inf.failures_per_error:
        print("  failures by error: " + ", ".join(f"{k} {v}" for k, v in inf.failures_per_error.items()))
    if inf.ranges:
        from rodpump.units import display, display_unit

        units = getattr(args, "units", "si") or "si"
        print(f"  ranges (min / median / max{', field units' if units == 'field' else ''}):")
        for k, (lo, med, hi, unit) in inf.ranges.items():
            kind = _RANGE_KIND.get(k)
            if units == "field" and kind is not None:
                f = 1.0 / 86400.0 if k == "production" else 1.0   # m^3/d -> m^3/s
                lo, med, hi = (display(v * f, kind, units) for v in (lo, med, hi))
                unit = display_unit(kind, units)
            print(f"    {k:20s} {lo:12.4g} {med:12.4g} {hi:12.4g}  {unit}")
    return 0


#: kind of quantity (rodpump.units.DISPLAY_UNITS) of the ranges ``dataset info`` prints
_RANGE_KIND = {"pump depth": "depth", "plunger diameter": "diameter", "fluid density": "density",
               "fluid viscosity": "viscosity", "counterweight mass": "mass", "stroke": "position",
               "PPRL": "load", "production": "rate", "mean motor power": "power"}


def add_commands(sub, well_args) -> None:
    ap = sub.add_parser("dataset", help="generate and inspect labelled training sets")
    dsub = ap.add_subparsers(dest="dataset_cmd", required=True)

    sp = dsub.add_parser("generate", help="simulate N labelled samples into Parquet shards "
                         "(resumes an interrupted set in the same folder)")
    sp.add_argument("--n", type=int_in(1, 10_000_000), required=True, help="number of samples")
    sp.add_argument("--out", required=True, help="output folder (an existing set is resumed)")
    sp.add_argument("--seed", type=int_in(0, 2**63 - 1), default=0, help="seed of the set (default 0)")
    sp.add_argument("--states", help="comma-separated states to draw from, '+' combines "
                    "(e.g. normal,gas_interference,travelling_valve_leak+gas_interference); "
                    "default all (see `rodpump states`)")
    sp.add_argument("--workers", type=int_in(1, 1024), help="local worker processes (default: all cores)")
    sp.add_argument("--scheduler", metavar="ADDRESS",
                    help="run on this dask.distributed scheduler (e.g. tcp://host:8786)")
    sp.add_argument("--points", type=int_in(16, 4096), default=200, help="points per cycle (default 200)")
    sp.add_argument("--per-well", type=int_in(1, 1000), default=4,
                    help="consecutive samples that share a well (default 4)")
    sp.add_argument("--elements", type=int_in(3, 500), help="rod elements (default: each well's own)")
    sp.add_argument("--max-cycles", type=int_in(3, 1000), default=25,
                    help="a sample not periodic after this many cycles is a failure (default 25)")
    sp.add_argument("--no-measurement", action="store_true",
                    help="do not store the measured (sensor-model) card and power curves")
    sp.add_argument("--shard-size", type=int_in(1, 100000), default=100,
                    help="samples per shard (default 100)")
    sp.add_argument("--quiet", action="store_true", help="no progress bar")
    sp.set_defaults(func=_cmd_generate)

    sp = dsub.add_parser("info", help="counts per state, parameter ranges and size of a set")
    sp.add_argument("dir", metavar="DIR", help="a set's folder (rodpump dataset generate)")
    sp.add_argument("--json", action="store_true", help="machine-readable output")
    sp.add_argument("--units", choices=("si", "field"), default="si",
                    help="units of the printed ranges (ft, in, lb, bbl/d, hp, ...; --json "
                         "stays SI)")
    sp.set_defaults(func=_cmd_info)
