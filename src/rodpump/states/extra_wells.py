"""Labelled training-only sets of wells the default population hardly draws.

The default population (:func:`rodpump.states.population.sample_well`) is left as it is;
these generators take its wells and change one property each, so that a model can be
trained also on the corners of the field it would otherwise not see
(``rodpump diagnose train --extra-data FILE``,
:func:`rodpump.diagnosis.training.train` ``extra_data``):

* :func:`fast_samples`: near-resonant wells, the crank turned at ``N = r N_0`` with ``r``
  uniform in 0.3-0.5 (``N_0`` the rod string's first mode,
  :func:`~rodpump.states.population.first_mode_spm`; the population's draw is lognormal
  with a cap at 0.40, so such wells are rare).  Used by the shipped card model (seed 31).
* :func:`slow_samples`: slow, well-damped wells, ``N/N_0`` 0.03-0.12 (not below 2.5
  strokes/min) and the Gibbs damping factor log-uniform in 0.3-0.8 (the upper part of the
  literature range: viscous or emulsified fluid, paraffin, deviated strings): the clean,
  hardly ringing cards of slow shallow wells.  Used by the shipped card model (seed 41).
* :func:`high_rate_samples`: wells whose pump is sized for a high gross liquid rate,
  log-uniform in 80-300 m^3/d (:data:`RATE_HIGH`; the population's log-normal draw, median
  25 m^3/d, puts one well in 25 there): large bores on the strings designed for them, a
  fluid load up to twice the buoyant rod weight, much rod stretch, slanted card corners.
  The dissertation's own installation is such a well (a 3.27 in pump at 1140 m:
  seed-default, fluid load 2.1 times the rods' level).  Used by the shipped card models
  (seed 51).
* :func:`preset_sample`: one labelled sample of a built-in preset in a state (what a new
  user who simulates a preset and diagnoses it sees; the presets are not in any training
  set).
* :func:`wide_samples`: wells on conventional units of other proportions, front/rear arm
  ratio A/C uniform in 0.80-1.80 and pitman ratio P/C in 1.00-1.55 (the population's
  units: A/C 1.22-1.45, P/C 1.05-1.30), the counterweight re-balanced with the
  population's own imbalance factor.  Not used by the shipped models.

Each well takes some of the nine common states (:data:`rodpump.states.COMMON_STATES`) at
random severities within each state's range, simulated to periodic steady state and
measured by the field sensor models (:func:`rodpump.dataset.sample.measure`, the dataset
generator's own).  Runs that do not settle or stall are counted and left out.  The rows
have the columns of a :mod:`rodpump.dataset` sample (curves, ``meas_*``, ``params``,
``well_id``), with well ids apart from the population sets' (see the ``*_well_id``
functions).  scripts/diagnosis_{fast,slow,wide}_wells.py write them as Parquet files
(:func:`write_rows`), which ``rodpump diagnose train --extra-data`` reads.
"""

from __future__ import annotations

import dataclasses as dc
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from rodpump.states import COMMON_STATES

__all__ = ["COMMON_STATES", "NN0_FAST", "NN0_SLOW", "DAMPING_SLOW", "MIN_SPM_SLOW",
           "A_OVER_C", "P_OVER_C", "at_frequency_ratio", "labelled_sample", "fast_samples",
           "slow_samples", "high_rate_samples", "RATE_HIGH", "high_rate_well_id",
           "wide_samples", "wide_unit", "well_loads", "fast_well_id",
           "slow_well_id", "wide_well_id", "write_rows", "preset_sample"]

G = 9.80665
#: near-resonant wells: the drawn ``N / N_0`` range [-]
NN0_FAST = (0.3, 0.5)
#: slow, well-damped wells: ``N / N_0`` [-], Gibbs damping factor [-], SPM floor [1/min]
NN0_SLOW = (0.03, 0.12)
DAMPING_SLOW = (0.3, 0.8)
MIN_SPM_SLOW = 2.5
#: high-rate wells: the gross liquid rate the pump is sized for [m^3/d]
RATE_HIGH = (80.0, 300.0)
#: wide-unit wells: the drawn proportions [-] (front arm / rear arm, pitman / rear arm)
A_OVER_C = (0.80, 1.80)
P_OVER_C = (1.00, 1.55)


def _progress(progress):
    if progress is True:
        return lambda s: print(s, file=sys.stderr, flush=True)
    return progress or None


def fast_well_id(seed: int, i: int) -> int:
    """Integer well id of fast well ``i`` of ``seed`` (apart from the population sets' ids)."""
    return 900_000_000 + int(seed) * 100_000 + int(i)


def slow_well_id(seed: int, i: int) -> int:
    """Integer well id of slow well ``i`` of ``seed``."""
    return 910_000_000 + int(seed) * 100_000 + int(i)


def high_rate_well_id(seed: int, i: int) -> int:
    """Integer well id of high-rate well ``i`` of ``seed``."""
    return 930_000_000 + int(seed) * 100_000 + int(i)


def wide_well_id(seed: int, i: int) -> int:
    """Integer well id of wide-unit well ``i`` of ``seed`` (apart from the fast and slow
    wells' ids, which may use the same seeds)."""
    return 920_000_000 + int(seed) * 100_000 + int(i)


def at_frequency_ratio(p, r):
    """The well ``p`` with its crank speed changed to ``N / N_0 = r`` [-] (the gear ratio
    scaled by ``N / (r N_0)``; the motor slip change aside) and ``N_0`` [1/min].
    Returns ``(params, N_0)``."""
    from rodpump.simulator.simulation import simulate
    from rodpump.states.population import first_mode_spm

    N0 = first_mode_spm(p.rods.tapers, p.fluid.density_kgm3)
    N = simulate(p, record_all=False).summary.spm
    t = dc.replace(p.transmission, gear_ratio=p.transmission.gear_ratio * N / (r * N0))
    return dc.replace(p, transmission=t), N0


def labelled_sample(p, state, sev, rng):
    """One labelled sample of ``state`` on the well ``p``, as the dataset makes it.

    The severity is drawn uniformly in ``sev[state]`` (the dataset's range), the state
    applied (:func:`rodpump.states.apply_states`), the well simulated to its periodic
    steady state, the last cycle resampled to 200 points and measured with the field
    sensor models (:func:`rodpump.dataset.sample.measure`).  Returns ``(severity, spec,
    params, result, curves, measured)``; raises ``SimulationError`` when the well does not
    settle or gives non-finite curves (``ParameterError`` for a state it refuses)."""
    from rodpump.dataset.sample import measure, resample_cycle
    from rodpump.errors import SimulationError
    from rodpump.simulator.simulation import simulate
    from rodpump.states import apply_states

    lo, hi = sev[state]
    s = float(rng.uniform(lo, hi))
    spec = state if lo == hi else f"{state}:{s:.4g}"
    pp = apply_states(p, spec)
    res = simulate(pp, record_all=False)
    if not res.converged:
        raise SimulationError("no periodic steady state")
    c = res.last_cycle
    curves = resample_cycle(c, 200)
    if not all(np.all(np.isfinite(v)) for v in curves.values()):
        raise SimulationError("non-finite curves")
    meas = measure(c, pp, int(rng.integers(2**31)))
    return s, spec, pp, res, curves, meas


def _row(sample_id, well_id, st, s, spec, pp, res, curves, meas, **extra):
    from rodpump.config import params_to_dict

    row = {"sample_id": sample_id, "well_id": well_id, "state": st, "states": [st],
           "severity": s, "spec": spec,
           "params": json.dumps(params_to_dict(pp), sort_keys=True),
           "spm": float(res.summary.spm), **extra}
    row.update({kk: np.asarray(v, np.float32) for kk, v in curves.items()})
    row.update({kk: (np.asarray(v, np.float32) if kk != "sensors" else v)
                for kk, v in meas.items()})
    return row


def _severities():
    from rodpump.states import list_states

    return {s.name: s.drawn_range for s in list_states()}


def fast_samples(n_wells, seed, nn0=NN0_FAST, start=0, progress=True, damping=None,
                 tag="fast", well_id=None, min_spm=None, per_well=None, rate=None):
    """Labelled rows of wells ``start .. start + n_wells - 1`` of ``seed`` at ``N / N_0``
    uniform in ``nn0`` [-] (and ``N >= min_spm`` [1/min] when given), and the runs refused
    (a dict: what -> why).

    ``damping = (lo, hi)``: the rod string's Gibbs damping factor replaced by a
    log-uniform draw in ``[lo, hi]`` (:func:`slow_samples`); ``tag`` and ``well_id`` (a
    function of ``(seed, i)``, default :func:`fast_well_id`) name the rows; ``per_well``:
    that many of the nine common states a well (drawn without replacement), else all
    nine; ``rate = (lo, hi)``: the pump sized for a gross liquid rate log-uniform in
    ``[lo, hi]`` [m^3/d] (:func:`high_rate_samples`); ``nn0 = None``: the well's own speed.
    ``progress``: True (lines on stderr), False or a callable taking a line."""
    from rodpump.errors import ParameterError, SimulationError
    from rodpump.states.population import first_mode_spm, sample_well

    log = _progress(progress)
    sev = _severities()
    rows, failed = [], {}
    t0 = time.perf_counter()
    for i in range(start, start + n_wells):
        rng = np.random.default_rng([seed, i, 0xFA57])
        r = None if nn0 is None else float(rng.uniform(*nn0))
        d_damp = (None if damping is None else
                  float(math.exp(rng.uniform(math.log(damping[0]), math.log(damping[1])))))
        q = (None if rate is None else
             float(math.exp(rng.uniform(math.log(rate[0]), math.log(rate[1])))))
        try:
            p0 = sample_well(seed, i, liquid_rate_m3d=q)
            if min_spm is not None:
                N0 = first_mode_spm(p0.rods.tapers, p0.fluid.density_kgm3)
                lo = max(nn0[0], min_spm / N0)
                if lo > nn0[1]:
                    raise ParameterError(f"N_0 = {N0:.1f} /min: N/N_0 <= {nn0[1]} is below "
                                         f"{min_spm} strokes/min")
                r = float(lo + (r - nn0[0]) / (nn0[1] - nn0[0]) * (nn0[1] - lo))
            if d_damp is not None:
                p0 = dc.replace(p0, rods=dc.replace(p0.rods, damping_factor=d_damp))
            if r is None:
                p, N0 = p0, first_mode_spm(p0.rods.tapers, p0.fluid.density_kgm3)
            else:
                p, N0 = at_frequency_ratio(p0, r)
        except (ParameterError, SimulationError) as e:
            failed[f"well {i}"] = str(e).splitlines()[0][:120]
            continue
        todo = (list(enumerate(COMMON_STATES)) if per_well is None else
                [(int(k), COMMON_STATES[int(k)]) for k in
                 sorted(rng.choice(len(COMMON_STATES), size=per_well, replace=False))])
        for k, st in todo:
            try:
                s, spec, pp, res, curves, meas = labelled_sample(p, st, sev, rng)
            except (ParameterError, SimulationError) as e:
                failed[f"{i}/{st}"] = str(e).splitlines()[0][:120]
                continue
            rows.append(_row(f"{tag}-{seed}-{i:05d}-{k}", (well_id or fast_well_id)(seed, i),
                             st, s, spec, pp, res, curves, meas,
                             nn0=float(res.summary.spm) / N0,
                             damping_factor=float(pp.rods.damping_factor)))
        if log:
            head = "" if r is None else f"N/N0 {r:.2f}; "
            log(f"  well {i}: {head}{len(rows)} samples, {len(failed)} refused "
                f"({time.perf_counter() - t0:.0f} s)")
    return rows, failed


def slow_samples(n_wells, seed, nn0=NN0_SLOW, damping=DAMPING_SLOW, per_well=4,
                 min_spm=MIN_SPM_SLOW, start=0, progress=True):
    """Rows and refused runs of ``n_wells`` slow, well-damped wells (``N/N_0`` in ``nn0``
    [-], not below ``min_spm`` [1/min]; Gibbs damping log-uniform in ``damping`` [-];
    ``per_well`` of the nine common states a well); see :func:`fast_samples`."""
    return fast_samples(n_wells, seed, nn0, start, progress, damping=damping, tag="slow",
                        well_id=slow_well_id, min_spm=min_spm, per_well=per_well)


def high_rate_samples(n_wells, seed, rate=RATE_HIGH, per_well=4, start=0, progress=True):
    """Rows and refused runs of ``n_wells`` high-rate wells (the pump sized for a gross
    liquid rate log-uniform in ``rate`` [m^3/d], the well's own speed; ``per_well`` of the
    nine common states a well); see :func:`fast_samples`."""
    return fast_samples(n_wells, seed, None, start, progress, tag="rate",
                        well_id=high_rate_well_id, per_well=per_well, rate=rate)


def well_loads(p, intake_pressure_Pa):
    """Quasi-static loads of the population's balance: ``(F_up, F_dn, m_rod)``.

    ``F_up = W_rb + F_o + F_c``, ``F_dn = W_rb - F_c`` [N] (as in
    :mod:`rodpump.states.population`), the fluid load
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
    imbalance factor (the drawn counterweight over the balanced one on the drawn unit).
    ``spm`` [1/min] and ``intake_pressure_Pa`` [Pa]: the well's own (simulated on its
    drawn unit).  Returns ``(params, info)``."""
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


def wide_samples(n_wells, seed, per_well=4, start=0, progress=True):
    """Rows and refused runs of ``n_wells`` wells of ``seed`` on units of A/C uniform in
    :data:`A_OVER_C` and P/C in :data:`P_OVER_C` (:func:`wide_unit`), ``per_well`` of the
    nine common states a well; rows carry ``a_over_c``, ``p_over_c``."""
    from rodpump.errors import ParameterError, SimulationError
    from rodpump.simulator.simulation import simulate
    from rodpump.states.population import sample_well

    log = _progress(progress)
    sev = _severities()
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
        for k in rng.choice(len(COMMON_STATES), size=min(per_well, len(COMMON_STATES)),
                            replace=False):
            st = COMMON_STATES[int(k)]
            try:
                s, spec, pp, res, curves, meas = labelled_sample(p, st, sev, rng)
            except (ParameterError, SimulationError) as e:
                failed[f"{i}/{st}"] = str(e).splitlines()[0][:120]
                continue
            rows.append(_row(f"wide-{seed}-{i:05d}-{int(k)}", wide_well_id(seed, i), st, s,
                             spec, pp, res, curves, meas, a_over_c=ac, p_over_c=pc))
        if log and (i % 10 == 0 or i == start + n_wells - 1):
            log(f"  well {i}: A/C {ac:.2f} P/C {pc:.2f}; {len(rows)} samples, "
                f"{len(failed)} refused ({time.perf_counter() - t0:.0f} s)")
    return rows, failed


def write_rows(out, rows, failed) -> str:
    """Write ``rows`` as the Parquet file ``out`` (atomically; a format that holds data
    only, read by :func:`rodpump.diagnosis.data.load_samples`) and ``failed`` as
    ``out.failed.json``; returns a one-line summary."""
    import numpy as np
    import pyarrow as pa
    import pyarrow.parquet as pq

    def plain(v):
        if isinstance(v, np.ndarray):
            return v.tolist()
        if isinstance(v, np.generic):
            return v.item()
        if isinstance(v, dict):
            return json.dumps(v, sort_keys=True, default=str)
        return v

    out = Path(out)
    tmp = out.with_suffix(out.suffix + ".tmp")
    pq.write_table(pa.Table.from_pylist([{k: plain(v) for k, v in r.items()} for r in rows]),
                   tmp, compression="zstd")
    tmp.replace(out)
    states = {s: sum(r["state"] == s for r in rows) for s in COMMON_STATES}
    (out.with_suffix(".failed.json")).write_text(json.dumps(failed, indent=1))
    return (f"wrote {out}: {len(rows)} samples of {len({r['well_id'] for r in rows})} wells "
            f"{states}; {len(failed)} runs refused")


def preset_sample(preset: str, spec: str = "normal", seed: int = 0, n_points: int = 200) -> dict:
    """One labelled sample of the built-in preset ``preset`` in the state ``spec`` (as
    :func:`rodpump.states.apply_states` takes it), as a :func:`rodpump.dataset.load` row:
    the true last cycle on ``n_points`` instants and its field measurement (``meas_*``) by
    the sensors of :mod:`rodpump.states.measurement` drawn from ``seed``."""
    from rodpump.config import load_preset
    from rodpump.dataset.sample import measure, resample_cycle
    from rodpump.simulator.simulation import simulate
    from rodpump.states import apply_states, parse_state_spec

    p = apply_states(load_preset(preset), spec)
    r = simulate(p, record_all=False)
    c = resample_cycle(r.last_cycle, n_points)
    names = parse_state_spec(spec).names
    row = {"sample_id": f"{preset}/{spec}", "well_id": 0, "spec": spec,
           "state": names[0] if names else "normal",
           "params": json.dumps({"motor": {"rated_power_W": p.motor.rated_power_W}}),
           "converged": bool(r.converged)}
    row.update(c)
    row.update(measure(r.last_cycle, p, seed))
    return row
