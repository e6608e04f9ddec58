"""``rodpump energy optimize-flux | flux-map | counterbalance | speed-profile | advise``.

Each command takes the same well arguments as ``rodpump simulate`` (``--preset``,
``--params``, ``--set``) and writes ``DIR/summary.json`` (plus CSV tables and, with
``--plot``, PNG figures) atomically.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from rodpump.cli import float_in, int_in, quantity_in
from rodpump.errors import ParameterError

SEED_TABLE_10 = {"energy_rated_flux_J": 65078.0, "energy_optimal_trajectory_J": 64123.0,
                 "fluid_per_cycle_m3_printed": 0.0575, "kWh_per_m3_printed": [0.314, 0.309],
                 "note": "the printed fluid volume is read as 0.00575 m3 (0.314 kWh/m3 would be "
                         "below the hydraulic minimum of lifting 1000 m)"}



def _times(v, f):
    """``v * f``, or ``None`` when ``v`` is ``None`` (no production: no per-volume value)."""
    return None if v is None else v * f


def _epv(e_J_m3, units: str = "si") -> str:
    """Energy per volume for the console: kWh/m3 (kWh/bbl in field units), or "no
    production"."""
    if e_J_m3 is None:
        return "no production"
    if units == "field":
        from rodpump.units import parse_quantity

        return f"{e_J_m3 * parse_quantity('1 bbl', 'bbl', 'm3') / 3.6e6:.3f} kWh/bbl"
    return f"{e_J_m3 / 3.6e6:.3f} kWh/m3"

def _units(args) -> str:
    return getattr(args, "units", "si") or "si"


#: motor-side columns whose SI suffix alone does not say the field unit (rodpump.units)
_MOTOR_KINDS = {"torque_Nm": "motor_torque", "speed_rad_s": "angular_speed",
                "torques_Nm": "motor_torque"}


def _table(cols: dict, units: str) -> dict:
    """A CSV table's columns in ``units`` (rodpump.units.columns_in; SI unchanged)."""
    from rodpump.units import columns_in

    kinds = {k: v for k, v in _MOTOR_KINDS.items() if k in cols}
    kinds.update({k: "angular_speed" for k in cols if k.startswith("speed_") and
                  k.endswith("_rad_s")})
    kinds.update({k: "motor_torque" for k in cols if "motor_torque" in k and k.endswith("_Nm")})
    return columns_in(cols, units, kinds)


def _text(msg: str, args) -> str:
    """A library message with its SI quantities in the command's ``--units``."""
    from rodpump.units import text_in

    return text_in(msg, _units(args))


def _q(v, kind, units, fmt):
    """``v`` [SI] as text in the display unit of ``kind`` (rodpump.units.display)."""
    from rodpump.units import display, display_unit

    return f"{display(v, kind, units):{fmt}} {display_unit(kind, units)}"


def _outdir(path) -> Path:
    from rodpump.io import make_output_folder

    return make_output_folder(path, "--out")


def _log(args):
    return None if getattr(args, "quiet", False) else (
        lambda s: print(s, file=sys.stderr, flush=True))


def _params(args):
    from rodpump.config import resolve_params

    return resolve_params(args.preset, args.params, args.set)


# ---------------------------------------------------------------------------------------
def _cmd_optimize_flux(args) -> int:
    from rodpump.energy.flux import cycle_load_from_result, optimize_flux_for_load, produced_volume_m3
    from rodpump.energy.losses import DriveLimits
    from rodpump.io import write_csv, write_json
    from rodpump.simulator.simulation import simulate

    p = _params(args)
    T_phi = args.T_phi
    from rodpump.simulator.supply import FLUX_FILTER_MIN_S

    if 0.0 < T_phi < FLUX_FILTER_MIN_S:
        raise ParameterError(f"--T-phi = {T_phi:g} s is outside the allowed range: 0 (no filter) "
                             f"or [{FLUX_FILTER_MIN_S:g}, 10] s")
    n_steps, n_levels, frac = args.steps, args.levels, args.min_flux
    price = args.price_per_kWh
    out = _outdir(args.out)
    log = _log(args)
    if args.drive == "vector":
        from rodpump.energy import vector_drive

        p = vector_drive(p)
    elif p.supply.flux_schedule is not None:
        from dataclasses import replace

        p = replace(p, supply=replace(p.supply, flux_schedule=None))  # the rated-flux run
    if log:
        log(f"rodpump: simulating {p.name} ({p.supply.kind} supply) to periodic steady state")
    r = simulate(p, progress=log)
    w = r.last_cycle["motor_speed_rad_s"]
    load = cycle_load_from_result(r, n_steps=n_steps)
    lim = DriveLimits.for_motor(p.motor, min_flux_fraction=frac)
    o = optimize_flux_for_load(load, p.motor, lim, T_phi_s=T_phi, n_levels=n_levels,
                               volume_per_cycle_m3=produced_volume_m3(r.summary))
    V = o.volume_per_cycle_m3
    table = o.table()
    for row in table:
        row["cost_per_m3"] = _times(row["kWh_per_m3"], price)
    runs = None
    notes = [] if r.summary.producing else [
        "no production: the well delivers less than 0.1 % of its pump displacement, so no "
        "energy per volume is given (kWh_per_m3 = null)"]
    from rodpump.energy import vector_drive
    from rodpump.energy.flux import optimal_flux_params

    if p.supply.kind != "vector":
        notes.append(f"the load was simulated on the well's own {p.supply.kind!r} supply, which "
                     "cannot set the flux: the flux trajectories (and their kernel runs) are "
                     "for the vector-controlled drive of the same well and motor")
    if args.kernel:
        from rodpump.energy.flux import run_flux_in_kernel

        if log:
            log("rodpump: running the single-level and the optimal flux trajectories in the simulator")
        runs = run_flux_in_kernel(p if p.supply.kind == "vector" else vector_drive(p), o, r)
    model = {"energy_rated_flux_J": o.rated.energy_J,
             "energy_seed_trajectory_J": o.seed.energy_J,
             "energy_optimal_J": o.optimal.energy_J, "saving_percent": o.saving_percent,
             "seed_saving_percent": o.seed_saving_percent, "table": table}
    if runs is not None:
        E = {k: v.energy_J for k, v in runs.items()}
        ktable = [dict(strategy=k, energy_J=v.energy_J, energy_no_credit_J=v.energy_no_credit_J,
                       motor_loss_J=v.motor_loss_J, fluid_m3=v.volume_per_cycle_m3,
                       kWh_per_m3=v.kWh_per_m3, cost_per_m3=_times(v.kWh_per_m3, price),
                       speed_ripple_percent=v.speed_ripple_percent,
                       model_energy_J=v.model_energy_J,
                       kernel_vs_model_percent=100.0 * (v.energy_J / v.model_energy_J - 1.0),
                       converter_loss_J=v.converter_loss_J,
                       energy_with_converter_loss_J=v.energy_J + v.converter_loss_J,
                       T_phi_s=v.T_phi_s) for k, v in runs.items()]
        head = {"energy_rated_flux_J": E["rated"], "energy_seed_trajectory_J": E["seed"],
                "energy_optimal_J": E["optimal"],
                "saving_percent": 100.0 * (1.0 - E["optimal"] / E["rated"]),
                "seed_saving_percent": 100.0 * (1.0 - E["seed"] / E["rated"]),
                "fluid_per_cycle_m3": runs["rated"].volume_per_cycle_m3, "table": ktable,
                "source": "kernel runs: the vector drive of the integrated simulator with "
                          "each flux schedule (seed: through the T_phi low-pass)"}
    else:
        head = dict(model, fluid_per_cycle_m3=V,
                    source="flux-oriented model on the rated-flux run's torque and speed")
    summ = {
        "well": p.name,
        **head,
        "model_estimate": model,
        "energy_no_credit_J": {t.name: t.energy_no_credit_J for t in (o.rated, o.seed, o.optimal)},
        "motor_loss_J": {t.name: t.loss_J for t in (o.rated, o.seed, o.optimal)},
        "seed_M_p_Nm": o.seed.M_p_Nm,
        "torque_levels_Nm": o.torque_levels,
        "limits": {"i_sd_n_A": lim.i_sd_n, "i_sd_min_A": lim.i_sd_min, "I_max_A": lim.I_max,
                   "v_max_V": lim.v_max},
        "T_phi_s": T_phi, "n_steps": n_steps, "n_levels": n_levels,
        "price_per_kWh": price,
        "simulated_energy_J": r.summary.energy_per_cycle_J,
        "supply": p.supply.kind,
        "speed_ripple_percent": float(100.0 * np.ptp(w) / np.mean(w)),
        "spm": r.summary.spm,
        "wall_time_seed_search_s": o.wall_time_seed_s,
        "wall_time_optimal_s": o.wall_time_optimal_s,
        "seed_table_10": SEED_TABLE_10,
        "model": "ideal rotor-flux-oriented vector control of the iron-loss motor (3.40) on "
                 "the torque and speed of the simulated cycle; converter losses neglected",
    }
    if runs is not None:
        summ["flux_schedules"] = {k: v.schedule for k, v in runs.items()}
    summ["notes"] = notes
    summ["optimal_params_file"] = "optimal-params.toml"
    write_json(out / "summary.json", summ)
    from rodpump.config import params_to_toml
    from rodpump.io import atomic_write_text

    q = (runs["optimal"].result.params if runs is not None
         else optimal_flux_params(p if p.supply.kind == "vector" else vector_drive(p), o, r))
    atomic_write_text(out / "optimal-params.toml",
                      "# the well on the vector drive with the optimal flux trajectory (SI); run "
                      "it with `rodpump simulate --params optimal-params.toml --out DIR`\n"
                      + params_to_toml(q))
    un = _units(args)
    write_csv(out / "trajectories.csv", _table({
        "t_s": load.t_s, "torque_Nm": load.tau_Nm, "speed_rad_s": load.w_m_rad_s,
        "i_md_rated_A": o.rated.i_md_A, "i_md_seed_A": o.seed.i_md_A,
        "i_md_optimal_A": o.optimal.i_md_A, "p_in_rated_W": o.rated.p_in_W,
        "p_in_seed_W": o.seed.p_in_W, "p_in_optimal_W": o.optimal.p_in_W}, un))
    files = ["summary.json", "trajectories.csv", "optimal-params.toml"]
    if runs is not None:
        cols = {}
        for k, v in runs.items():
            c = v.result.last_cycle
            cols[f"t_{k}_s"] = c["t_s"] - c["t_s"][0]
        n = min(len(a) for a in cols.values())
        kc = {}
        for k, v in runs.items():
            c = v.result.last_cycle
            kc[f"t_{k}_s"] = (c["t_s"] - c["t_s"][0])[:n]
            kc[f"p_in_{k}_W"] = c["motor_active_power_W"][:n]
            kc[f"flux_current_{k}_A"] = c["flux_current_A"][:n]
            kc[f"speed_{k}_rad_s"] = c["motor_speed_rad_s"][:n]
        write_csv(out / "kernel_runs.csv", _table(kc, un))
        files.append("kernel_runs.csv")
    if args.plot:
        _plot_flux(o, out / "flux.png", p.name, un)
        files.append("flux.png")
        if runs is not None:
            _plot_kernel(runs, out / "flux_kernel.png", p.name, un)
            files.append("flux_kernel.png")
    src = "kernel" if runs is not None else "model"

    def en(v):   # energy per cycle: J (si) or kWh (field)
        return f"{v:.0f} J" if un == "si" else _q(v, "energy", un, ".5f")

    print(f"{p.name}: energy per cycle ({src})  rated flux {en(head['energy_rated_flux_J'])}  "
          f"single-level search {en(head['energy_seed_trajectory_J'])} "
          f"({head['seed_saving_percent']:.2f} %)  optimal (DP) {en(head['energy_optimal_J'])} "
          f"({head['saving_percent']:.2f} %)")
    if all(row["kWh_per_m3"] is not None for row in head["table"]):
        fl = (f"{head['fluid_per_cycle_m3']:.5f} m3/cycle" if un == "si" else
              _q(head["fluid_per_cycle_m3"], "volume", un, ".4f") + "/cycle")
        print(f"  fluid {fl}; energy per volume " + "  ".join(
            f"{row['strategy']} {_epv(row['kWh_per_m3'] * 3.6e6, un)}" for row in head["table"]))
    else:
        print("  no production: no energy per volume")
    if runs is not None:
        print("  model estimate: " + "  ".join(
            f"{t.name} {en(t.energy_J)}" for t in (o.rated, o.seed, o.optimal)))
        print("  inverter loss (not in the energies above): " + "  ".join(
            f"{k} {en(v.converter_loss_J)}" for k, v in runs.items()))
    for n in notes:
        print(f"  note: {_text(n, args)}")
    print(f"  wrote {', '.join(str(out / f) for f in files)}")
    return 0


_STRATEGY = {"rated": "rated flux", "seed": "single-level search", "optimal": "optimal"}


def _plot_kernel(runs, path, well="", units="si"):
    """Fig. 3.20 from the kernel runs: input power at rated and optimal flux, difference,
    flux current (power in kW, or hp for ``units="field"``)."""
    from rodpump.units import display, display_unit

    pu = display_unit("power", units)

    def pw(v):
        return display(v, "power", units)

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rodpump.io import atomic_open

    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    ref = runs["rated"].result.last_cycle
    t0 = ref["t_s"] - ref["t_s"][0]
    style = {"rated": "-", "optimal": "-", "seed": ":"}
    for k, v in runs.items():
        c = v.result.last_cycle
        t = c["t_s"] - c["t_s"][0]
        ax[0].plot(t, pw(c["motor_active_power_W"]), style[k], label=f"{_STRATEGY.get(k, k)} "
                   f"({_q(v.energy_J, 'energy', units, '.1f' if units == 'si' else '.4f')})")
        ax[2].plot(t, c["flux_current_A"], style[k], label=_STRATEGY.get(k, k))
        if k != "rated":
            ax[1].plot(t0, pw(ref["motor_active_power_W"] - np.interp(t0, t,
                                                                       c["motor_active_power_W"])),
                       style[k], label=f"rated - {_STRATEGY.get(k, k)}")
    ax[0].set_ylabel(f"input power [{pu}]")
    ax[0].legend()
    ax[1].set_ylabel(f"difference [{pu}]")
    ax[1].legend()
    ax[2].set_ylabel("flux current |i_m| [A]")
    ax[2].set_xlabel("time in cycle [s]")
    ax[2].legend()
    fig.suptitle(f"{well + ': ' if well else ''}simulated vector drive, rated vs optimal flux")
    fig.tight_layout()
    with atomic_open(path, "wb") as f:
        fig.savefig(f, format="png", dpi=110)
    plt.close(fig)


def _plot_flux(o, path, well="", units="si"):
    from rodpump.units import display, display_unit

    pu = display_unit("power", units)

    def pw(v):
        return display(v, "power", units)

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rodpump.io import atomic_open

    t = o.load.t_s
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    ax[0].plot(t, pw(o.rated.p_in_W), label="rated flux")
    ax[0].plot(t, pw(o.optimal.p_in_W), label="optimal (DP)")
    ax[0].plot(t, pw(o.seed.p_in_W), ":", label="single-level search")
    ax[0].set_ylabel(f"input power [{pu}]")
    ax[0].legend()
    ax[1].plot(t, pw(o.rated.p_in_W - o.optimal.p_in_W), label="rated - optimal")
    ax[1].plot(t, pw(o.rated.p_in_W - o.seed.p_in_W), ":", label="rated - single-level")
    ax[1].set_ylabel(f"difference [{pu}]")
    ax[1].legend()
    ax[2].plot(t, o.rated.i_md_A, label="rated")
    ax[2].plot(t, o.optimal.i_md_A, label="optimal (DP)")
    ax[2].plot(t, o.seed.i_md_A, ":", label="single-level search")
    ax[2].set_ylabel("flux current i_md [A]")
    ax[2].set_xlabel("time in cycle [s]")
    ax[2].legend()
    fig.suptitle(f"{well + ': ' if well else ''}input power at rated and optimal flux (model)")
    fig.tight_layout()
    with atomic_open(path, "wb") as f:
        fig.savefig(f, format="png", dpi=110)
    plt.close(fig)


# ---------------------------------------------------------------------------------------
def _cmd_flux_map(args) -> int:
    from rodpump.energy.losses import (
        DriveLimits,
        brute_force_flux_map,
        exact_flux_map,
        optimal_flux_map,
    )
    from rodpump.errors import check_range
    from rodpump.io import write_csv, write_json

    p = _params(args)
    mp = p.motor
    frac, nt, nw = args.min_flux, args.torques, args.speeds
    lim = DriveLimits.for_motor(mp, min_flux_fraction=frac)
    w_base = 2 * math.pi * mp.rated_frequency_Hz / mp.pole_pairs
    un = _units(args)
    t_hi = args.max_torque  # Nm (quantity_in)
    if t_hi is None:
        from rodpump.simulator.motor import rated_point

        t_hi = 1.5 * float(rated_point(mp).torque_Nm)
    t_hi = check_range("--max-torque", t_hi, 1e-3, 1e6, unit="Nm")
    w_lo = args.min_speed
    out = _outdir(args.out)
    T = np.linspace(t_hi / nt, t_hi, nt)
    W = np.linspace(w_lo, 1.0, nw) * w_base
    m = optimal_flux_map(mp, T, W, lim)
    bf = brute_force_flux_map(mp, T, W)
    dev = float(np.max(np.abs(bf / m["psi_opt_Vs"] - 1.0)))
    ex = exact_flux_map(mp, T, W)
    dev_ex = float(np.max(np.abs(ex / m["psi_opt_Vs"] - 1.0)))
    rows = {"speed_rad_s": np.repeat(W, nt), "speed_fraction_of_base": np.repeat(W / w_base, nt),
            "torque_Nm": np.tile(T, nw), "psi_opt_Vs": m["psi_opt_Vs"].ravel(),
            "psi_constrained_Vs": m["psi_constrained_Vs"].ravel(),
            "psi_brute_force_Vs": bf.ravel(), "psi_exact_model_Vs": ex.ravel(),
            "flux_reduced": (m["psi_constrained_Vs"] < 0.999999 * m["psi_rated_Vs"]).ravel()
            .astype(float)}
    write_csv(out / "flux_map.csv", _table(rows, un))
    from rodpump.energy.losses import loss_coefficients, torque_limits

    mp1_base = torque_limits(loss_coefficients(mp, w_base), lim)["M_p1"]
    mp1_10 = torque_limits(loss_coefficients(mp, 0.1 * w_base), lim)["M_p1"]
    summ = {"well": p.name, "base_speed_rad_s": w_base, "psi_rated_Vs": m["psi_rated_Vs"],
            "i_sd_n_A": lim.i_sd_n, "i_sd_min_A": lim.i_sd_min,
            "torques_Nm": [float(T[0]), float(T[-1]), nt],
            "speeds_rad_s": [float(W[0]), float(W[-1]), nw],
            "M_p1_Nm": {"speeds_rad_s": W.tolist(), "M_p1_Nm": m["M_p1_Nm"].tolist()},
            "M_p1_at_base_speed_Nm": mp1_base, "M_p1_at_10_percent_base_speed_Nm": mp1_10,
            "seed_printed_M_p1_Nm": {"base_speed": 149.0, "10_percent_base_speed": 40.0},
            "brute_force_max_relative_deviation": dev,
            "exact_model_max_relative_deviation": dev_ex,
            "note": "flux reduction pays below M_p1 (Eq. (3.56)); above it the constrained "
                    "optimum is rated flux (Fig. 3.16)"}
    write_json(out / "summary.json", summ)
    files = ["summary.json", "flux_map.csv"]
    if args.plot:
        _plot_flux_map(m, W / w_base, out / "flux_map.png", p.name, un)
        files.append("flux_map.png")
    print(f"{p.name}: optimal rotor flux over {nt} torques (to "
          f"{_q(t_hi, 'motor_torque', un, '.0f')}) x {nw} speeds (base speed "
          f"{_q(w_base, 'angular_speed', un, '.1f')}); flux reduction pays below M_p1 = "
          f"{_q(mp1_base, 'motor_torque', un, '.1f')} at base speed, "
          f"{_q(mp1_10, 'motor_torque', un, '.1f')} at 10 % of it; (3.49) vs brute-force "
          f"minimum of (3.47): "
          f"{dev:.1e}; vs the exact loss of the motor model: {dev_ex:.1e}")
    print(f"  wrote {', '.join(str(out / f) for f in files)}")
    return 0


def _plot_flux_map(m, wf, path, well="", units="si"):
    import matplotlib

    from rodpump.units import display, display_unit

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rodpump.io import atomic_open

    T = display(m["torques_Nm"], "motor_torque", units)
    tu = display_unit("motor_torque", units)
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    for a, key, title in ((ax[0], "psi_opt_Vs", "optimal rotor flux (least motor loss)"),
                          (ax[1], "psi_constrained_Vs",
                           "within the drive's flux limits")):
        cs = a.contourf(T, wf, m[key], levels=20, cmap="viridis")
        fig.colorbar(cs, ax=a, label="psi_R [Vs]")
        a.set_xlabel(f"motor torque [{tu}]")
        a.set_ylabel("speed / base speed [-]")
        a.set_title(title, fontsize=9)
    ax[1].plot(display(m["M_p1_Nm"], "motor_torque", units), wf, "r-", lw=1.5,
               label="rated flux pays to the right of this torque")
    ax[1].set_xlim(T[0], T[-1])
    ax[1].legend(fontsize=8, loc="lower right")
    fig.suptitle(f"{well + ': ' if well else ''}optimal motor flux over torque and speed")
    fig.tight_layout()
    with atomic_open(path, "wb") as f:
        fig.savefig(f, format="png", dpi=110)
    plt.close(fig)


# ---------------------------------------------------------------------------------------
def _cmd_counterbalance(args) -> int:
    from dataclasses import asdict, replace

    from rodpump.energy.counterbalance import (
        counterbalance_study,
        radius_for_counterbalance_effect,
        radius_for_max_moment,
    )
    from rodpump.energy.flux import kwh_per_m3
    from rodpump.io import write_csv, write_json
    from rodpump.units import parse_quantity

    p = _params(args)
    price = args.price_per_kWh
    given = [a for a in ("cbe", "max_moment") if getattr(args, a) is not None]
    if len(given) > 1:
        raise ParameterError("--cbe and --max-moment both given: give at most one (each sets "
                             "the counterweight radius)")
    if args.cbe is not None:
        R = radius_for_counterbalance_effect(p, args.cbe)  # N (quantity_in)
        p = replace(p, masses=replace(p.masses, counterweight_radius_m=R))
    if args.max_moment is not None:
        R = radius_for_max_moment(p, args.max_moment)  # Nm (quantity_in)
        p = replace(p, masses=replace(p.masses, counterweight_radius_m=R))
    radii = None
    if args.radii is not None:
        try:
            radii = [parse_quantity(x, "--radii", "m") for x in args.radii.split(",")]
        except ParameterError:
            raise
        if len(set(radii)) < 3:
            raise ParameterError(f"--radii = {args.radii!r}: give at least 3 different radii")
    out = _outdir(args.out)
    rating = args.gearbox_rating  # Nm (quantity_in)
    st = counterbalance_study(p, radii=radii, n_points=args.points, span=args.span,
                              criterion=args.criterion, min_saving_percent=args.min_saving,
                              gearbox_rating_Nm=rating, progress=_log(args))
    c, r = st.current, st.recommended

    def kwh_m3(b):
        return kwh_per_m3(b.energy_J, b.volume_per_cycle_m3)

    summ = {
        "well": p.name,
        "criterion": st.criterion,
        "recommendation": st.recommendation(),
        "recommended_radius_m": r.radius_m,
        "recommended_counterbalance_effect_N": r.counterbalance_effect_N,
        "recommended_max_counterbalance_moment_Nm": r.max_counterbalance_moment_Nm,
        "saving_percent": st.saving_percent,
        "peak_torque_Nm": {"before": c.peak_torque_Nm, "after": r.peak_torque_Nm},
        "peak_torque_before_Nm": c.peak_torque_Nm,
        "peak_torque_after_Nm": r.peak_torque_Nm,
        "current": asdict(c),
        "recommended": asdict(r),
        "optimum_radius_m": st.optimum_radius_m,
        "gibbs_radius_m": st.gibbs_radius_m,
        "structural_unbalance_N": st.structural_unbalance_N,
        "minimum_bracketed": st.bracketed,
        "worth_moving": st.worth_moving,
        "torque_limit_Nm": st.torque_limit_Nm,
        "notes": st.notes,
        "price_per_kWh": price,
        "energy_per_m3_kWh": {"before": kwh_m3(c), "after": kwh_m3(r)},
        "cost_per_m3": {"before": _times(kwh_m3(c), price), "after": _times(kwh_m3(r), price)},
        "energy_no_credit_J": {"before": c.energy_no_credit_J, "after": r.energy_no_credit_J},
    }
    write_json(out / "summary.json", summ)
    cols = {k: np.array([getattr(b, k) for b in st.sweep]) for k in asdict(st.sweep[0])}
    write_csv(out / "sweep.csv", _table(cols, _units(args)))
    files = ["summary.json", "sweep.csv"]
    if args.plot:
        _plot_sweep(st, out / "counterbalance.png", p.name, _units(args))
        files.append("counterbalance.png")
    print(f"{p.name}: {st.recommendation(getattr(args, 'units', 'si') or 'si')}")
    for n in st.notes:
        print(f"  note: {_text(n, args)}")
    print(f"  wrote {', '.join(str(out / f) for f in files)}")
    return 0


def _plot_sweep(st, path, well="", units="si"):
    import matplotlib.pyplot as plt

    from rodpump.io import atomic_open

    fig = _sweep_figure(st, well, units)
    with atomic_open(path, "wb") as f:
        fig.savefig(f, format="png", dpi=110)
    plt.close(fig)


def _sweep_figure(st, well="", units="si"):
    """Energy per cycle (its own axis, so that a minimum of a fraction of a per cent shows),
    the up- and downstroke energies and the peak gearbox torque over the counterweight
    radius (cf. Figs. 1.18-1.19); kJ, m, kNm or (``units="field"``) kWh, in, kin-lb."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rodpump.units import display, display_unit

    def d(v, kind):
        return display(np.asarray(v, dtype=float), kind, units)

    eu, ru, tu = (display_unit(k, units) for k in ("energy", "position", "torque"))
    R = d([b.radius_m for b in st.sweep], "position")
    E = d([b.energy_J for b in st.sweep], "energy")
    fig, ax = plt.subplots(3, 1, figsize=(7, 9), sharex=True)
    ax[0].plot(R, E, "o-", color="C0", label="energy per cycle")
    rec = st.recommended
    rr, rc = float(d(rec.radius_m, "position")), float(d(st.current.radius_m, "position"))
    ax[0].plot(rr, d(rec.energy_J, "energy"), "*", ms=14, color="C3",
               label=f"recommended {rr:.3f} {ru} ({st.saving_percent:.2f} % less)")
    ax[0].plot(rc, d(st.current.energy_J, "energy"), "s", ms=8, mfc="none",
               color="k", label=f"present {rc:.3f} {ru}")
    span = float(E.max() - E.min())
    pad = max(span * 0.15, 1e-3 * float(E.mean()))
    ax[0].set_ylim(E.min() - pad, E.max() + pad)
    ax[0].set_ylabel(f"energy per cycle [{eu}]")
    ax[0].legend(fontsize=8, loc="upper center")
    ax[1].plot(R, d([b.energy_up_J for b in st.sweep], "energy"), "s--", label="upstroke")
    ax[1].plot(R, d([b.energy_down_J for b in st.sweep], "energy"), "^--", label="downstroke")
    ax[1].set_ylabel(f"energy per stroke [{eu}]")
    ax[1].legend(fontsize=8)
    ax[2].plot(R, d([b.peak_torque_Nm for b in st.sweep], "torque"), "o-", color="C2",
               label="peak gearbox torque")
    ax[2].set_ylabel(f"peak gearbox torque [{tu}]")
    ax[2].set_xlabel(f"counterweight radius [{ru}]")
    ax[2].legend(fontsize=8)
    for a in ax:
        a.axvline(rr, color="k", lw=0.8)
        a.grid(alpha=0.3)
    fig.suptitle(f"{well + ': ' if well else ''}energy and gearbox torque over the "
                 "counterweight radius")
    fig.tight_layout()
    return fig


def _plot_speed_profiles(st, path, well="", units="si"):
    """Energy per m3 (per bbl), production, PPRL and peak gearbox torque over the speed
    variation k (``units``: si or field)."""
    from rodpump.units import display, display_unit, to_field

    vol = 1.0 if units == "si" else to_field(1.0, "bbl")   # m3 per display volume unit
    vu = "m3" if units == "si" else "bbl"
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rodpump.io import atomic_open

    k = np.array([r.speed_variation for r in st.rows])
    order = np.argsort(k)
    k = k[order]

    def col(name, scale=1.0):  # None (no production) is not drawn
        return np.array([np.nan if getattr(st.rows[i], name) is None
                         else getattr(st.rows[i], name) for i in order], dtype=float) * scale

    fig, ax = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    ax[0, 0].plot(k, col("energy_per_m3_J", 1 / 3.6e6 / vol), "o-")
    ax[0, 0].set_ylabel(f"energy per {vu} [kWh/{vu}]")
    ax[0, 1].plot(k, display(col("volume_per_day_m3") / 86400.0, "rate", units), "o-",
                  color="C1")
    ax[0, 1].set_ylabel(f"production [{display_unit('rate', units)}]")
    ax[1, 0].plot(k, display(col("pprl_N"), "load", units), "o-", color="C2", label="PPRL")
    ax[1, 0].plot(k, display(col("mprl_N"), "load", units), "s--", color="C2", label="MPRL")
    ax[1, 0].set_ylabel(f"polished rod load [{display_unit('load', units)}]")
    ax[1, 0].legend(fontsize=8)
    ax[1, 1].plot(k, display(col("peak_gearbox_torque_Nm"), "torque", units), "o-", color="C3")
    ax[1, 1].set_ylabel(f"peak gearbox torque [{display_unit('torque', units)}]")
    for a in ax.ravel():
        a.axvline(st.best.speed_variation, color="k", lw=0.8)
        a.grid(alpha=0.3)
    for a in ax[1]:
        a.set_xlabel(f"speed variation k ({st.description}) [-]")
    fig.suptitle(f"{well + ': ' if well else ''}in-stroke speed variation on a V/f drive "
                 + ("(no production)" if st.saving_percent is None else
                    f"(best k = {st.best.speed_variation:.2f}, {st.saving_percent:.2f} % per m3)"))
    fig.tight_layout()
    with atomic_open(path, "wb") as f:
        fig.savefig(f, format="png", dpi=110)
    plt.close(fig)


# ---------------------------------------------------------------------------------------
def _cmd_speed_profile(args) -> int:
    from dataclasses import asdict

    from rodpump.config import resolve_params
    from rodpump.energy.speed import speed_profile_study
    from rodpump.io import write_csv, write_json

    p = resolve_params(args.preset, args.params, args.set)
    try:
        ks = [float(x) for x in args.variations.split(",")]
    except ValueError:
        raise ParameterError(f"--variations = {args.variations!r} is not a comma-separated "
                             "list of numbers in (0, 0.5]") from None
    for k in ks:
        if not 0.0 < k <= 0.5:
            raise ParameterError(f"--variations: {k:g} is outside the allowed range (0, 0.5]")
    price = args.price_per_kWh
    out = _outdir(args.out)
    st = speed_profile_study(p, ks, shape=args.shape, direction=args.direction,
                             rebalance=args.rebalance, progress=_log(args))
    b, c = st.best, st.baseline
    summ = {
        "well": p.name,
        "energy_J": b.energy_J,
        "saving_percent": st.saving_percent,
        "pprl_N": b.pprl_N,
        "best_speed_variation": b.speed_variation,
        "baseline": asdict(c),
        "best": asdict(b),
        "rows": [asdict(r) for r in st.rows],
        "energy_per_m3_kWh": {"constant_speed": _times(c.energy_per_m3_J, 1 / 3.6e6),
                              "best": _times(b.energy_per_m3_J, 1 / 3.6e6)},
        "cost_per_m3": {"constant_speed": _times(c.energy_per_m3_J, price / 3.6e6),
                        "best": _times(b.energy_per_m3_J, price / 3.6e6)},
        "price_per_kWh": price,
        "shape": st.shape, "direction": st.direction, "rebalanced": st.rebalanced,
        "model": "V/f converter supply of the integrated kernel, frequency profile "
                 f"'{st.shape}' ({st.description}) of relative variation k, same mean cycle "
                 "time; converter losses neglected",
    }
    write_json(out / "summary.json", summ)
    write_csv(out / "profiles.csv", _table(
              {k: np.array([np.nan if getattr(r, k) is None else getattr(r, k)
                            for r in st.rows], dtype=float) for k in asdict(st.rows[0])},
              _units(args)))
    from rodpump.units import display, display_unit

    un = getattr(args, "units", "si") or "si"

    def q(v, kind, fmt):
        return f"{display(v, kind, un):{fmt}} {display_unit(kind, un)}"

    ef = ".4f" if un == "field" else ".2f"
    lf = ".0f" if un == "field" else ".1f"
    print(f"{p.name}: constant speed {q(c.energy_J, 'energy', ef)}/cycle "
          f"({_epv(c.energy_per_m3_J, un)}, PPRL {q(c.pprl_N, 'load', lf)}, peak torque "
          f"{q(c.peak_gearbox_torque_Nm, 'torque', '.1f')})")
    for r in st.rows[1:]:
        print(f"  k = {r.speed_variation:.2f}: {q(r.energy_J, 'energy', ef)}/cycle  "
              f"{_epv(r.energy_per_m3_J, un)}  {q(r.volume_per_day_m3 / 86400.0, 'rate', '.1f')}"
              f"  PPRL {q(r.pprl_N, 'load', lf)}  peak torque "
              f"{q(r.peak_gearbox_torque_Nm, 'torque', '.1f')}")
    files = ["summary.json", "profiles.csv"]
    if args.plot:
        _plot_speed_profiles(st, out / "speed_profile.png", p.name, un)
        files.append("speed_profile.png")
    if st.saving_percent is None:
        print("  no production at constant speed: no energy per volume to compare")
    else:
        print(f"  best k = {b.speed_variation:.2f}: saves {st.saving_percent:.2f} % energy per m3")
    print(f"  wrote {', '.join(str(out / f) for f in files)}")
    return 0


# ---------------------------------------------------------------------------------------
def _cmd_advise(args) -> int:
    from rodpump.config import params_to_toml
    from rodpump.energy.advise import advise
    from rodpump.io import atomic_open, atomic_write_text, write_json
    from rodpump.units import table_in, to_field

    p = _params(args)
    if args.state:
        from rodpump.states import apply_states

        # the state fixes the reservoir (an inflow-limited state: its inflow) of the well as
        # it runs today; the levers then change the speed etc. of that well
        p = apply_states(p, args.state)
    price = args.price_per_kWh
    rating = args.gearbox_rating  # Nm (quantity_in)
    tol = args.tolerance / 100.0
    levers = None if args.levers is None else [x.strip() for x in args.levers.split(",")
                                                if x.strip()]
    from rodpump.energy.advise import LEVERS

    if levers == []:
        raise ParameterError(f"--levers = {args.levers!r} names no lever: give some of "
                             f"{', '.join(LEVERS)}, or leave --levers out for all")
    unknown = [x for x in levers or [] if x not in LEVERS]
    if unknown:
        raise ParameterError(f"--levers = {args.levers!r}: {unknown[0]!r} is not one of "
                             f"{', '.join(LEVERS)}")
    out = _outdir(args.out)
    log = _log(args)
    if log:
        log(f"rodpump: energy advice for {p.name} "
            f"({'held' if args.objective == 'held' else 'maximum'} production)")
    a = advise(p, objective=args.objective, production_tolerance=tol, gearbox_rating_Nm=rating,
               price_per_kwh=price, min_saving_percent=args.min_saving, levers=levers,
               front_end=args.front_end, progress=log)
    write_json(out / "summary.json", a.to_dict())
    keys = ("lever", "name", "spm", "m3_per_day", "kwh_per_m3", "peak_gearbox_torque_Nm",
            "goodman_loading", "fillage", "runtime_fraction", "cost_per_year", "drive",
            "front_end")
    rows = [a.today] + list(a.options)
    import csv

    # field units: bbl/d, kWh/bbl, in-lb (the SI columns' values times these factors)
    fcols = {"m3_per_day": ("bbl_per_day", to_field(1.0, "bbl")),
             "kwh_per_m3": ("kwh_per_bbl", 1.0 / to_field(1.0, "bbl")),
             "peak_gearbox_torque_Nm": ("peak_gearbox_torque_in_lb", to_field(1.0, "in-lb"))}
    head, cells = table_in(keys, [{k: getattr(o, k) for k in keys} for o in rows],
                           args.units, fcols, ".6g")
    with atomic_open(out / "options.csv") as fh:
        csv.writer(fh).writerows([head, *cells])
    files = ["summary.json", "options.csv"]
    rec, t = a.recommended, a.today
    if rec is not t:
        poc = "".join(f"# {k} = {v:g}\n" for k, v in rec.settings.items()
                      if k in ("fillage_set_point", "idle_time_s", "pumping_time_s",
                               "idle_fraction", "cycles_per_day", "restart_energy_J"))
        atomic_write_text(out / "recommended.toml",
                          f"# the recommended operating settings ({rec.name}); run them with\n"
                          f"#   rodpump simulate --params {out / 'recommended.toml'} --out DIR\n"
                          + poc + params_to_toml(a.recommended_params()))
        files.append("recommended.toml")
    field = args.units == "field"

    def vol(v):
        return f"{to_field(v / 86400.0, 'bbl/d'):8.1f} bbl/d" if field else f"{v:7.2f} m3/d"

    def epv(v):
        if v is None:
            return "      -"
        return f"{v / to_field(1.0, 'bbl'):7.3f} kWh/bbl" if field else f"{v:7.3f} kWh/m3"

    def torque(v):
        return f"{to_field(v, 'kin-lb'):7.0f} kin-lb" if field else f"{v / 1e3:6.1f} kNm"

    print(f"{p.name}: {a.objective} production; today {epv(t.kwh_per_m3)} at "
          f"{vol(t.m3_per_day)}, {t.spm:.2f} SPM, fillage {t.fillage:.2f}, peak gearbox torque "
          f"{torque(t.peak_gearbox_torque_Nm)} (limit {torque(a.gearbox_rating_Nm)})")
    for name, o in list(a.levers.items()) + [("joint", a.joint)]:
        sv = o.saving_percent(t)
        what = "not worth changing" if o is t else o.name
        print(f"  {name:13s} {epv(o.kwh_per_m3)} {vol(o.m3_per_day)} "
              f"{torque(o.peak_gearbox_torque_Nm)} {'' if sv is None else f'{sv:+5.1f} %'}  {what}")
    bf = a.brute_force
    print(f"  coarse-grid check ({bf['n_runs']} runs): best {epv(bf['best'].kwh_per_m3)}; "
          f"the joint optimum is {bf['gap_percent']:+.1f} % from it (positive: the grid is "
          "better)")
    sv = rec.saving_percent(t)
    print("  recommended: " + ("leave the well as it is" if rec is t else
                               f"{rec.name} ({sv:.1f} % less energy per volume, "
                               f"{t.cost_per_year - rec.cost_per_year:.0f} a year less at "
                               f"{price:g} per kWh)"))
    for n in a.notes:
        print(f"  note: {_text(n, args)}")
    print(f"  {a.n_simulations} simulations; wrote {', '.join(str(out / f) for f in files)}")
    return 0


# ---------------------------------------------------------------------------------------
def add_commands(sub, well_args) -> None:
    """Register ``rodpump energy ...``."""
    ep = sub.add_parser("energy", help="energy saving: optimal flux, counterbalance, speed "
                                           "profile, advice at held production")
    esub = ep.add_subparsers(dest="energy_cmd", required=True)

    def common(sp):
        well_args(sp)
        sp.add_argument("--out", required=True, help="output folder (new, empty or an earlier "
                                                     "result of rodpump; docs/security.md)")
        sp.set_defaults(out_folder="out")
        sp.add_argument("--plot", action="store_true", help="also write PNG figures")
        sp.add_argument("--quiet", action="store_true", help="no progress lines")
        sp.add_argument("--price-per-kWh", type=float_in(0, 100), default=0.10,
                        help="electricity price per kWh for the cost per m3 (default 0.10)")
        sp.add_argument("--units", choices=("si", "field"), default="si",
                        help="units of the console, the CSV tables' columns and the figures: "
                             "si (m, kN, kNm, Nm, kJ, kW, m3) or field (in, lb, kin-lb; motor "
                             "torque ft-lb, speed rpm; kWh, hp, bbl); summary.json stays SI")

    sp = esub.add_parser("optimize-flux",
                         help="motor flux over the stroke on a vector drive: rated flux vs a "
                              "single-level search vs the optimal trajectory (energy, kWh/m3)")
    common(sp)
    sp.add_argument("--T-phi", type=float_in(0, 10, "s"), default=0.1,
                    help="flux-reference low-pass time constant T_phi [s] (default 0.1)")
    sp.add_argument("--steps", type=int_in(20, 5000), default=240, help="time steps per cycle (default 240)")
    sp.add_argument("--levels", type=int_in(3, 400), default=60,
                    help="flux-current levels of the DP grid (default 60)")
    sp.add_argument("--drive", choices=("vector", "as-is"), default="vector",
                    help="simulate the load on the vector-controlled drive at rated flux "
                         "(default) or on the well's own supply")
    sp.add_argument("--min-flux", type=float_in(0.05, 1), default=0.3,
                    help="minimum flux current as a fraction of rated (default 0.3)")
    sp.add_argument("--no-kernel", dest="kernel", action="store_false",
                    help="do not run the single-level and the optimal trajectories in the "
                         "simulator's vector drive (report only the flux-oriented model's "
                         "estimate)")
    sp.set_defaults(func=_cmd_optimize_flux)

    sp = esub.add_parser("flux-map",
                         help="optimal rotor flux over torque and speed for the well's motor, "
                              "and where reducing the flux pays")
    common(sp)
    sp.add_argument("--torques", type=int_in(2, 2000), default=60, help="torque points (default 60)")
    sp.add_argument("--speeds", type=int_in(2, 2000), default=40, help="speed points (default 40)")
    sp.add_argument("--max-torque", type=quantity_in(1e-3, 1e6, "Nm"), default=None,
                    help="largest motor torque, e.g. 300 (Nm) or '220 ft-lb' (default 1.5 x "
                         "rated torque)")
    sp.add_argument("--min-speed", type=float_in(0.01, 1), default=0.1,
                    help="lowest speed as a fraction of the base (synchronous) speed "
                         "(default 0.1)")
    sp.add_argument("--min-flux", type=float_in(0.05, 1), default=0.3,
                    help="minimum flux current as a fraction of rated (default 0.3)")
    sp.set_defaults(func=_cmd_flux_map)

    sp = esub.add_parser("counterbalance",
                         help="cyclic load factor, balance, Gibbs' counterweight and the "
                              "counterweight radius of minimum energy")
    common(sp)
    sp.add_argument("--criterion", choices=("energy", "rms_current", "peak_torque"),
                    default="energy", help="what the recommendation minimises (default energy)")
    sp.add_argument("--points", type=int_in(3, 101), default=9, help="radii in the sweep (default 9)")
    sp.add_argument("--min-saving", type=float_in(0, 50, "%"), default=1.0,
                    help="below this saving [%%] the counterweight is not worth moving, unless "
                         "the move lowers the peak torque by 5 %% (default 1)")
    sp.add_argument("--gearbox-rating", type=quantity_in(1.0, 1e7, "Nm"), default=None,
                    help="peak-torque guard, e.g. '456 kin-lb' (default: today's peak torque)")
    sp.add_argument("--span", type=float_in(0.01, 0.9), default=0.35,
                    help="sweep +-span around the Gibbs estimate, relative (default 0.35)")
    sp.add_argument("--radii", help="explicit radii, e.g. 1.0,1.1,1.2 or '40 in,45 in,50 in'")
    sp.add_argument("--cbe", type=quantity_in(0, 1e7, "N", lo_open=True),
                    help="present counterbalance effect at the polished rod, e.g. "
                         "'11500 lb' or '52 kN' (sets the counterweight radius)")
    sp.add_argument("--max-moment", type=quantity_in(0, 1e7, "Nm", lo_open=True),
                    help="present maximum counterbalance moment, e.g. "
                         "'55 kNm' or '480 kin-lb' (sets the radius)")
    sp.set_defaults(func=_cmd_counterbalance)

    sp = esub.add_parser("speed-profile",
                         help="in-stroke speed profiles on a V/f drive (four shapes, both "
                              "directions): energy, PPRL, gearbox torque")
    common(sp)
    sp.add_argument("--variations", default="0.1,0.2,0.3",
                    help="relative frequency variations k to try, in (0, 0.5] "
                         "(default 0.1,0.2,0.3)")
    sp.add_argument("--shape", choices=("sine", "square", "bottom", "reversals"),
                    default="sine", help="profile shape (default sine; docs/energy.md)")
    sp.add_argument("--direction", type=int_in(-1, 1), choices=(1, -1), default=1,
                    help="+1: slower upstroke / bottom / reversals, -1: the opposite "
                         "(default +1)")
    sp.add_argument("--rebalance", action="store_true",
                    help="move the counterweight to each profile's Gibbs radius")
    sp.set_defaults(func=_cmd_speed_profile)

    sp = esub.add_parser("advise",
                         help="the operating choices (SPM, pump-off control, stroke, "
                              "counterweight, drive, flux, speed profile) at held production, "
                              "each simulated, and their joint optimum")
    common(sp)
    sp.add_argument("--state", metavar="NAME[:SEVERITY][+...]", default=None,
                    help="working state(s) of the well today, e.g. fluid_pound:0.5 (its "
                         "reservoir then stays as it is while the levers change the speed)")
    sp.add_argument("--objective", choices=("held", "max"), default="held",
                    help="held: least energy per volume at today's production (default); "
                         "max: most production, then least energy")
    sp.add_argument("--tolerance", type=float_in(0, 20, "%"), default=2.0,
                    help="production loss allowed at held production [%%] (default 2)")
    sp.add_argument("--gearbox-rating", type=quantity_in(1.0, 1e7, "Nm"), default=None,
                    help="gear reducer rating, e.g. '320 kin-lb' or '36 kNm' (default: "
                         "today's peak torque is the limit)")
    sp.add_argument("--min-saving", type=float_in(0, 50, "%"), default=1.0,
                    help="below this saving [%%] a lever is not worth it (default 1)")
    sp.add_argument("--levers", default=None,
                    help="comma list of spm,pump-off,stroke,counterweight,drive,flux,"
                         "speed-profile (default all)")
    sp.add_argument("--front-end", choices=("active", "diode"), default="active",
                    help="rectifier of a converter the well has or would get (default active)")
    sp.set_defaults(func=_cmd_advise)
