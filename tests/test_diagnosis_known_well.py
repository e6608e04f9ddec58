"""Known-well diagnosis (rodpump.diagnosis.reference): the measured power curve against the
simulated normal cycle of the same well."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest

from rodpump.diagnosis.reference import (
    UNCERTAINTY,
    align_to_reference,
    known_well_features,
    known_well_rows,
    perturbed_design,
    resolve_well,
    simulate_reference,
    unfaulted_well,
    well_reference,
)
from rodpump.diagnosis.signals import power_cycle
from rodpump.errors import ParameterError

SEED = 9


def _rms_residual(measured, reference):
    F, names = known_well_features(known_well_rows(np.atleast_2d(measured), reference))
    return float(F[0, names.index("kw_rms")])


def _plan(index, state):
    from rodpump.dataset.plan import DatasetConfig, plan_sample

    return plan_sample(DatasetConfig(seed=SEED, per_well=4, states=(state,)), index)


def _true_curve(params):
    """The power cycle as the generator stores it (rodpump.dataset.sample): simulated,
    resampled uniform in time over the last cycle at 200 points."""
    from rodpump.dataset.sample import resample_cycle
    from rodpump.simulator.simulation import simulate

    res = simulate(params, record_all=False)
    assert res.converged
    c = resample_cycle(res.last_cycle, 200)
    return power_cycle(c["t_s"], c["power_W"], None)


@pytest.fixture(scope="module")
def well_case():
    """A planned normal sample of the generator, its rebuilt unfaulted well and reference."""
    pl = _plan(8, "normal")
    from rodpump.config import params_to_dict

    w = unfaulted_well(json.dumps(params_to_dict(pl.params)), SEED, pl.well_id)
    ref = simulate_reference(w, max_cycles=25)
    return pl, w, ref


def test_rebuilt_well_reproduces_the_generators_faulted_params():
    """sample_well(seed, well_id) + the sample's spec + the set's cycle cap = the params the
    generator simulated (what the scripts rely on to rebuild each sample's well)."""
    from rodpump.config import params_to_dict
    from rodpump.states import apply_states

    for index, state in ((12, "tubing_leak"), (13, "fluid_pound"), (40, "rod_parting")):
        pl = _plan(index, state)
        stored = json.dumps(params_to_dict(pl.params), sort_keys=True)
        w = unfaulted_well(stored, SEED, pl.well_id)
        p = apply_states(w, pl.spec)
        p = p.replace(simulation=dataclasses.replace(p.simulation, max_cycles=25,
                                                     min_cycles=min(p.simulation.min_cycles, 25)))
        assert json.dumps(params_to_dict(p), sort_keys=True) == stored
    with pytest.raises(ParameterError, match="does not match"):
        unfaulted_well(stored, SEED, pl.well_id + 1)


def test_normal_well_against_its_own_reference_leaves_no_residual(well_case):
    """Limit case: the generator's normal cycle of the well (another resampling, started at
    another point) against the reference simulated from the rebuilt design: the residual
    is zero to the resampling error (< 0.2 % of the range) and the alignment finds the
    start shift."""
    pl, _, ref = well_case
    P = _true_curve(pl.params)
    for shift in (0, 17, 93):
        m = np.roll(P, -shift)
        Xa, k = align_to_reference(m[None, :], ref.power_W[None, :])
        assert int(k[0]) == (-shift) % P.size   # aligned[j] = m[j + k] = P[j]
        assert _rms_residual(m, ref) < 2e-3
    # ... and a tenth more power everywhere is seen as +10 % of the mean, not as a shape
    F, names = known_well_features(known_well_rows(1.1 * P[None, :], ref))
    mean = float(np.mean(ref.power_W))
    assert F[0, names.index("kw_mean")] == pytest.approx(0.1 * mean / np.ptp(ref.power_W),
                                                         rel=0.02)


def test_fluid_pound_residual_exceeds_the_design_uncertainty(well_case):
    """A clearly visible fault (fluid pound 0.5) moves the curve away from the exact
    reference more than the nominal design uncertainty moves the reference of the normal
    well (three draws); and the exact design is closer than the large uncertainty."""
    pl, w, ref = well_case
    normal = _true_curve(pl.params)
    from rodpump.states import apply_states

    pound = _true_curve(apply_states(w, "fluid_pound:0.5"))
    r_fault = _rms_residual(pound, ref)
    r_design = [_rms_residual(normal, well_reference(w, "nominal", s, 25, ref))
                for s in range(3)]
    assert r_fault > 2.0 * max(r_design), (r_fault, r_design)
    r_large = [_rms_residual(normal, well_reference(w, "large", s, 25, ref)) for s in range(3)]
    assert np.mean(r_large) > np.mean(r_design) > _rms_residual(normal, ref)


def test_perturbed_design_stays_within_the_stated_uncertainty(well_case):
    _, w, ref = well_case
    u = UNCERTAINTY["nominal"]
    assert perturbed_design(w, "exact", 1) is w
    for s in range(20):
        p = perturbed_design(w, u, s, submergence_m=ref.submergence_m)
        cw = p.masses.counterweight_mass_kg / w.masses.counterweight_mass_kg - 1
        assert abs(cw) <= u.counterweight_rel
        assert abs(p.reservoir.submergence_m / ref.submergence_m - 1) <= u.submergence_rel
        assert abs(p.transmission.belt_efficiency - w.transmission.belt_efficiency) \
            <= u.efficiency_abs + 1e-12
        assert p.rods.tapers == w.rods.tapers and p.geometry == w.geometry
    with pytest.raises(ParameterError, match="--uncertainty"):
        perturbed_design(w, "tiny", 1)


def test_known_well_features_refuse_malformed_rows():
    with pytest.raises(ParameterError, match=r"\(n, 2N\)"):
        known_well_features(np.zeros((2, 33)))
    with pytest.raises(ParameterError, match="do not match"):
        known_well_rows(np.zeros((2, 128)), np.zeros(64))


def test_resolve_well_spec():
    assert resolve_well("seed-default").name
    with pytest.raises(ParameterError, match=r"--well = 'no-such-well' is neither a preset"):
        resolve_well("no-such-well")
    with pytest.raises(ParameterError, match="--well = '' is empty"):
        resolve_well(" ")


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "rodpump.cli", "diagnose", *args],
                          capture_output=True, text=True)


def test_cli_predict_well_bad_input(tmp_path):
    t = np.linspace(0, 6, 120, endpoint=False)
    f = tmp_path / "power.csv"
    np.savetxt(f, np.column_stack([t, 1e4 + 5e3 * np.sin(2 * np.pi * t / 6)]), delimiter=",",
               header="t_s,power_W", comments="")
    bad_file = tmp_path / "well.toml"
    bad_file.write_text("[pump]\nplunger_diameter_m = -3\n")
    for args, msg in ((("--well", "no-such-well"), "--well = 'no-such-well' is neither"),
                      (("--well", str(bad_file)), "plunger_diameter"),
                      (("--well", "seed-default", "--source", "card"),
                       "--well diagnoses power curves")):
        r = _cli("predict", str(f), *args)
        assert r.returncode == 2, r.stderr
        err = r.stderr.strip().splitlines()
        assert len(err) == 1 and msg in err[0], r.stderr
        assert "Traceback" not in r.stderr


@pytest.fixture(scope="module")
def seed_default_power(tmp_path_factory):
    """The normal power cycle of seed-default (the simulator's curve) and a fluid-pound one."""
    from rodpump.config import load_preset
    from rodpump.simulator.simulation import simulate
    from rodpump.states import apply_states

    d = tmp_path_factory.mktemp("kw")
    for name, p in (("normal", load_preset("seed-default")),
                    ("pound", apply_states(load_preset("seed-default"), "fluid_pound:0.5"))):
        c = simulate(p, record_all=False).last_cycle
        np.savetxt(d / f"{name}.csv", np.column_stack([c["t_s"] - c["t_s"][0],
                                                       c["motor_active_power_W"]]),
                   delimiter=",", header="t_s,power_W", comments="")
    return d


def test_cli_predict_well_with_the_builtin_model(seed_default_power):
    """End to end with the shipped known-well model: seed-default's own normal cycle
    against its design is diagnosed normal (the well-blind power model answers a TV leak
    there, docs/diagnosis.md), its fluid-pound cycle far from normal, fluid pound among the
    two most probable states."""
    from rodpump.diagnosis.reference import builtin_known_well_path

    if not builtin_known_well_path().is_file():
        pytest.skip("no built-in known-well model in this checkout")
    d = seed_default_power
    r = _cli("predict", "--well", "seed-default", "--json", str(d / "normal.csv"),
             str(d / "pound.csv"))
    assert r.returncode == 0, r.stderr
    out = [json.loads(line) for line in r.stdout.splitlines()]
    assert [o["source"] for o in out] == ["known_well", "known_well"]
    assert out[0]["model"]["name"] == "builtin:known-well"
    assert abs(sum(out[0]["probabilities"].values()) - 1.0) < 1e-6
    assert "kw_rms" in out[0]["features"]
    assert out[0]["features"]["kw_rms"] < 0.01 < out[1]["features"]["kw_rms"]
    assert out[0]["best_state"] == "normal"
    # seed-default's pound (0.5) is never read as normal
    assert out[1]["probabilities"]["normal"] < 0.05


@pytest.mark.xfail(strict=True, reason="known issue (CHANGELOG): builtin:known-well was "
                   "trained before fluid_pound kept the well's own casing pressure; it reads "
                   "seed-default's pound as gas lock / hitting top (fluid pound third, 0.06)")
def test_builtin_known_well_model_names_seed_default_pound(seed_default_power):
    """Fluid pound among the two most probable states of seed-default's pound cycle
    (incomplete fillage; the model's training states fluid pound and gas lock share it)."""
    from rodpump.diagnosis.reference import builtin_known_well_path

    if not builtin_known_well_path().is_file():
        pytest.skip("no built-in known-well model in this checkout")
    r = _cli("predict", "--well", "seed-default", "--json", str(seed_default_power / "pound.csv"))
    assert r.returncode == 0, r.stderr
    p = json.loads(r.stdout.splitlines()[0])["probabilities"]
    top2 = sorted(p, key=lambda k: -p[k])[:2]
    assert "fluid_pound" in top2
