"""Benchmark of the training-set generator (prints figures; no assertions).

    .venv/bin/python bench/bench_dataset.py [--n 120] [--workers 2] [--seed 1] [--states ...]

Prints, for the mixed population plan (every working state, wells from
``rodpump.states.population``):

1. the baseline in this process: ``generate(..., workers=1)`` (one core, no pool) -> samples
   per minute per core;
2. the same plan on ``--workers`` local worker processes -> samples per minute on the
   machine, per core, the ratio to the baseline and the time 10,000 samples would take;
3. where the time of a sample goes (measured in this process by timing wrappers around the
   stages): planning (population well + state), the kernel (``kernel.run``), the rest of
   ``simulate`` (model build, convergence logic, summary, energy balance), resampling +
   converter estimates + measurement model + row building, and shard writing; plus cycles
   to the periodic state, steps per sample and the mean time per state;
4. the figure of ``/work/shared/tools/machine_probe.py`` measured in this process, so that
   figures from different (or differently loaded) machines compare as ratios.

The machine is shared: run it when it is quiet, or read the probe figure beside the rates.
"""

from __future__ import annotations

import collections
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from _probe import machine_probe as probe  # noqa: E402  (bench/ is on sys.path)

from rodpump.cli import int_in, run_script, script_parser


def stage_profile(cfg, n: int):
    """Per-stage wall time of ``n`` samples run in this process."""
    import rodpump.dataset.plan as plan_mod
    import rodpump.simulator.simulation as sim_mod
    from rodpump.dataset import sample as S
    from rodpump.simulator import kernel as K

    acc = collections.defaultdict(float)
    wrapped = []

    def wrap(mod, name, key):
        orig = getattr(mod, name)

        def f(*a, **kw):
            t0 = time.perf_counter()
            try:
                return orig(*a, **kw)
            finally:
                acc[key] += time.perf_counter() - t0

        setattr(mod, name, f)
        wrapped.append((mod, name, orig))

    wrap(plan_mod, "plan_sample", "plan (population well + state)")
    wrap(sim_mod, "simulate", "simulate (all)")
    wrap(K, "run", "kernel.run")
    wrap(S, "resample_cycle", "post: resample")
    wrap(S, "measure", "post: measurement model")
    wrap(S, "converter_estimates", "post: converter estimates")
    per_state = collections.defaultdict(list)
    cycles, steps, fails = [], [], 0
    t0 = time.perf_counter()
    try:
        for i in range(n):
            r = S.run_sample(cfg.to_dict(), i)
            if r.get("failure"):
                fails += 1
                continue
            per_state[r["state"]].append(r["_wall_s"])
            cycles.append(r["n_cycles"])
            steps.append(i)  # (index; turned into steps per cycle below)
    finally:
        for mod, name, orig in wrapped:
            setattr(mod, name, orig)
    total = time.perf_counter() - t0
    # integration steps: cycles x steps per nominal cycle (from the work estimate, outside
    # the timed loop)
    from rodpump.simulator.simulation import estimate_work

    steps = [estimate_work(plan_mod.plan_sample(cfg, i).params).steps_per_cycle for i in steps]
    return total, acc, per_state, cycles, fails, steps


def main(argv=None):
    ap = script_parser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int_in(1, 10_000_000), default=120, help="samples for the parallel run")
    ap.add_argument("--n-baseline", type=int_in(1, 10_000_000), default=None,
                    help="samples for the in-process baseline (default n/3)")
    ap.add_argument("--workers", type=int_in(1, 1024), default=2)
    ap.add_argument("--seed", type=int_in(0, 2**63 - 1), default=1)
    ap.add_argument("--states", default=None, help="comma-separated states (default all)")
    ap.add_argument("--points", type=int_in(16, 4096), default=200)
    a = ap.parse_args(argv)

    from rodpump.dataset import generate
    from rodpump.dataset.plan import DatasetConfig
    from rodpump.dataset.sample import warm_up

    states = [s for s in a.states.split(",")] if a.states else None
    print(f"rodpump dataset benchmark: mixed population plan, seed {a.seed}, "
          f"{'all states' if not states else ','.join(states)}, {a.points} points, "
          f"python {sys.version.split()[0]}, {os.cpu_count()} cores, load average "
          f"{' '.join(f'{x:.1f}' for x in os.getloadavg())}")
    t = time.perf_counter()
    warm_up()
    print(f"kernel load/compile in this process: {time.perf_counter() - t:.2f} s")
    pr0 = probe()
    if pr0 is not None:
        print(f"machine_probe (before): {pr0:.0f}x real time")

    nb = a.n_baseline or max(8, a.n // 3)
    with tempfile.TemporaryDirectory(prefix="rodpump-bench-ds-") as tmp:
        rb = generate(nb, Path(tmp) / "base", seed=a.seed, states=states, workers=1,
                      n_points=a.points, progress=False)
        base_rate = rb.samples_per_min
        print(f"\nbaseline, 1 core in this process: {nb} samples ({rb.n_failed} failed) in "
              f"{rb.wall_s:.1f} s -> {base_rate:.0f} samples/min per core "
              f"({base_rate / 60:.2f}/s)")
        rp = generate(a.n, Path(tmp) / "par", seed=a.seed, states=states, workers=a.workers,
                      n_points=a.points, progress=False)
        rate = rp.samples_per_min
        print(f"{a.workers} worker processes: {a.n} samples ({rp.n_failed} failed) in "
              f"{rp.wall_s:.1f} s (incl. pool start) -> {rate:.0f} samples/min, "
              f"{rate / a.workers:.0f} per core; x{rate / base_rate:.2f} the baseline")
        print(f"  10,000 samples at this rate: {10000 / rate:.1f} min (target <= 5 min on 2 cores,"
              f" i.e. >= 2000 samples/min)")
        # per-sample timing recorded by the workers in the shards
        import json

        import pyarrow.parquet as pq

        tim = []
        for f in sorted((Path(tmp) / "par" / "shards").glob("part-*.parquet")):
            meta = json.loads(pq.read_metadata(f).metadata[b"rodpump.dataset"])
            tim += meta["timing"]
        tim = np.array(tim, dtype=float)
        if tim.size:
            print(f"  in the workers: {tim[:, 1].mean() * 1e3:.0f} ms per sample, of which "
                  f"simulate() {tim[:, 2].mean() * 1e3:.0f} ms; sum of sample times / wall / "
                  f"workers = {tim[:, 1].sum() / rp.wall_s / a.workers:.2f} (pool efficiency)")
        size = sum(f.stat().st_size for f in (Path(tmp) / "par").rglob("*.parquet"))
        print(f"  storage: {size / max(rp.n_samples, 1) / 1024:.1f} kB per sample on disk")

    cfg = DatasetConfig(seed=a.seed + 1000, states=tuple(states or ()), n_points=a.points)
    m = max(8, a.n // 4)
    total, acc, per_state, cycles, fails, spc = stage_profile(cfg, m)
    print(f"\nwhere the time goes ({m} samples in this process, {total / m * 1e3:.0f} ms per "
          f"sample, {fails} failed):")
    sim_all = acc.pop("simulate (all)")
    rows = [("plan (population well + state)", acc["plan (population well + state)"]),
            ("kernel.run (RK4 integration)", acc["kernel.run"]),
            ("simulate: rest (build, convergence, summary)", sim_all - acc["kernel.run"]),
            ("post: resample", acc["post: resample"]),
            ("post: converter estimates", acc["post: converter estimates"]),
            ("post: measurement model", acc["post: measurement model"])]
    rest = total - sum(v for _, v in rows)
    rows.append(("other (row building, params JSON, ...)", rest))
    for k, v in rows:
        print(f"  {k:46s} {v / m * 1e3:8.1f} ms  {100 * v / total:5.1f} %")
    c = np.array(cycles)
    print(f"  cycles to the periodic state: mean {c.mean():.1f}, median {np.median(c):.0f}, "
          f"max {c.max()}; share of samples needing > 6 cycles: {np.mean(c > 6):.0%}")
    if len(c):
        n_steps = float(np.sum(np.array(spc) * c))
        print(f"  integration steps per sample: mean {n_steps / len(c):,.0f} ({np.mean(spc):,.0f} per "
              f"cycle); kernel time per step {acc['kernel.run'] / n_steps * 1e6:.2f} us")
    print("  mean time per state [ms]:")
    for k, v in sorted(per_state.items(), key=lambda kv: -np.mean(kv[1])):
        print(f"    {k:24s} {np.mean(v) * 1e3:7.0f}  (n={len(v)})")
    pr1 = probe()
    if pr1 is not None:
        print(f"\nmachine_probe (after): {pr1:.0f}x real time")


if __name__ == "__main__":
    sys.exit(run_script(main))
