"""Benchmark of the REST service (rodpump serve): the API round trip of a 30 s simulation
after warm-up against the bare simulate() call in this process (the baseline), and the
health endpoint's latency idle and while 20 clients simulate at once.

    PYTHONPATH=src python bench/bench_app.py [--workers 2] [--repeat 7]

The browser's click-to-plotted-card time (the issue's <= 1 s target) is measured by
tests/test_app_browser.py and printed there; this script measures the server's share.
Prints the figure of /work/shared/tools/machine_probe.py measured in the same process
when that file exists (machines of the same kind differ by 2-3x).
"""

from __future__ import annotations

import socket
import statistics
import sys
import threading
import time

from _probe import machine_probe as _probe  # noqa: E402  (bench/ is on sys.path)

from rodpump.cli import int_in, run_script, script_parser


def main():
    ap = script_parser()
    ap.add_argument("--workers", type=int_in(1, 64), default=2)
    ap.add_argument("--repeat", type=int_in(1, 1000), default=7)
    args = ap.parse_args()
    import httpx
    import uvicorn

    import rodpump
    from rodpump.app.server import create_app
    from rodpump.simulator.simulation import simulate

    app = create_app(workers=args.workers)
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    url = f"http://127.0.0.1:{sock.getsockname()[1]}"
    srv = uvicorn.Server(uvicorn.Config(app, log_level="warning"))
    th = threading.Thread(target=srv.run, kwargs={"sockets": [sock]}, daemon=True)
    th.start()
    while not srv.started:
        time.sleep(0.05)
    t0 = time.perf_counter()
    app.state.pool.wait_ready(600)
    print(f"workers ready after {time.perf_counter() - t0:.1f} s")
    p = rodpump.load_preset("seed-default")
    simulate(p, cycles=3)
    base = []
    for _ in range(args.repeat):
        t = time.perf_counter()
        simulate(p, cycles=3)
        base.append(time.perf_counter() - t)
    api = []
    with httpx.Client(base_url=url, timeout=120) as c:
        c.post("/api/simulate", json={"sim_time_s": 30})  # warm-up
        for _ in range(args.repeat):
            t = time.perf_counter()
            r = c.post("/api/simulate", json={"sim_time_s": 30, "max_points": 2000})
            api.append(time.perf_counter() - t)
            assert r.status_code == 200
        size = len(r.content)
        idle = []
        for _ in range(20):
            t = time.perf_counter()
            c.get("/api/health")
            idle.append(time.perf_counter() - t)
    busy = []
    stop = threading.Event()

    def health():
        with httpx.Client(base_url=url, timeout=30) as c:
            while not stop.is_set():
                t = time.perf_counter()
                c.get("/api/health")
                busy.append(time.perf_counter() - t)
                time.sleep(0.02)

    def one(i):
        with httpx.Client(base_url=url, timeout=300) as c:
            c.post("/api/simulate", json={"sim_time_s": 30, "overrides": {
                "masses.counterweight_mass_kg": 4000.0 + 10 * i}})

    h = threading.Thread(target=health)
    h.start()
    t = time.perf_counter()
    ths = [threading.Thread(target=one, args=(i,)) for i in range(20)]
    for x in ths:
        x.start()
    for x in ths:
        x.join()
    wall20 = time.perf_counter() - t
    stop.set()
    h.join()
    probe = _probe()
    ms = lambda v: 1e3 * statistics.median(v)  # noqa: E731
    print(f"30 s simulation (3 cycles, seed-default, 30 elements), median of {args.repeat}:")
    print(f"  simulate() in this process (baseline) : {ms(base):8.1f} ms")
    print(f"  POST /api/simulate round trip         : {ms(api):8.1f} ms  "
          f"({statistics.median(api) / statistics.median(base):.1f}x the baseline; answer "
          f"{size / 1e3:.0f} kB of JSON)")
    print(f"health latency idle                     : {ms(idle):8.1f} ms median")
    print(f"20 clients x 30 s simulations at once   : {wall20:8.2f} s wall, {args.workers} workers;"
          f" health median {ms(busy):.1f} ms, max {1e3 * max(busy):.1f} ms ({len(busy)} probes)")
    if probe is not None:
        print(f"machine_probe: {probe:.0f}x real time")
    srv.should_exit = True
    th.join(20)


if __name__ == "__main__":
    sys.exit(run_script(main))
