"""``rodpump emulate bench | compare`` and ``rodpump realtime``."""

from __future__ import annotations

import math
import sys
from pathlib import Path

from rodpump.cli import float_in, int_in
from rodpump.errors import ParameterError


def _log(args):
    return (lambda s: print(s, file=sys.stderr, flush=True)) if not getattr(args, "quiet", False) \
        else None


def _fmt(v) -> str:
    return "n/a" if v is None else f"{v:.3g}"


def _units(args) -> str:
    return getattr(args, "units", "si") or "si"


def _speed(v, units: str) -> str:
    """A speed (or speed error) [rad/s] as text: rad/s (si) or rpm (field)."""
    from rodpump.units import display, display_unit

    return "n/a" if v is None else \
        f"{display(v, 'angular_speed', units):.4g} {display_unit('angular_speed', units)}"


def _table(cols: dict, units: str) -> dict:
    """emulation.csv's columns in ``units``: speeds rpm, motor torques ft-lb, powers hp, card
    in / lb for field (rodpump.units.columns_in)."""
    from rodpump.units import columns_in

    kinds = {k: "angular_speed" for k in cols if k.endswith("_rad_s")}
    kinds.update({k: "motor_torque" for k in cols if k.endswith("_Nm")})
    return columns_in(cols, units, kinds)


def _units_arg(sp):
    sp.add_argument("--units", choices=("si", "field"), default="si",
                    help="units of the console, the CSV columns and the figures: si (rad/s, Nm, "
                         "W, m, N) or field (rpm, ft-lb, hp, in, lb); the JSON stays SI")


def _bench_args(sp):
    sp.add_argument("--strategy", default="proposed",
                    choices=("proposed", "inverse", "speed_tracking", "disturbance"),
                    help="load-machine law: proposed (the well model driven by the measured "
                         "speed), inverse (inverse mechanical dynamics), speed_tracking (speed "
                         "loop on the model's speed), disturbance (disturbance observer); "
                         "default proposed")
    sp.add_argument("--drive-mode", default="motor", choices=("motor", "speed"),
                    help="drive machine follows the installation motor's torque (motor) or "
                         "regulates speed (speed); default motor")
    sp.add_argument("--bandwidth", type=float_in(0.1, 1e5, "Hz", or_inf=True), default=200.0, metavar="HZ",
                    help="current/torque-loop bandwidth of both converters [Hz]: [5, 300] for "
                         "the dq machines, inf = ideal (selects --machine-model lag); "
                         "default 200")
    sp.add_argument("--machine-model", choices=("dq", "lag"), default=None,
                    help="bench machines: dq (the project's motor model behind vector "
                         "control: speed, torques, voltages, currents simulated; default) or "
                         "lag (first-order torque loops, the reduced model)")
    sp.add_argument("--observer", type=float_in(0, None, "Hz"), default=None, metavar="HZ",
                    help="bandwidth of the bench PC's speed observer [Hz] (0 = raw encoder "
                         "speed); default 10 with --noise, else 0")
    sp.add_argument("--j-hat-factor", type=float_in(0.1, 10), default=1.0,
                    help="estimated / true bench inertia (the bench speed moves this much "
                         "more than the well's); default 1")
    sp.add_argument("--dt-slow", type=float_in(1e-5, 0.1, "s"), default=0.01,
                    help="slow step [s]; default 0.01")
    sp.add_argument("--dt-fast", type=float_in(1e-6, 0.01, "s"), default=1e-4,
                    help="fast step [s]; default 1e-4")
    sp.add_argument("--noise", action="store_true",
                    help="realistic measurements: 1000 ppr encoder, 0.05 rad/s and 0.1 Nm noise")
    sp.add_argument("--seed", type=int_in(0, 2**32 - 1), default=0, help="seed of the measurement noise")


def _bench_from_args(args):
    from rodpump.emulation.machines import BenchParams

    bw = args.bandwidth
    kw = dict(strategy=args.strategy, drive_mode=args.drive_mode,
              drive_torque_bandwidth_Hz=bw, load_torque_bandwidth_Hz=bw,
              J_hat_factor=args.j_hat_factor, dt_slow_s=args.dt_slow, dt_fast_s=args.dt_fast,
              seed=args.seed, speed_observer_Hz=args.observer,
              machine_model=args.machine_model or ("lag" if bw == math.inf else "dq"))
    if args.noise:
        kw.update(encoder_ppr=1000, speed_noise_rad_s=0.05, torque_noise_Nm=0.1)
    try:
        return BenchParams(**kw)
    except ParameterError as e:
        msg = str(e).replace("bench.drive_torque_bandwidth_Hz", "--bandwidth") \
            .replace("bench.J_hat_factor", "--j-hat-factor").replace("bench.dt_slow_s", "--dt-slow") \
            .replace("bench.dt_fast_s", "--dt-fast").replace("bench.seed", "--seed") \
            .replace("bench.speed_observer_Hz", "--observer") \
            .replace("bench.load_torque_bandwidth_Hz", "--bandwidth") \
            .replace("bench.machine_model = 'lag'", "--machine-model lag") \
            .replace("bench.machine_model = 'dq'", "--machine-model dq")
        raise ParameterError(msg) from None


def _out_dir(path) -> Path:
    from rodpump.io import make_output_folder

    return make_output_folder(path, "--out")


def _cmd_bench(args) -> int:
    from rodpump.emulation.emulate import emulate_bench, metrics_dict, state_params
    from rodpump.emulation.plots import write_bench_figures
    from rodpump.io import write_csv, write_json

    bench = _bench_from_args(args)
    p = state_params(args.state, args.preset, args.params, args.set)
    out = _out_dir(args.out)
    res = emulate_bench(p, bench, duration_s=args.duration, state=args.state,
                        progress=_log(args))
    m = metrics_dict(res)
    write_json(out / "metrics.json", m)
    cols = dict(res.records)
    cols["speed_sim_rad_s"] = res.speed_sim_rad_s
    cols["card_true_position_m"] = res.card_true.position_m
    cols["card_true_load_N"] = res.card_true.load_N
    cols["card_motor_position_m"] = res.card_motor.position_m
    cols["card_motor_load_N"] = res.card_motor.load_N
    cols["card_literal_load_N"] = res.card_motor_literal.load_N
    cols["card_phil_load_N"] = res.card_phil.load_N
    cols["card_valid"] = res.card_motor.valid.astype(float)
    un = _units(args)
    write_csv(out / "emulation.csv", _table(cols, un))
    files = ["metrics.json", "emulation.csv"] + write_bench_figures(res, out, p.name, un)
    print(f"{p.name} [{args.state}] on the bench: law {bench.strategy}, drive {bench.drive_mode}, "
          f"f_c {m['f_c']:.3f}, {m['steps']} slow steps of {bench.dt_slow_s:g} s, machines "
          f"{bench.machine_model}, speed observer "
          + (f"{bench.observer_Hz:g} Hz" if bench.observer_Hz > 0 else "off"))
    print(f"  speed RMS error vs simulated well {_speed(m['speed_rms_error_rad_s'], un)} "
          f"(speed swing {_speed(m['speed_ptp_sim_rad_s'], un)})")
    print(f"  card from motor measurements: RMS error {m['card_rms_error_percent']:.3g} % of the "
          f"load range (Eq. 4.29 literal {m['card_literal_4_29_rms_error_percent']:.3g} %, PHIL "
          f"{_fmt(m['card_phil_rms_error_percent'])} %)")
    print(f"  wrote {', '.join(str(out / f) for f in files)}")
    if not m["ok"]:
        print(f"rodpump: emulation failed: {m['problem']} (metrics.json has \"ok\": false; "
              "try a wider --bandwidth, a --j-hat-factor nearer 1 or another --strategy)",
              file=sys.stderr)
        return 3
    return 0


def _cmd_compare(args) -> int:
    from rodpump.emulation.emulate import compare_strategies, state_params
    from rodpump.io import atomic_write_text, write_json

    p = state_params(args.state, args.preset, args.params, args.set)
    out = _out_dir(args.out)
    from rodpump.simulator.simulation import simulate

    log = _log(args)
    if log:
        log(f"rodpump: periodic steady state of {p.name} ...")
    start = simulate(p)
    rows = compare_strategies(p, start=start, duration_s=args.duration, progress=log)
    write_json(out / "comparison.json", {"state": args.state, "rows": rows})
    from rodpump.units import display, display_unit

    un = _units(args)
    su = display_unit("angular_speed", un)
    lines = [f"| case | strategy | speed RMS error [{su}] | vs model [{su}] | card RMS [% range] |"
             " stable |", "|---|---|---|---|---|---|"]
    f = lambda v: "-" if v is None else f"{v:.3g}"  # noqa: E731
    fs = lambda v: "-" if v is None else f"{display(v, 'angular_speed', un):.3g}"  # noqa: E731
    for r in rows:
        lines.append(f"| {r['case']} | {r['strategy']} | {fs(r['speed_rms_error_rad_s'])} | "
                     f"{fs(r['speed_rms_error_vs_model_rad_s'])} | "
                     f"{f(r['card_rms_error_percent'])} | {'yes' if r['ok'] else 'NO'} |")
    atomic_write_text(out / "comparison.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"wrote {out / 'comparison.json'}, {out / 'comparison.md'}")
    return 0


def _parse_hostport(s: str):
    host, _, port = (s or "").rpartition(":")
    try:
        port_i = int(port)
    except ValueError:
        port_i = -1
    if not host or not 1 <= port_i <= 65535:
        raise ParameterError(f"--peer = {s!r} must be HOST:PORT with a port in [1, 65535]")
    return host, port_i


def _cmd_realtime(args) -> int:
    from rodpump.emulation.adapters import SimBenchAdapter, UdpAdapter, UdpBenchPeer
    from rodpump.emulation.controller import EmulationController
    from rodpump.emulation.emulate import state_params
    from rodpump.emulation.runner import run_loop, stderr_status
    from rodpump.io import write_json

    # options that only mean something together: refused instead of silently ignored
    if args.adapter == "sim" and (args.peer_sim or args.peer):
        raise ParameterError(f"--{'peer-sim' if args.peer_sim else 'peer'} is for --adapter "
                             f"udp|modbus; --adapter sim simulates the bench in this process")
    if args.peer and args.peer_sim:
        raise ParameterError("--peer and --peer-sim both given: --peer-sim starts its own peer "
                             "on loopback; give one of them")
    if args.misbehave and not args.peer_sim:
        raise ParameterError(f"--misbehave = {args.misbehave!r} needs --peer-sim (only the "
                             f"simulated peer can be made to misbehave)")
    if args.misbehave_after is not None and not args.misbehave:
        raise ParameterError("--misbehave-after needs --misbehave (the peer behaves otherwise)")
    if args.misbehave_after is None:
        args.misbehave_after = 1.0
    if args.adapter in ("udp", "modbus") and not args.peer_sim:
        if not args.peer:
            raise ParameterError(f"--peer HOST:PORT is required with --adapter {args.adapter} "
                                 "(or --peer-sim for a simulated bench on loopback)")
        addr = _parse_hostport(args.peer)
    if args.adapter == "modbus":
        from rodpump.emulation.modbus import require_pymodbus

        require_pymodbus()          # before the steady-state run, not after it
    bench = _bench_from_args(args)
    p = state_params(args.state, args.preset, args.params, args.set)
    out = _out_dir(args.out) if args.out is not None else None
    log = _log(args)
    if log:
        log(f"rodpump: periodic steady state of {p.name} ({args.state}) ...")
    ctl = EmulationController(p, bench)
    peer = None
    if args.adapter == "sim":
        ad = SimBenchAdapter(bench, ctl.initial_bench_state())
    else:
        from rodpump.emulation.modbus import ModbusBenchPeer, ModbusTcpAdapter

        Peer, Adapter = ((UdpBenchPeer, UdpAdapter) if args.adapter == "udp"
                         else (ModbusBenchPeer, ModbusTcpAdapter))
        if args.peer_sim:
            peer = Peer(bench, ctl.initial_bench_state(), bench.dt_slow_s,
                        misbehave=args.misbehave, after_s=args.misbehave_after).start()
            addr = peer.address
        ad = Adapter(addr)
    try:
        rep = run_loop(ctl, ad, args.duration, paced=True,
                       status=None if args.quiet else stderr_status,
                       rt_priority=args.rt_priority or None)
    finally:
        if peer is not None:
            peer.stop()
    if not args.quiet:
        sys.stderr.write("\n")
    d = rep.to_dict()
    d["state"] = args.state
    if len(ctl.rows) > 20:
        from rodpump.emulation.emulate import analyse

        m = analyse(ctl, rep, args.state).metrics
        d["against_simulator"] = {k: m[k] for k in (
            "speed_rms_error_rad_s", "speed_ptp_sim_rad_s", "card_rms_error_percent",
            "model_card_rms_error_percent", "card_phil_rms_error_percent")}
    print(f"realtime ({rep.adapter}): {rep.steps} steps of {rep.dt_slow_s:g} s in "
          f"{rep.duration_s:.2f} s, deadline misses {rep.deadline_misses}, max jitter "
          f"{rep.max_jitter_s * 1e3:.3f} ms, mean step work {rep.mean_step_compute_s * 1e3:.3f} ms"
          f", {rep.scheduling}"
          + (f"; FAIL-SAFE after: {rep.faults[0]['reason']}" if rep.fail_safe else ""))
    if "against_simulator" in d:
        a = d["against_simulator"]
        print(f"  against the integrated simulator: speed RMS error "
              f"{_speed(a['speed_rms_error_rad_s'], _units(args))}, model card "
              f"{a['model_card_rms_error_percent']:.3g} %, card from motor measurements "
              f"{_fmt(a['card_rms_error_percent'])} % of the load range")
    if out is not None:
        write_json(out / "realtime.json", d)
        print(f"  wrote {out / 'realtime.json'}")
    return 3 if rep.fail_safe else 0


def add_commands(sub, well_args) -> None:
    """Register ``emulate`` and ``realtime`` (see rodpump.cli.CAPABILITY_CLIS)."""
    from rodpump.emulation.emulate import FIG_STATES

    states = ", ".join(FIG_STATES) + ", or any spec of `rodpump states`"
    em = sub.add_parser("emulate", help="test-bench emulation of a well: a motor bench "
                                        "loaded as the well loads its motor")
    esub = em.add_subparsers(dest="emulate_cmd", required=True)
    sp = esub.add_parser("bench", help="emulate a well on the simulated bench; card from motor "
                                       "measurements; metrics and figures")
    well_args(sp)
    sp.add_argument("--state", default="normal", help=f"working state ({states})")
    sp.add_argument("--duration", type=float_in(0.01, 3600, "s"),
                    help="seconds of bench time (default one cycle)")
    sp.add_argument("--out", required=True, help="output folder")
    sp.add_argument("--quiet", action="store_true", help="no progress lines")
    _bench_args(sp)
    _units_arg(sp)
    sp.set_defaults(func=_cmd_bench, out_folder="out")

    sp = esub.add_parser("compare", help="table of the load-emulation strategies' tracking "
                                         "errors, noise and parameter sensitivity")
    well_args(sp)
    sp.add_argument("--state", default="normal", help=f"working state ({states})")
    sp.add_argument("--duration", type=float_in(0.01, 3600, "s"), help="seconds per case (default one cycle)")
    sp.add_argument("--out", required=True, help="output folder")
    sp.add_argument("--quiet", action="store_true", help="no progress lines")
    _units_arg(sp)
    sp.set_defaults(func=_cmd_compare, out_folder="out")

    sp = sub.add_parser("realtime", help="real-time emulation paced to the wall clock")
    well_args(sp)
    sp.add_argument("--adapter", default="sim", choices=("sim", "udp", "modbus"),
                    help="bench I/O: sim (simulated bench), udp (datagram peer) or modbus "
                         "(Modbus TCP server: drive gateway, PLC, DAQ; register map in "
                         "rodpump.emulation.modbus)")
    sp.add_argument("--peer", metavar="HOST:PORT",
                    help="UDP peer or Modbus TCP server address (--adapter udp|modbus)")
    sp.add_argument("--peer-sim", action="store_true",
                    help="start a simulated bench peer on loopback (--adapter udp|modbus demo)")
    sp.add_argument("--misbehave", choices=("stall", "disconnect", "garbage"),
                    help="make the --peer-sim peer misbehave (fail-safe demonstration)")
    sp.add_argument("--misbehave-after", type=float_in(0, 86400, "s"), default=None, metavar="S",
                    help="bench time after which the peer misbehaves [s] (with --misbehave); "
                         "default 1")
    sp.add_argument("--state", default="normal", help=f"working state ({states})")
    sp.add_argument("--duration", type=float_in(0.01, 86400, "s"), required=True, help="seconds of wall time")
    sp.add_argument("--out", metavar="DIR", help="write DIR/realtime.json")
    sp.add_argument("--quiet", action="store_true", help="no status line")
    sp.add_argument("--rt-priority", type=int_in(0, 99), default=50, metavar="N",
                    help="run the loop under SCHED_FIFO priority N (1-99; Linux, needs "
                         "CAP_SYS_NICE, else normal scheduling and a note); 0 = normal "
                         "scheduling; default 50")
    _bench_args(sp)
    _units_arg(sp)
    sp.set_defaults(func=_cmd_realtime, out_folder="out")
