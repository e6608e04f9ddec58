"""Benchmark of the integrated simulator kernel (prints figures; no assertions).

    .venv/bin/python bench/bench_simulator.py [--elements 10 30 100] [--cycles 5] [--no-scipy]

For the seed-default well with the full motor model it prints: compile time of the
Numba kernel (in a fresh cache), wall time per simulated pumping cycle and the
multiple of real time, the scaling with the number of rod elements, and the same
model through ``scipy.integrate.solve_ivp`` (Radau, the stiff baseline) in the same
process, as a ratio.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time

# a fresh, private Numba cache so that the compile time is really measured
os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="rodpump-bench-")

import numpy as np  # noqa: E402

from rodpump.cli import int_in, run_script, script_parser
from rodpump.config import load_preset  # noqa: E402
from rodpump.simulator import kernel as K  # noqa: E402
from rodpump.simulator.simulation import simulate  # noqa: E402
from rodpump.simulator.well import build_model  # noqa: E402


def kernel_cycles(p, n_el, cycles, dt=None):
    """Converge the well, then time ``cycles`` more cycles of the bare kernel."""
    r = simulate(p, n_elements=n_el, dt_s=dt)
    M, _ = build_model(p, n_el)
    y = r.final_state.copy()
    t = float(r.last_cycle["t_s"][-1])
    mode = r.final_mode
    out_every = max(1, int(round(p.simulation.output_dt_s / r.dt_s)))
    buf = np.empty((int(2 * r.summary.cycle_time_s / (r.dt_s * out_every)) + 100, K.N_AUX))
    sim_time = 0.0
    t0 = time.perf_counter()
    for _ in range(cycles):
        t_start = t
        t, mode, rows, steps, status = K.run(y, mode, t, M, r.dt_s, y[K.PHI] + 2 * np.pi,
                                             t + 100.0, out_every, buf)
        sim_time += t - t_start
    wall = time.perf_counter() - t0
    return r, wall / cycles, sim_time / wall, M, y, mode, t


def main(argv=None):
    ap = script_parser(description=__doc__.splitlines()[0])
    ap.add_argument("--elements", type=int_in(2, 10000), nargs="+", default=[10, 30, 100])
    ap.add_argument("--cycles", type=int_in(1, 10000), default=5)
    ap.add_argument("--no-scipy", action="store_true")
    a = ap.parse_args(argv)
    p = load_preset("seed-default")
    print(f"rodpump kernel benchmark: {p.name}, full motor model (dq, Eq. 1.3), "
          f"python {sys.version.split()[0]}")

    t0 = time.perf_counter()
    simulate(p, cycles=1)
    t_first = time.perf_counter() - t0
    t0 = time.perf_counter()
    simulate(p, cycles=1)
    t_second = time.perf_counter() - t0
    print(f"compile (first call, empty cache) : {t_first - t_second:8.2f} s")

    print(f"\n{'elements':>8s} {'dt [ms]':>8s} {'wall/cycle [ms]':>16s} {'x real time':>12s}"
          f" {'simulate() to steady state [s]':>31s}")
    res = {}
    for n in a.elements:
        t0 = time.perf_counter()
        r, wpc, rt, M, y, mode, t = kernel_cycles(p, n, a.cycles)
        res[n] = (r, wpc, rt, M, y, mode, t)
        print(f"{n:8d} {r.dt_s * 1e3:8.3f} {wpc * 1e3:16.2f} {rt:12.0f} {r.wall_time_s:31.2f}"
              f"   ({r.n_cycles} cycles)")

    if not a.no_scipy:
        from rodpump.simulator.reference import run_reference

        n = 30 if 30 in res else a.elements[0]
        r, wpc, rt, M, y, mode, t = res[n]
        t0 = time.perf_counter()
        T, Y, modes, y1, m1, nfev = run_reference(M, y.copy(), mode, t, y[K.PHI] + 2 * np.pi,
                                                  method="Radau", rtol=1e-7)
        w_ref = time.perf_counter() - t0
        print(f"\nbaseline scipy solve_ivp(Radau, rtol=1e-7), {n} elements, same equations:")
        print(f"  wall/cycle {w_ref:8.2f} s, {nfev} rhs evaluations, "
              f"x real time {r.summary.cycle_time_s / w_ref:.2f}")
        print(f"  kernel speed-up over the baseline: {w_ref / wpc:,.0f}x")


if __name__ == "__main__":
    sys.exit(run_script(main))
