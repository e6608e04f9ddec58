"""A small labelled set of FAST (near-resonant) wells, N/N_0 = 0.3-0.5, for the card model.

    PYTHONPATH=src python scripts/diagnosis_fast_wells.py --out FILE.pkl [--wells 120]
        [--seed 31] [--nn0 0.3,0.5] [--start 0]

The default population (rodpump.states.population, frozen) draws N/N_0 lognormally with
a cap at 0.40 and an acceleration limit, so final-train holds 3 wells of 2000 above
N/N_0 = 0.30 and none above 0.31; the card model reads near-resonant wells at 0.27
(scripts/diagnosis_stress.py, "resonant").  This script makes the missing wells without
touching the population: wells ``sample_well(seed, i)`` with the gear ratio scaled so
that the crank turns at ``N = r N_0`` (``r`` uniform in ``--nn0``; N_0 the string's first
mode, :func:`rodpump.states.population.first_mode_spm`), the nine common states at random
severities within each state's range, simulated to periodic steady state, measured by the
field sensor models (:func:`rodpump.dataset.sample.measure`, the dataset generator's own).
Runs that do not settle or stall are counted and left out.

The rows have the columns of a rodpump.dataset sample (curves, ``meas_*``, ``params``,
``well_id`` = 900,000,000 + 100,000 seed + i), written as a pickle that ``rodpump diagnose train
--extra-data`` reads.  Seeds: 31 for training, 32 for the held-out check (never 9/10, the
final sets' seeds).  Progress on stderr; the file is written atomically at the end, and
``--start`` resumes a run in parts.
"""

from __future__ import annotations

import argparse
import json
import math
import pickle
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
COMMON = ("normal", "gas_interference", "fluid_pound", "travelling_valve_leak",
          "standing_valve_leak", "double_valve_leak", "hitting_top", "hitting_bottom",
          "rod_parting")


def at_frequency_ratio(p, r):
    """The well with its crank speed changed to ``N / N_0 = r`` (gear ratio scaled) and
    ``(p, N_0, N)``."""
    import dataclasses as dc

    from rodpump.simulator.simulation import simulate
    from rodpump.states.population import first_mode_spm

    N0 = first_mode_spm(p.rods.tapers, p.fluid.density_kgm3)
    N = simulate(p, record_all=False).summary.spm
    t = dc.replace(p.transmission, gear_ratio=p.transmission.gear_ratio * N / (r * N0))
    return dc.replace(p, transmission=t), N0


def fast_well_id(seed: int, i: int) -> int:
    """Integer well id of fast well ``i`` of ``seed`` (apart from the population sets' ids)."""
    return 900_000_000 + int(seed) * 100_000 + int(i)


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


def fast_samples(n_wells, seed, nn0=(0.3, 0.5), start=0, progress=True, damping=None,
                 tag="fast", well_id=None, min_spm=None, per_well=None):
    """Labelled rows of ``n_wells`` wells of ``seed`` at ``N / N_0`` uniform in ``nn0``
    (and ``N >= min_spm`` when given), the nine common states each, and the runs refused.
    ``damping = (lo, hi)``: the rod string's Gibbs damping factor replaced by a log-uniform
    draw in ``[lo, hi]`` (scripts/diagnosis_slow_wells.py); ``tag`` and ``well_id`` name
    the rows; ``per_well``: that many of the nine states a well (drawn without
    replacement), else all nine."""
    from rodpump.config import params_to_dict
    from rodpump.errors import ParameterError, SimulationError
    from rodpump.states import list_states
    from rodpump.states.population import sample_well

    sev = {s.name: (s.severity_min, s.severity_max) for s in list_states()}
    rows, failed = [], {}
    t0 = time.perf_counter()
    for i in range(start, start + n_wells):
        rng = np.random.default_rng([seed, i, 0xFA57])
        r = float(rng.uniform(*nn0))
        d_damp = (None if damping is None else
                  float(math.exp(rng.uniform(math.log(damping[0]), math.log(damping[1])))))
        try:
            p0 = sample_well(seed, i)
            if min_spm is not None:
                from rodpump.states.population import first_mode_spm
                N0 = first_mode_spm(p0.rods.tapers, p0.fluid.density_kgm3)
                lo = max(nn0[0], min_spm / N0)
                if lo > nn0[1]:
                    raise ParameterError(f"N_0 = {N0:.1f} /min: N/N_0 <= {nn0[1]} is below "
                                         f"{min_spm} strokes/min")
                r = float(lo + (r - nn0[0]) / (nn0[1] - nn0[0]) * (nn0[1] - lo))
            if d_damp is not None:
                import dataclasses as dc
                p0 = dc.replace(p0, rods=dc.replace(p0.rods, damping_factor=d_damp))
            p, N0 = at_frequency_ratio(p0, r)
        except (ParameterError, SimulationError) as e:
            failed[f"well {i}"] = str(e).splitlines()[0][:120]
            continue
        todo = (list(enumerate(COMMON)) if per_well is None else
                [(int(k), COMMON[int(k)]) for k in
                 sorted(rng.choice(len(COMMON), size=per_well, replace=False))])
        for k, st in todo:
            try:
                s, spec, pp, res, curves, meas = labelled_sample(p, st, sev, rng)
            except (ParameterError, SimulationError) as e:
                failed[f"{i}/{st}"] = str(e).splitlines()[0][:120]
                continue
            wid = (well_id or fast_well_id)(seed, i)
            row = {"sample_id": f"{tag}-{seed}-{i:05d}-{k}", "well_id": wid,
                   "state": st, "states": [st], "severity": s, "spec": spec,
                   "params": json.dumps(params_to_dict(pp), sort_keys=True),
                   "spm": float(res.summary.spm), "nn0": float(res.summary.spm) / N0,
                   "damping_factor": float(pp.rods.damping_factor)}
            row.update({kk: np.asarray(v, np.float32) for kk, v in curves.items()})
            row.update({kk: (np.asarray(v, np.float32) if kk != "sensors" else v)
                        for kk, v in meas.items()})
            rows.append(row)
        if progress:
            print(f"  well {i}: N/N0 {r:.2f}; {len(rows)} samples, {len(failed)} refused "
                  f"({time.perf_counter() - t0:.0f} s)", file=sys.stderr, flush=True)
    return rows, failed


def write_rows(out, rows, failed):
    """The pickle ``out`` (atomically) and ``out.failed.json``; a one-line summary."""
    out = Path(out)
    tmp = out.with_suffix(out.suffix + ".tmp")
    with open(tmp, "wb") as fh:
        pickle.dump(rows, fh)
    tmp.replace(out)
    states = {s: sum(r["state"] == s for r in rows) for s in COMMON}
    print(f"wrote {out}: {len(rows)} samples of {len({r['well_id'] for r in rows})} wells "
          f"{states}; {len(failed)} runs refused")
    (out.with_suffix(".failed.json")).write_text(json.dumps(failed, indent=1))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--wells", type=int, default=120)
    ap.add_argument("--seed", type=int, default=31)
    ap.add_argument("--start", type=int, default=0)
    ap.add_argument("--nn0", default="0.3,0.5")
    a = ap.parse_args(argv)
    lo, hi = (float(v) for v in a.nn0.split(","))
    if not (0.0 < lo < hi < 1.0) or math.isnan(lo + hi):
        ap.error(f"--nn0 = {a.nn0!r}: two ratios 0 < lo < hi < 1")
    rows, failed = fast_samples(a.wells, a.seed, (lo, hi), a.start)
    write_rows(a.out, rows, failed)


if __name__ == "__main__":
    main()
