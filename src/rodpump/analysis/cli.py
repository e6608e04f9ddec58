"""``rodpump analyze CARD --params WELL.toml [--method gibbs|fd] --out DIR [--plot]``.

Writes ``DIR/pump_card.csv`` (``position_m, load_N`` in the simulator's pump-card
convention, then the time, the rod load at the pump as wave-equation programs print it
and that card shifted to a zero downstroke level) and ``DIR/summary.json`` (every figure
of :meth:`rodpump.analysis.analyze.AnalysisResult.summary`); with ``--plot`` also
``pump_card.png``, ``goodman.png`` and ``torque.png``.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

from rodpump.cli import float_in, int_in, read_quantity
from rodpump.errors import ParameterError


def counterweight_words(k_peaks: float, k_rms: float) -> str:
    """'counterweight x1.390 for equal peaks, x1.333 for minimum RMS', or why a factor is not
    given: NaN (no factor in [0, 4] equalises the peaks) or below 0 (the card asks for no
    counterweight: a crank counterweight cannot pull the other way)."""
    def one(k, aim, first):
        cw = "counterweight " if first else ""
        if not math.isfinite(k):
            return f"no {cw}factor in [0, 4] for {aim}"
        if k < 0.0:
            return f"no {cw}factor for {aim} (the card asks for x{k:.3f}, below 0)"
        return f"{cw}x{k:.3f} for {aim}"

    return f"{one(k_peaks, 'equal peaks', True)}, {one(k_rms, 'minimum RMS', False)}"


def buckling_warning(bk, units: str, method: str) -> str:
    """The warning line of a buckling tendency (``bk``: :class:`rodpump.analysis.rods.Buckling`).

    Finite differences give the force at the pump only: the compressed length is not known
    and is not printed; a Gibbs length that rounds to 0 reads "less than 1 ft" (or m).
    """
    from rodpump.units import display, display_unit

    def q(v, kind, fmt=".0f"):
        return f"{display(v, kind, units):{fmt}} {display_unit(kind, units)}"

    least = (f"least force at the pump "
             f"{q(bk.min_bottom_force_N, 'load', '.0f' if units == 'field' else '.2f')}")
    v, u = display(bk.compressed_length_m, "length", units), display_unit("length", units)
    if method == "fd":
        where, why = "the bottom of the string goes", f"{least}; --method gibbs gives the length"
    elif not v >= 0.5:
        where, why = f"less than 1 {u} at the bottom of the string goes", least
    else:
        where = f"the bottom {v:.0f} {u} of the string goes"
        why = f"{least}; neutral point {q(bk.neutral_point_depth_m, 'depth')}"
    return (f"{where} into effective compression ({why}): a buckling tendency (Lubinski); "
            f"sinker bars or rod guides")


def add_commands(sub, well_args):
    sp = sub.add_parser(
        "analyze", help="downhole pump card, rod and gearbox loading from a surface card",
        description="Field analysis of a measured (or simulated) surface card: the pump card "
                    "by the damped wave equation, pump figures, rod stresses (Goodman), "
                    "buckling, gearbox torque and counterbalance, load-cell checks.")
    sp.add_argument("card", metavar="CARD", help="card file: CSV (position, load with units; "
                    "a simulate card.csv works as is) or Theta-style .DYN")
    well_args(sp)
    sp.add_argument("--method", choices=("gibbs", "fd"), default="gibbs",
                    help="Gibbs' Fourier series (default) or finite differences")
    sp.add_argument("--out", required=True, help="output folder")
    sp.add_argument("--plot", action="store_true", help="also write PNG figures")
    sp.add_argument("--spm", type=float_in(0.1, 120), help="strokes per minute (when the card has no times "
                    "and no SPM header)")
    sp.add_argument("--damping", help="Gibbs damping factor D, 'match' for the energy-matched "
                    "damping, or 'downstroke' for the D at which the pump card's downstroke "
                    "load is zero (default: rods.damping_factor of the parameters)")
    sp.add_argument("--fluid-level", help="measured (acoustic) fluid level below surface for "
                    "--damping match, e.g. '3400 ft' or 1050 (m)")
    sp.add_argument("--harmonics", type=int_in(1, None), help="Gibbs harmonics (default 60)")
    sp.add_argument("--fd-points", type=int_in(16, 200000), default=400,
                    help="finite-difference time grid, minimum points (default 400)")
    sp.add_argument("--diagnose", action="store_true",
                    help="also diagnose the working state from the computed pump card "
                         "(rodpump.diagnosis's card classifier trained on pump cards), with "
                         "the surface-card model's diagnosis beside it")
    sp.add_argument("--pull-rod-diameter", help="pull rod (valve rod) diameter for the rod load "
                    "at the pump, e.g. '3/4 in' (default: the standard size for the plunger); 0 "
                    "for the buoyant convention (effective force)")
    sp.add_argument("--fillage-definition", choices=("tv_open", "effective_max"),
                    help="headline fillage: tv_open (travelling valve open / gross stroke, "
                         "default) or effective_max (effective / maximum plunger travel between "
                         "the load-transfer points, vendor / API style); both are reported")
    sp.add_argument("--units", choices=("si", "field"), default="si",
                    help="units of the console, pump_card.csv, summary.json's 'display' block "
                         "and the figures: si (m, kN, kNm, MPa) or field (in, ft, lb, kin-lb, "
                         "psi, bbl/d); summary.json's figures stay SI")
    sp.add_argument("--position-unit", help="position unit of a CSV without units (m, in, ft, ...)")
    sp.add_argument("--load-unit", help="load unit of a CSV without units (N, lb, klb, kN, ...)")
    sp.set_defaults(func=_cmd_analyze, out_folder="out")


def load_well(preset, params_file, overrides):
    """WellParams and AnalysisOptions from a parameter file with an optional [analysis] table."""
    from rodpump.analysis.analyze import AnalysisOptions
    from rodpump.config import apply_overrides, merge, params_from_dict, preset_dict, read_params_file
    from rodpump.units import parse_quantity

    base = preset_dict("seed-default" if preset is None else preset)
    ana = {}
    if params_file:
        d = read_params_file(params_file)
        ana = d.pop("analysis", {}) or {}
        base = merge(base, d)
    if overrides:
        ana_sets = [s for s in overrides if s.strip().startswith("analysis.")]
        rest = [s for s in overrides if not s.strip().startswith("analysis.")]
        if ana_sets:
            ana = apply_overrides({"analysis": ana}, ana_sets)["analysis"]
        base = apply_overrides(base, rest)
    p = params_from_dict(base)
    if not isinstance(ana, dict):
        raise ParameterError("analysis must be a table of parameters")
    known = {"rod_grades", "tensile_strengths_Pa", "service_factor", "gearbox_rating_Nm",
             "pull_rod_diameter_m", "fillage_definition"}
    for k in ana:
        if k not in known:
            raise ParameterError(f"analysis.{k} is not a known parameter (known: "
                                 f"{', '.join(sorted(known))})")
    kw = {}
    if "rod_grades" in ana:
        g = ana["rod_grades"]
        kw["rod_grades"] = tuple(g) if isinstance(g, list) else (g,) * len(p.rods.tapers)
    if "tensile_strengths_Pa" in ana:
        v = ana["tensile_strengths_Pa"]
        v = v if isinstance(v, list) else [v] * len(p.rods.tapers)
        kw["tensile_strengths_Pa"] = tuple(parse_quantity(x, "analysis.tensile_strengths_Pa", "Pa")
                                           for x in v)
    if "service_factor" in ana:
        kw["service_factor"] = parse_quantity(ana["service_factor"], "analysis.service_factor")
    if "gearbox_rating_Nm" in ana:
        kw["gearbox_rating_Nm"] = parse_quantity(ana["gearbox_rating_Nm"],
                                                 "analysis.gearbox_rating_Nm", "Nm")
    if "pull_rod_diameter_m" in ana:
        kw["pull_rod_diameter_m"] = parse_quantity(ana["pull_rod_diameter_m"],
                                                   "analysis.pull_rod_diameter_m", "m")
    if "fillage_definition" in ana:
        kw["fillage_definition"] = str(ana["fillage_definition"])
    return p, AnalysisOptions(**kw)


def display_block(res, units: str) -> dict:
    """Headline figures of an analysis in ``units`` with their unit names (summary.json's
    ``display``; the other summary figures stay SI, their unit in the key's suffix)."""
    from rodpump.units import display, display_unit

    f = res.features
    rows = [("pprl", float(res.surface_load_N.max()), "load"),
            ("mprl", float(res.surface_load_N.min()), "load"),
            ("surface_stroke", float(np.ptp(res.surface_position_m)), "position"),
            ("gross_stroke", f.gross_stroke_m, "position"),
            ("net_stroke", f.net_stroke_m, "position"),
            ("effective_travel", f.effective_travel_m, "position"),
            ("maximum_travel", f.maximum_travel_m, "position"),
            ("fluid_load", f.fluid_load_N, "load"),
            ("pump_intake_pressure", f.pump_intake_pressure_Pa, "pressure"),
            ("fluid_level_depth", f.fluid_level_depth_m, "depth"),
            ("production", f.production_m3_d / 86400.0, "rate"),
            ("pump_rod_load_max", float(res.pump_rod_load_N.max()), "load"),
            ("pump_rod_load_min", float(res.pump_rod_load_N.min()), "load")]
    if res.torque is not None:
        rows.append(("peak_gearbox_torque", res.torque.peak_torque_Nm, "torque"))
    out = {k: {"value": float(display(v, kind, units)), "unit": display_unit(kind, units)}
           for k, v, kind in rows}
    out["fillage"] = {"value": res.fillage, "unit": "-", "definition": res.fillage_definition}
    return out


def _period(card, args, p):
    """Stroke period and where it came from."""
    if card.period_s is not None:
        return card.period_s, ("time column" if card.meta.get("time_column") else "card header SPM")
    if args.spm is not None:
        return 60.0 / args.spm, "--spm"
    side = Path(args.card).parent / "summary.json"
    if side.is_file():
        try:
            s = json.loads(side.read_text(encoding="utf-8"))
            T = float(s["cycle_time_s"])
            if 0.5 <= T <= 600:
                return T, f"summary.json beside the card ({side})"
        except (ValueError, KeyError, TypeError, OSError):
            pass
    # nominal speed: synchronous speed with 1 % slip through the transmission
    try:
        f = float(p.supply.frequency_Hz)
        zp = float(p.motor.pole_pairs)
        u_r = float(p.transmission.to_nt().u_r)
        spm = 60.0 * f / zp / u_r * 0.99
    except (AttributeError, TypeError, ValueError, ZeroDivisionError):
        raise ParameterError("the stroke period is unknown: give --spm (the card has no time "
                             "column and no SPM header)") from None
    print(f"rodpump: warning: no time column or SPM in {args.card}; using the nominal "
          f"{spm:.3f} SPM of the parameters (give --spm to override)", file=sys.stderr)
    return 60.0 / spm, "nominal speed of the parameters (1 % slip)"


def _diagnose(res) -> dict | None:
    """Working state from the computed pump card (the shipped pump-card model,
    :mod:`rodpump.analysis.diagnose`), with the surface-card diagnosis of issue 9's
    built-in card model beside it."""
    try:
        from rodpump.analysis.diagnose import diagnose_pump_card
        from rodpump.diagnosis import predict
    except ImportError:  # pragma: no cover - diagnosis package absent in this build
        raise ParameterError("--diagnose needs the rodpump.diagnosis package") from None
    def one(fn, what):
        # a card the classifier cannot read (e.g. a pump card without stroke) leaves the
        # rest of the analysis standing: the reason is reported instead of a state
        try:
            d = fn().to_dict()
        except ParameterError as e:
            return {"state": None, "best_state": None, "confidence": None,
                    "applied_to": what, "error": str(e)}
        d.pop("features", None)
        d["applied_to"] = what
        return d

    f = res.features
    figures = {"fillage": f.fillage, "fluid_load_N": f.fluid_load_N,
               "load_range_N": float(max(res.pump_load_N) - min(res.pump_load_N))}
    out = one(lambda: diagnose_pump_card(res.pump_position_m, res.pump_load_N,
                                         analysis=figures), "pump card")
    out["surface_card"] = one(lambda: predict(position_m=res.surface_position_m,
                                              load_N=res.surface_load_N, source="card"),
                              "surface card")
    return out


def _cmd_analyze(args) -> int:
    import dataclasses

    from rodpump.analysis.analyze import analyze_card
    from rodpump.analysis.card import read_card
    from rodpump.io import write_csv, write_json

    p, opts = load_well(args.preset, args.params, args.set)
    if getattr(args, "pull_rod_diameter", None) is not None:
        allowed = "0 or [0.005, 0.06] m"
        d = read_quantity("--pull-rod-diameter", args.pull_rod_diameter, "m", allowed)
        if d != 0.0 and not 0.005 <= d <= 0.06:
            raise ParameterError(f"--pull-rod-diameter = {args.pull_rod_diameter!r} is outside "
                                 f"the allowed range {allowed} (0: the buoyant convention)")
        opts = dataclasses.replace(opts, pull_rod_diameter_m=d)
    if getattr(args, "fillage_definition", None):
        opts = dataclasses.replace(opts, fillage_definition=args.fillage_definition)
    is_dyn = str(args.card).lower().endswith(".dyn")
    for opt, v in (("--position-unit", args.position_unit), ("--load-unit", args.load_unit)):
        if is_dyn and v is not None:
            raise ParameterError(f"{opt} = {v!r} does not apply to a .DYN card (its header gives "
                                 f"the units); leave {opt} out")
        if v is not None and not v.strip():
            raise ParameterError(f"{opt} = {v!r} is empty: give a unit (e.g. in, m, lb, kN) or "
                                 f"leave {opt} out")
    card = read_card(args.card, position_unit=args.position_unit, load_unit=args.load_unit) \
        if not is_dyn else read_card(args.card)
    per, per_src = _period(card, args, p)
    damping = None
    if args.damping is not None:
        if args.damping.strip().lower() in ("match", "downstroke"):
            damping = args.damping.strip().lower()
        else:
            try:
                damping = float(args.damping)
            except ValueError:
                raise ParameterError(f"--damping = {args.damping!r} must be a number in [0, 5], "
                                     f"'match' or 'downstroke'") from None
            if not (math.isfinite(damping) and 0.0 <= damping <= 5.0):
                raise ParameterError(f"--damping = {args.damping} is outside the allowed range "
                                     f"[0, 5]")
    level = None
    if args.fluid_level is not None and damping != "match":
        raise ParameterError(f"--fluid-level = {args.fluid_level!r} is used by --damping match "
                             f"only; add --damping match or leave --fluid-level out")
    if args.fluid_level is not None:
        allowed = f"[0, {p.wellbore.pump_depth_m:g}] m (pump depth)"
        level = read_quantity("--fluid-level", args.fluid_level, "m", allowed)
        if not (math.isfinite(level) and 0.0 <= level <= p.wellbore.pump_depth_m):
            raise ParameterError(f"--fluid-level = {args.fluid_level!r} is outside the allowed "
                                 f"range {allowed}")
    res = analyze_card(card.position_m, card.load_N, p, args.method, period_s=per,
                       t_s=card.t_s, damping=damping, n_harmonics=args.harmonics,
                       n_time=args.fd_points, options=opts, fluid_level_m=level)
    s = res.summary()
    s.update(card=str(args.card), period_source=per_src, params=args.params, preset=p.name,
             card_meta=card.meta)
    if args.diagnose:
        s["diagnosis"] = _diagnose(res)
    from rodpump.units import columns_in, display, display_unit, text_in

    units = getattr(args, "units", "si") or "si"
    s["units"] = units
    s["display"] = display_block(res, units)
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
        write_csv(out / "pump_card.csv", columns_in({
            "position_m": res.pump_position_m, "load_N": res.pump_load_N, "t_s": res.t_s,
            "rod_load_N": res.pump_rod_load_N, "load_shifted_N": res.pump_rod_load_shifted_N,
            "surface_position_m": res.surface_position_m, "surface_load_N": res.surface_load_N},
            units))
        write_json(out / "summary.json", s)
        files = [out / "pump_card.csv", out / "summary.json"]
        if args.plot:
            from rodpump.analysis.plots import write_analysis_figures

            files += write_analysis_figures(res, out, units,
                                            f"{p.name}, {Path(args.card).name}")
    except OSError as e:
        raise ParameterError(f"--out = {args.out!r}: cannot write there ({e.strerror or e})") from None
    f = res.features

    def q(v, kind, fmt=".1f"):
        return f"{display(v, kind, units):{fmt}} {display_unit(kind, units)}"

    print(f"{Path(args.card).name}: {res.method}, {res.spm:.2f} SPM ({per_src}), damping "
          f"D = {res.damping_factor:.3g} ({res.damping_source})"
          + (", card was in reverse order: flipped" if res.reversed_input else ""))
    if res.damping_failed:
        print(f"rodpump: warning: --damping {args.damping} failed for this card; D = "
              f"{res.damping_factor:g} of the parameters was used", file=sys.stderr)
    if card.meta.get("units_guessed"):   # the reader could not know the units: say so
        print(f"  units guessed: {card.meta['units_guessed']} (override with --position-unit, "
              f"--load-unit)")
    for n in res.notes:
        if n.startswith("WARNING"):
            print(f"rodpump: warning: {n[len('WARNING: '):]}", file=sys.stderr)
    P = "position"
    print(f"  pump card: gross stroke {q(f.gross_stroke_m, P, '.2f')}  net stroke "
          f"{q(f.net_stroke_m, P, '.2f')}  fillage {res.fillage:.3f} ({res.fillage_definition})"
          f"  fluid load {q(f.fluid_load_N, 'load', '.0f' if units == 'field' else '.2f')}")
    print(f"  fillage definitions: tv_open {f.fillage:.3f} (travelling valve open "
          f"{q(f.net_stroke_m, P, '.2f')} / gross {q(f.gross_stroke_m, P, '.2f')}); "
          f"effective_max {f.fillage_effective_max:.3f} (effective "
          f"{q(f.effective_travel_m, P, '.2f')} / maximum {q(f.maximum_travel_m, P, '.2f')} "
          f"between the load-transfer points)")
    print(f"  {res.pump_rod_load_convention}")
    pf = ".0f" if units == "field" else ".2f"
    print(f"  intake pressure {q(f.pump_intake_pressure_Pa, 'pressure', pf)}"
          f"  fluid level {q(f.fluid_level_depth_m, 'depth', '.0f')}  production "
          f"{q(f.production_m3_d / 86400.0, 'rate')} (displacement "
          f"{q(f.displacement_m3_d / 86400.0, 'rate')})")
    if res.tapers:
        gl = ", ".join(f"{100 * t.goodman_loading:.0f} %" if t.goodman_loading is not None
                       else "n/a" for t in res.tapers)
        print(f"  Goodman loading per taper: {gl}")
        over = [t for t in res.tapers if t.goodman_loading is not None and t.goodman_loading > 1]
        for t in over:
            print(f"rodpump: warning: taper {t.index + 1} ({t.diameter_m / 0.0254:.3g} in) is "
                  f"loaded to {100 * t.goodman_loading:.0f} % of its modified-Goodman allowable "
                  f"stress (API RP 11BR): above 100 %, rod fatigue failures are to be expected "
                  f"(a larger or stronger taper, or less load)", file=sys.stderr)
    bk = res.buckling
    if bk is not None and bk.tendency:
        print(f"rodpump: warning: {buckling_warning(bk, units, res.method)}", file=sys.stderr)
    if res.torque is not None:
        tq = res.torque
        T = "torque"
        if tq.counterbalance == "air cylinder":
            print(f"  gearbox peak torque {q(tq.peak_torque_Nm, T)}; air pressure "
                  f"{q(tq.air_pressure_Pa, 'pressure', '.0f' if units == 'field' else '.3f')} now "
                  f"(bottom of the stroke), "
                  f"{q(tq.air_pressure_equal_peaks_Pa, 'pressure', '.0f' if units == 'field' else '.3f')}"
                  f" for equal peaks, "
                  f"{q(tq.air_pressure_min_rms_Pa, 'pressure', '.0f' if units == 'field' else '.3f')}"
                  f" for minimum RMS")
        else:
            cw = counterweight_words(tq.counterweight_factor_equal_peaks,
                                     tq.counterweight_factor_min_rms)
            print(f"  gearbox peak torque {q(tq.peak_torque_Nm, T)}; {cw}")
        if tq.rating_loading is not None and tq.rating_loading > 1.0:
            print(f"rodpump: warning: gearbox peak torque is {100 * tq.rating_loading:.0f} % of "
                  f"the reducer rating", file=sys.stderr)
    if args.diagnose and s.get("diagnosis"):
        d = s["diagnosis"]
        def said(x):
            return (f"not diagnosed ({x['error']})" if x.get("error") else
                    f"{x['state']} (confidence {x['confidence']:.2f})")

        print(f"  diagnosis from the pump card: {said(d)}; surface-card model: "
              f"{said(d['surface_card'])}")
        cons = d.get("consistency") or {}
        if cons.get("note"):        # the analysis' fillage / fluid load and the state disagree
            print(f"  note: {cons['note']}")
    for c in res.checks:
        if not c.ok:
            print(f"  check {c.name}: {text_in(c.message, units)}")
    print(f"  wrote {', '.join(str(x) for x in files)}")
    return 0
