"""Benchmark of the real-time runner (prints figures; no assertions).

    .venv/bin/python bench/bench_realtime.py [--minutes 10] [--adapter sim|udp] [--state normal]
        [--machine-model dq|lag] [--rt-priority 50]

Runs the bench emulation paced to the wall clock (slow step 0.01 s, fast step 1e-4 s, the
seed's Section 4.6.2) for ``--minutes`` and prints the deadline misses per minute, the
jitter distribution and the step work, and, as the baseline in the same process, the same
number of steps unpaced (pure compute: how much of the 10 ms budget one step uses), and
the cost of the simulated bench plant alone per slow step: the electrical ``dq`` machines
(motor model + vector control) against the reduced ``lag`` model, measured in the same
process.  It also prints the figure of /work/shared/tools/machine_probe.py when that script exists.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

import numpy as np

from rodpump.cli import float_in, int_in, run_script, script_parser
from rodpump.emulation.adapters import SimBenchAdapter, UdpAdapter, UdpBenchPeer
from rodpump.emulation.controller import EmulationController
from rodpump.emulation.emulate import state_params
from rodpump.emulation.machines import BenchParams
from rodpump.emulation.runner import run_loop
from rodpump.simulator.simulation import simulate

PROBE = "/work/shared/tools/machine_probe.py"


def main():
    ap = script_parser()
    ap.add_argument("--minutes", type=float_in(0, 1440, "min", lo_open=True), default=10.0)
    ap.add_argument("--adapter", choices=("sim", "udp"), default="sim")
    ap.add_argument("--state", default="normal")
    ap.add_argument("--machine-model", choices=("dq", "lag"), default="dq")
    ap.add_argument("--rt-priority", type=int_in(1, 99), default=None,
                    help="SCHED_FIFO priority of the loop (default: normal scheduling)")
    a = ap.parse_args()
    if os.path.exists(PROBE):
        out = subprocess.run([sys.executable, PROBE], capture_output=True, text=True)
        print("machine_probe:", (out.stdout or out.stderr).strip().replace("\n", " | "))
    p = state_params(a.state)
    sim = simulate(p)
    b = BenchParams(machine_model=a.machine_model)
    dur = 60.0 * a.minutes

    # the bench plant alone: dq (electrical) against lag (reduced model), same process
    c0 = EmulationController(p, b, start=sim)
    cost = {}
    for model in ("lag", "dq"):
        bb = b.replace(machine_model=model)
        pl = SimBenchAdapter(bb, c0.initial_bench_state()).plant
        pl.refs = c0.first_references()
        pl.advance(bb.dt_slow_s)
        n = 2000
        t0 = time.perf_counter()
        for _ in range(n):
            pl.advance(bb.dt_slow_s)
        cost[model] = (time.perf_counter() - t0) / n
    print(f"bench plant per slow step: dq {cost['dq'] * 1e3:.3f} ms, lag "
          f"{cost['lag'] * 1e3:.3f} ms (dq / lag {cost['dq'] / cost['lag']:.1f}); dq = "
          f"{cost['dq'] / b.dt_slow_s:.1%} of the {b.dt_slow_s * 1e3:.0f} ms budget")

    def make():
        c = EmulationController(p, b, start=sim)
        if a.adapter == "sim":
            return c, SimBenchAdapter(b, c.initial_bench_state()), None
        peer = UdpBenchPeer(b, c.initial_bench_state(), b.dt_slow_s).start()
        return c, UdpAdapter(peer.address, stale_steps=50), peer

    # baseline: the same steps unpaced (compute only), capped at 60 s of bench time
    c, ad, peer = make()
    base = run_loop(c, ad, min(dur, 60.0), paced=False)
    if peer:
        peer.stop()
    print(f"baseline unpaced: {base.steps} steps, mean step work "
          f"{base.mean_step_compute_s * 1e3:.3f} ms, max {base.max_step_compute_s * 1e3:.3f} ms"
          f" = {base.mean_step_compute_s / b.dt_slow_s:.1%} of the {b.dt_slow_s * 1e3:.0f} ms "
          f"budget; x real time {base.simulated_s / base.duration_s:.1f}")
    c, ad, peer = make()
    rep = run_loop(c, ad, dur, paced=True, rt_priority=a.rt_priority)
    if peer:
        peer.stop()
    print(f"paced ({a.adapter}, {rep.scheduling}) {rep.steps} steps in {rep.duration_s:.1f} s wall: deadline "
          f"misses {rep.deadline_misses} = {rep.misses_per_minute:.2f} per minute "
          f"({rep.deadline_misses / rep.steps:.3%} of steps)")
    print(f"  jitter mean {rep.mean_jitter_s * 1e3:.3f} ms, p99 {rep.p99_jitter_s * 1e3:.3f} ms, "
          f"max {rep.max_jitter_s * 1e3:.3f} ms; step work mean "
          f"{rep.mean_step_compute_s * 1e3:.3f} ms, max {rep.max_step_compute_s * 1e3:.3f} ms")
    print(f"  fail-safe: {rep.fail_safe} {rep.faults[:1]}")
    print(f"  bench: machine model {b.machine_model}")
    print(f"  paced mean step work / unpaced: "
          f"{rep.mean_step_compute_s / base.mean_step_compute_s:.2f}")
    sys.exit(0)


if __name__ == "__main__":
    np.seterr(all="ignore")
    sys.exit(run_script(main))
