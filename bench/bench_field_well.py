"""The shared real well SCFU-F216 against the simulator and the card analysis: prints
figures, no assertions.

    PYTHONPATH=src nice -n 10 python bench/bench_field_well.py [--well PATH] [--json OUT]

Reads ``../shared/field-wells/5206267.json`` (equipment, measured surface card, a vendor's
pump card and analysis; not shipped) when it is present; otherwise says so and exits 0.
The well is built from the record's equipment by ``docs/studies/field_well_5206267.py``
(``well_params``: nothing tuned to the well; its docstring lists the assumptions).

1. Simulated surface card (``rodpump.simulator.simulate``, equipment as given, counterweight
   for equal gearbox peaks from the card, SPM matched by the sheave) against the measured
   card, with the pump intake pressure (i) the vendor's 370 psi, (ii) the one
   ``analyze_card`` reads from the measured card at the parameters' damping: RMS load
   difference as % of the measured load range at equal time and at equal position
   (:func:`rodpump.analysis.card.card_difference`), mean offset, load-range ratio.  The
   mean polished-rod load over a cycle does not depend on the damping (buoyant rod weight
   plus the fluid load times the share of the cycle it is carried), so the offset tells
   whether the intake pressure is consistent with the measured card.
2. ``analyze_card`` (finite differences) of the measured card against the vendor's pump
   card, with the project's defaults (rod damping D = 0.1, 200 lbf stuffing-box and
   plunger friction) and with the vendor's apparent assumptions (D = 0, no packing
   friction), and with ``--damping downstroke`` (the D at which the pump card's
   downstroke load is zero): pump-card shape (RMS at equal position, mean offset out, % of the vendor
   card's load range) in the buoyant convention the vendor's card follows, fluid load
   read the vendor's way (upper - lower level of the rod load at the pump, plunger
   friction in), intake pressure, both fillage definitions and the plunger travels.
3. Round trip over the rods' damping D (and with / without packing friction): the analysis
   at D reads the intake pressure from the measured card, the simulation at D with that
   intake is compared with the measured card.  The surface card is the same for every D;
   only a D whose pump card is consistent with the card's mean load reproduces it.
"""

from __future__ import annotations

import dataclasses as dc
import json
import sys
from pathlib import Path

import numpy as np

from rodpump.cli import check_out_file_writable, run_script, script_parser

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "docs" / "studies"))


def _sim(p, spm, k_cw):
    """Surface card of the well simulated at the SPM of the record [m, N]."""
    from rodpump.simulator.simulation import simulate

    q = dc.replace(p, masses=dc.replace(p.masses,
                                        counterweight_mass_kg=p.masses.counterweight_mass_kg * k_cw))
    r = simulate(q)
    tr = q.transmission
    q = dc.replace(q, transmission=dc.replace(
        tr, gearbox_sheave_diameter_m=tr.gearbox_sheave_diameter_m * r.summary.spm / spm))
    r = simulate(q)
    c = r.cards()
    return (c["polished_rod_position_m"].to_numpy(), c["polished_rod_load_N"].to_numpy(),
            c["t_s"].to_numpy(), r.summary)


def main(argv=None) -> int:
    import field_well_5206267 as S

    ap = script_parser(description=__doc__.splitlines()[0])
    ap.add_argument("--well", default=str(S.DEFAULT))
    ap.add_argument("--json", help="write the figures to this file")
    a = ap.parse_args(argv)
    if a.json:
        check_out_file_writable("--json", a.json)
    path = Path(a.well)
    if not path.is_file():
        print(f"{path} is not here (the shared field wells are not shipped): skipped")
        return 0
    from rodpump.analysis.analyze import AnalysisOptions, analyze_card
    from rodpump.analysis.card import card_difference
    from rodpump.analysis.pumpcard import load_levels, pump_card_features

    IN, LB, PSI = S.IN, S.LB, S.PSI
    rec = json.loads(path.read_text())
    va = rec["downholeCardAnalysis"]
    spm = float(rec["InputParameters"]["StrokesPerMinute"])
    p = S.well_params(rec)
    x, F = S.measured_card(rec)            # reverse time order, as stored
    xt, Ft = x[::-1], F[::-1]              # time order
    vx, vF = S.vendor_pump_card(rec)
    if np.sum(0.5 * (vF + np.roll(vF, -1)) * (np.roll(vx, -1) - vx)) < 0:
        vx, vF = vx[::-1], vF[::-1]
    out = {"well": rec["CardDetails"]["WellName"], "file": path.name}

    # -- 1. simulated surface card vs measured -----------------------------------------
    base = analyze_card(x, F, p, "fd", spm=spm)
    k_cw = base.torque.counterweight_factor_equal_peaks
    pip_card = base.features.pump_intake_pressure_Pa
    print(f"well {out['well']}: measured card PPRL {F.max() / LB:,.0f} lb, MPRL "
          f"{F.min() / LB:,.0f} lb, load range {np.ptp(F) / LB:,.0f} lb, mean "
          f"{F.mean() / LB:,.0f} lb, stroke {np.ptp(x) / IN:.1f} in")
    print("1. simulated from the equipment vs the measured surface card "
          "(RMS as % of the measured load range)")
    sims = {}
    for name, pip in (("intake 370 psi (vendor's analysis)",
                       float(va["Pump Intake Pressure"]) * PSI),
                      (f"intake {pip_card / PSI:.0f} psi (analyze_card of the measured card, "
                       f"D = {base.damping_factor:g})", pip_card)):
        q = dc.replace(p, reservoir=dc.replace(p.reservoir, pump_intake_pressure_Pa=pip))
        xs, Fs, ts, summ = _sim(q, spm, k_cw)
        d = card_difference(xs, Fs, xt, Ft)
        mean_t = float(np.trapezoid(Fs, ts) / (ts[-1] - ts[0]))
        row = {"rms_equal_time_pct": d.percent(d.rms_phase_N),
               "rms_equal_position_pct": d.percent(d.rms_position_N),
               "mean_offset_lb": d.mean_offset_N / LB, "load_range_ratio": d.range_ratio,
               "pprl_lb": float(Fs.max() / LB), "mprl_lb": float(Fs.min() / LB),
               "mean_load_lb": mean_t / LB, "stroke_in": float(np.ptp(xs) / IN),
               "intake_psi": pip / PSI}
        sims[name] = row
        print(f"  {name}:\n    RMS {row['rms_equal_time_pct']:.1f} % at equal time, "
              f"{row['rms_equal_position_pct']:.1f} % at equal position; mean offset "
              f"{row['mean_offset_lb']:+,.0f} lb; load range x{row['load_range_ratio']:.2f}; "
              f"PPRL {row['pprl_lb']:,.0f} / MPRL {row['mprl_lb']:,.0f} lb; stroke "
              f"{row['stroke_in']:.1f} in")
    out["simulation"] = sims

    # -- 2. analysis vs the vendor's pump card -------------------------------------------
    vrng = float(np.ptp(vF))
    vf = pump_card_features(vx * IN, vF * LB, A_pl=p.pump.plunger_area_m2,
                            P_d=p.discharge_pressure_Pa, spm=spm,
                            pump_depth_m=p.wellbore.pump_depth_m, rho_f=p.fluid.density_kgm3,
                            P_casing=p.reservoir.casing_pressure_Pa)
    vendor = {"fluid_load_lb": float(va["Fluid Load"]),
              "intake_psi": float(va["Pump Intake Pressure"]),
              "fillage_reported": float(va["Pump Fillage"].rstrip("%")) / 100,
              "effective_travel_in": float(va["Pump Fillage Effective Travel"]),
              "maximum_travel_in": float(va["Pump Fillage Maximum Travel"]),
              "own_card_tv_open": vf.fillage, "own_card_effective_max": vf.fillage_effective_max}
    print(f"2. analyze_card (fd) of the measured card vs the vendor's pump card (load range "
          f"{vrng:,.0f} lb; vendor: fluid load {vendor['fluid_load_lb']:,.0f} lb, intake "
          f"{vendor['intake_psi']:.0f} psi, fillage {vendor['fillage_reported']:.4f}, "
          f"effective / maximum travel {vendor['effective_travel_in']:.0f} / "
          f"{vendor['maximum_travel_in']:.0f} in; its own card read tv_open "
          f"{vf.fillage:.3f}, effective_max {vf.fillage_effective_max:.3f})")
    ana = {}
    for name, D, sb in (("project defaults (D = 0.1, packing 200 lbf)", None, None),
                        ("vendor's assumptions (D = 0, no packing friction)", 0.0, 0.0),
                        ("--damping downstroke (D from the card alone)", "downstroke", None)):
        q = p if sb is None else dc.replace(p, rods=dc.replace(p.rods,
                                                               stuffing_box_friction_N=sb))
        r = analyze_card(x, F, q, "fd", spm=spm, damping=D, torque=False,
                         options=AnalysisOptions(pull_rod_diameter_m=0.0))
        f = r.features
        d = card_difference(r.pump_position_m / IN, r.pump_rod_load_N / LB, vx, vF)
        ru, rd = load_levels(r.pump_rod_load_N, r.pump_position_m)
        fl = (ru - rd) / LB
        if name.startswith("--damping"):
            print(f"  D = {r.damping_factor:.3f} ({r.damping_source})")
        row = {"damping": r.damping_factor,
               "shape_rms_pct": d.percent(d.rms_position_shape_N),
               "mean_offset_lb": d.mean_offset_N,
               "fluid_load_vendor_way_lb": fl,
               "fluid_load_vs_vendor_pct": 100 * (fl / vendor["fluid_load_lb"] - 1),
               "fluid_load_friction_out_lb": f.fluid_load_N / LB,
               "intake_psi": f.pump_intake_pressure_Pa / PSI,
               "fillage_tv_open": f.fillage, "fillage_effective_max": f.fillage_effective_max,
               "effective_travel_in": f.effective_travel_m / IN,
               "maximum_travel_in": f.maximum_travel_m / IN,
               "gross_stroke_in": f.gross_stroke_m / IN}
        ana[name] = row
        print(f"  {name}:\n    pump-card shape RMS {row['shape_rms_pct']:.1f} % (mean offset "
              f"{row['mean_offset_lb']:+,.0f} lb, buoyant convention); fluid load "
              f"{fl:,.0f} lb ({row['fluid_load_vs_vendor_pct']:+.1f} %), "
              f"{row['fluid_load_friction_out_lb']:,.0f} lb with plunger friction out; "
              f"intake {row['intake_psi']:.0f} psi\n    fillage tv_open "
              f"{row['fillage_tv_open']:.3f}, effective_max {row['fillage_effective_max']:.3f} "
              f"({row['effective_travel_in']:.0f} / {row['maximum_travel_in']:.0f} in); gross "
              f"plunger stroke {row['gross_stroke_in']:.0f} in")
    out["analysis"] = ana

    # -- 3. round trip: analyse at D, simulate at D with the intake the analysis read ---
    print("3. round trip (the surface card alone does not fix D): analyze_card at D gives the "
          "intake pressure, the simulation at D with it is compared with the measured card")
    trip = {}
    for sb_lbf in (200.0, 0.0):
        for D in (0.0, 0.05, 0.1, 0.15, 0.2, 0.3):
            q = dc.replace(p, rods=dc.replace(p.rods, damping_factor=D,
                                              stuffing_box_friction_N=sb_lbf * LB))
            r = analyze_card(x, F, q, "fd", spm=spm)
            pip = r.features.pump_intake_pressure_Pa
            q = dc.replace(q, reservoir=dc.replace(q.reservoir, pump_intake_pressure_Pa=pip))
            xs, Fs, _, _ = _sim(q, spm, r.torque.counterweight_factor_equal_peaks)
            d = card_difference(xs, Fs, xt, Ft)
            key = f"D = {D:g}, packing {sb_lbf:.0f} lbf"
            trip[key] = {"intake_psi": pip / PSI, "rms_equal_time_pct": d.percent(d.rms_phase_N),
                         "rms_equal_position_pct": d.percent(d.rms_position_N),
                         "mean_offset_lb": d.mean_offset_N / LB,
                         "load_range_ratio": d.range_ratio}
            t = trip[key]
            print(f"  {key:26s} intake {t['intake_psi']:5.0f} psi: RMS "
                  f"{t['rms_equal_time_pct']:4.1f} % (time) {t['rms_equal_position_pct']:4.1f} % "
                  f"(position), mean offset {t['mean_offset_lb']:+6.0f} lb, range "
                  f"x{t['load_range_ratio']:.2f}")
    out["round_trip"] = trip
    out["vendor"] = vendor
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=1, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(run_script(main))
