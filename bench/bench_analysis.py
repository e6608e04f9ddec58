"""Benchmark of the card analysis (prints figures; no assertions).

    .venv/bin/python bench/bench_analysis.py [--cards 2000] [--points 200]

Prints, for 200-point cards of the seed-default well (a simulated surface card
resampled to the point count):

* Gibbs cards per second on one core: the bare wave-equation solve one card at a time,
  the same vectorised over a batch of cards, and the whole ``analyze_card`` (pump card,
  features, Goodman, buckling, torque, checks) -- against the target of 500 cards/s;
* the finite-difference method's time and its accuracy (RMS difference of the pump
  load from Gibbs with all harmonics, % of the load range) against its time grid;
* the figure of /work/shared/tools/machine_probe.py measured in the same process.
"""

from __future__ import annotations

import sys
import time

import numpy as np
from _probe import machine_probe as _probe  # noqa: E402  (bench/ is on sys.path)

from rodpump.analysis import StringModel, analyze_card, finite_difference, gibbs
from rodpump.cli import int_in, run_script, script_parser
from rodpump.config import load_preset
from rodpump.simulator.simulation import simulate


def main(argv=None):
    ap = script_parser(description=__doc__.splitlines()[0])
    ap.add_argument("--cards", type=int_in(1, 1_000_000), default=2000)
    ap.add_argument("--points", type=int_in(16, 4096), default=200)
    args = ap.parse_args(argv)
    p = load_preset("seed-default")
    r = simulate(p)
    c = r.last_cycle
    T = float(c["t_s"][-1] - c["t_s"][0])
    t = c["t_s"][:-1] - c["t_s"][0]
    tn = np.arange(args.points) * T / args.points
    h = np.interp(tn, t, c["polished_rod_position_m"][:-1])
    F = np.interp(tn, t, c["polished_rod_load_N"][:-1])
    m = StringModel.from_params(p)
    T0 = F + m.P_wh * m.A_pr
    # warm up (Numba compile of the torque and FD kernels)
    analyze_card(h, F, p, "gibbs", period_s=T)
    analyze_card(h, F, p, "fd", period_s=T)
    n = args.cards
    rng = np.random.default_rng(1)
    noise = rng.normal(0.0, 0.002 * np.ptp(F), (n, args.points))
    t0 = time.perf_counter()
    for i in range(n):
        gibbs(h, T0 + noise[i], T, m, n_harmonics=60)
    solo = n / (time.perf_counter() - t0)
    t0 = time.perf_counter()
    gibbs(np.broadcast_to(h, noise.shape), T0 + noise, T, m, n_harmonics=60)
    batch = n / (time.perf_counter() - t0)
    k = max(50, n // 10)
    t0 = time.perf_counter()
    for i in range(k):
        analyze_card(h, F + noise[i], p, "gibbs", period_s=T)
    full = k / (time.perf_counter() - t0)
    t0 = time.perf_counter()
    for i in range(k):
        analyze_card(h, F + noise[i], p, "gibbs", period_s=T, torque=False)
    full_nt = k / (time.perf_counter() - t0)
    # baseline in the same process: the string model (and the simulator's model behind
    # it) rebuilt for every card, as before the per-well cache
    from rodpump.analysis import analyze as _an

    t0 = time.perf_counter()
    for i in range(k):
        _an._cached_string_model.cache_clear()
        analyze_card(h, F + noise[i], p, "gibbs", period_s=T)
    full_nocache = k / (time.perf_counter() - t0)
    print(f"seed-default, {args.points}-point cards, Gibbs (60 harmonics), one core:")
    print(f"  wave equation only, one card at a time : {solo:9.0f} cards/s "
          f"({solo / 500:.1f}x the 500/s target)")
    print(f"  wave equation only, batch of {n:5d}     : {batch:9.0f} cards/s "
          f"({batch / solo:.1f}x one at a time)")
    print(f"  analyze_card (everything)              : {full:9.0f} cards/s "
          f"({full / 500:.2f}x target)")
    print(f"  analyze_card without torque            : {full_nt:9.0f} cards/s")
    print(f"  analyze_card, model rebuilt every card : {full_nocache:9.0f} cards/s "
          f"(baseline; the per-well cache gives {full / full_nocache:.2f}x)")
    ref = gibbs(h, T0, T, m)
    print("finite differences (Everitt-Jennings, Numba) against the time grid:")
    print(f"  {'grid':>6s} {'ms/card':>9s} {'RMS vs Gibbs [% of load range]':>32s}")
    from rodpump.analysis.wave import fd_max_points

    n_max = fd_max_points(m, T)
    print(f"  (largest grid the structural damping allows for this string: {n_max})")
    for nt in (200, 400, 800, 1600, 3200):
        if nt > n_max:
            break
        reps = 20
        t0 = time.perf_counter()
        for _ in range(reps):
            rf = finite_difference(h, T0, T, m, n_time=nt)
        dt = (time.perf_counter() - t0) / reps
        e = np.sqrt(np.mean((rf.T_bottom - ref.T_bottom) ** 2)) / np.ptp(ref.T_bottom)
        print(f"  {max(nt, args.points):6d} {1e3 * dt:9.3f} {100 * e:32.4f}")
    pr = _probe()
    if pr is not None:
        print(f"machine probe (same process): {pr:.0f}x real time")


if __name__ == "__main__":
    sys.exit(run_script(main))
