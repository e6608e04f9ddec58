"""A labelled set of wells on pumping units of OTHER PROPORTIONS, for the power model.

    PYTHONPATH=src python scripts/diagnosis_wide_units.py --out FILE.pkl [--wells 450]
        [--seed 41] [--per-well 4] [--start 0]
    PYTHONPATH=src python scripts/diagnosis_wide_units.py --evaluate FILE.pkl
        [--model builtin:power] [--json OUT.json]

``--evaluate``: macro recall (most probable state, as ``diagnose evaluate``) of a power
model on the field records of such a set, overall and by A/C band.

The default population (rodpump.states.population, frozen) puts every conventional well on
one C-320D-256-120 sheet scaled by the stroke, with the front/rear arm ratio A/C drawn in
1.22-1.45 and the pitman ratio P/C in 1.05-1.30 (``api_unit_geometry``).  Field units are
wider than that: the seed's own unit (the dissertation's CYJ-type beam unit, preset
``seed-default``) has A/C 0.87, P/C 1.31, R/C 0.48 (docs/diagnosis/seed_default.json), and
the default power model calls its normal curve "hitting top" (docs/diagnosis.md).  This
script makes the missing wells without touching the population: wells ``sample_well(seed,
i)`` whose unit is replaced by a conventional unit of the same stroke with

* A/C uniform in ``A_OVER_C`` = 0.80-1.80 (short front arm, as the seed's and many Chinese
  CYJ units, up to the long-front-arm units of 1.8),
* P/C uniform in ``P_OVER_C`` = 1.00-1.55 (includes the seed's 1.31),
* R from the stroke (``population.api_unit_geometry``: R/C then follows, 0.48 at A/C 0.87
  like the seed's), I and K scaled from the sheet as the population does;

the counterweight radius keeps the well's ratio to the crank radius, and the counterweight
is re-balanced with the population's own :func:`rodpump.states.population.balance_counterweight`
(quasi-static torque peaks equalised, fluid load from the well's simulated intake pressure)
and then given the population's own imbalance (the drawn well's counterweight divided by
the balanced one on its original unit, i.e. the population's N(1, 0.08) factor).  Mark II
wells get a conventional unit (counterweight phase 0).  Each well takes ``--per-well`` of
the nine common states (different ones, at random severities in each state's range),
simulated to periodic steady state and measured with the field sensor models
(:func:`rodpump.dataset.sample.measure`).  Runs that do not settle or stall are counted and
left out (the motor was sized for the original unit).

Rows have the columns of a rodpump.dataset sample (curves, ``meas_*``, ``params``, ``well_id``
= 910,000,000 + 100,000 seed + i, ``a_over_c``, ``p_over_c``), written as a pickle that
``rodpump diagnose train --extra-data`` reads.  Seeds: 41 for training, 42 for the held-out
check (never 9/10, the final sets' seeds).  Progress on stderr; the file is written
atomically at the end.
"""

from __future__ import annotations

import argparse
import dataclasses as dc
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from diagnosis_fast_wells import COMMON, labelled_sample, write_rows  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
G = 9.80665
#: the drawn proportions [-] (front arm / rear arm, pitman / rear arm)
A_OVER_C = (0.80, 1.80)
P_OVER_C = (1.00, 1.55)


def well_loads(p, intake_pressure_Pa):
    """Quasi-static loads of the population's balance: (F_up, F_dn, m_rod, w_cr-free).

    ``F_up = W_rb + F_o + F_c``, ``F_dn = W_rb - F_c`` [N] (population.py), the fluid load
    ``F_o = A_pl (P_wh + rho g D - P_intake)`` [N], and the rod mass [kg]."""
    w_rods = sum(t.density_kgm3 * math.pi * t.diameter_m ** 2 / 4 * t.length_m * G
                 for t in p.rods.tapers)
    w_rb = w_rods * (1.0 - p.fluid.density_kgm3 / 8530.0)
    a_pl = math.pi * p.pump.plunger_diameter_m ** 2 / 4
    f_o = a_pl * (p.wellbore.wellhead_pressure_Pa + p.fluid.density_kgm3 * G
                  * p.wellbore.pump_depth_m - intake_pressure_Pa)
    fc = p.rods.coulomb_friction_N
    return w_rb + max(f_o, 0.0) + fc, w_rb - fc, w_rods / G


def wide_unit(p, a_over_c, p_over_c, spm, intake_pressure_Pa):
    """The well ``p`` on a conventional unit of the same stroke with the proportions
    ``a_over_c``, ``p_over_c`` [-], counterweight re-balanced with the population's
    imbalance factor.  ``spm`` [1/min] and ``intake_pressure_Pa`` [Pa]: the well's own
    (simulated on its drawn unit).  Returns ``(params, info)``."""
    from rodpump.states.population import api_unit_geometry, balance_counterweight

    stroke_in = p.geometry.stroke_m / 0.0254
    geom = api_unit_geometry(stroke_in, a_over_c, p_over_c)
    F_up, F_dn, m_rod = well_loads(p, intake_pressure_Pa)
    w_cr = 2 * math.pi * spm / 60.0
    m_bal0, _ = balance_counterweight(p.geometry, p.masses, F_up, F_dn, m_rod, w_cr)
    factor = p.masses.counterweight_mass_kg / m_bal0 if m_bal0 > 0 else 1.0
    m1 = dc.replace(p.masses, counterweight_phase_rad=0.0, counterweight_radius_m=(
        p.masses.counterweight_radius_m * geom.crank_radius_m / p.geometry.crank_radius_m))
    m_bal, _ = balance_counterweight(geom, m1, F_up, F_dn, m_rod, w_cr)
    masses = dc.replace(m1, counterweight_mass_kg=m_bal * factor)
    return dc.replace(p, geometry=geom, masses=masses), {
        "factor": float(factor), "m_bal": float(m_bal), "loads": (F_up, F_dn, m_rod, w_cr)}


def wide_well_id(seed: int, i: int) -> int:
    """Integer well id of wide-unit well ``i`` of ``seed`` (apart from other sets' ids)."""
    return 910_000_000 + int(seed) * 100_000 + int(i)


def wide_samples(n_wells, seed, per_well=4, start=0, progress=True):
    from rodpump.config import params_to_dict
    from rodpump.errors import ParameterError, SimulationError
    from rodpump.simulator.simulation import simulate
    from rodpump.states import list_states
    from rodpump.states.population import sample_well

    sev = {s.name: (s.severity_min, s.severity_max) for s in list_states()}
    rows, failed = [], {}
    t0 = time.perf_counter()
    for i in range(start, start + n_wells):
        rng = np.random.default_rng([seed, i, 0x51DE])
        ac, pc = float(rng.uniform(*A_OVER_C)), float(rng.uniform(*P_OVER_C))
        try:
            p0 = sample_well(seed, i)
            r0 = simulate(p0, record_all=False)
            p, _ = wide_unit(p0, ac, pc, r0.summary.spm, r0.summary.intake_pressure_Pa)
        except (ParameterError, SimulationError, ValueError) as e:
            failed[f"well {i}"] = str(e).splitlines()[0][:120]
            continue
        for k in rng.choice(len(COMMON), size=min(per_well, len(COMMON)), replace=False):
            st = COMMON[int(k)]
            try:
                s, spec, pp, res, curves, meas = labelled_sample(p, st, sev, rng)
            except (ParameterError, SimulationError) as e:
                failed[f"{i}/{st}"] = str(e).splitlines()[0][:120]
                continue
            row = {"sample_id": f"wide-{seed}-{i:05d}-{int(k)}", "well_id": wide_well_id(seed, i),
                   "state": st, "states": [st], "severity": s, "spec": spec,
                   "params": json.dumps(params_to_dict(pp), sort_keys=True),
                   "spm": float(res.summary.spm), "a_over_c": ac, "p_over_c": pc}
            row.update({kk: np.asarray(v, np.float32) for kk, v in curves.items()})
            row.update({kk: (np.asarray(v, np.float32) if kk != "sensors" else v)
                        for kk, v in meas.items()})
            rows.append(row)
        if progress and (i % 10 == 0 or i == start + n_wells - 1):
            print(f"  well {i}: A/C {ac:.2f} P/C {pc:.2f}; {len(rows)} samples, "
                  f"{len(failed)} refused ({time.perf_counter() - t0:.0f} s)",
                  file=sys.stderr, flush=True)
    return rows, failed


#: A/C bands of the --evaluate report [-]
BANDS = ((0.80, 1.00), (1.00, 1.22), (1.22, 1.45), (1.45, 1.80))


def evaluate(path, model="builtin:power"):
    """Macro recall of ``model`` on the field power records of the set ``path``, overall
    and by A/C band: ``{band: (macro recall, samples)}``."""
    from rodpump.diagnosis import data as D
    from rodpump.diagnosis.api import diagnose_rows, resolve_model

    rows = D.load_samples(path)
    rows = rows.to_dict("records") if hasattr(rows, "to_dict") else list(rows)
    m = resolve_model(model, "power")
    best = np.array([d.best_state for d in diagnose_rows(m, D.power_matrix(rows, measured=True))])
    y = np.array([r["state"] for r in rows])
    ac = np.array([r["a_over_c"] for r in rows])

    def macro(k):
        rec = [np.mean(best[k & (y == s)] == s) for s in COMMON if np.any(k & (y == s))]
        return float(np.mean(rec)), int(k.sum())

    out = {"all": macro(np.ones(y.size, bool))}
    for lo, hi in BANDS:
        out[f"A/C {lo:.2f}-{hi:.2f}"] = macro((ac >= lo) & (ac < hi))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out")
    ap.add_argument("--evaluate", help="a set written by this script: report a model on it")
    ap.add_argument("--model", default="builtin:power")
    ap.add_argument("--json", help="with --evaluate: write the report here")
    ap.add_argument("--wells", type=int, default=450)
    ap.add_argument("--seed", type=int, default=41)
    ap.add_argument("--per-well", type=int, default=4)
    ap.add_argument("--start", type=int, default=0)
    a = ap.parse_args(argv)
    if a.evaluate:
        res = evaluate(a.evaluate, a.model)
        for k, (mr, n) in res.items():
            print(f"{k:16s} macro recall {mr:.3f}  ({n} samples)")
        if a.json:
            Path(a.json).write_text(json.dumps({"model": a.model, "set": a.evaluate,
                                                "macro_recall": res}, indent=1) + "\n")
        return
    if not a.out:
        ap.error("--out is required (or --evaluate)")
    if a.wells < 1 or not 1 <= a.per_well <= 9:
        ap.error(f"--wells = {a.wells} (>= 1), --per-well = {a.per_well} (1-9)")
    rows, failed = wide_samples(a.wells, a.seed, a.per_well, a.start)
    write_rows(a.out, rows, failed)


if __name__ == "__main__":
    main()
