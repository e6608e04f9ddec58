"""Wells on pumping units of other proportions (scripts/diagnosis_wide_units.py)."""

import importlib.util
import pickle
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SPEC = importlib.util.spec_from_file_location("diagnosis_wide_units",
                                              ROOT / "scripts" / "diagnosis_wide_units.py")
W = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(W)


def _well(i):
    from rodpump.simulator.simulation import simulate
    from rodpump.states.population import sample_well

    p0 = sample_well(41, i)
    r0 = simulate(p0, record_all=False)
    return p0, r0.summary.spm, r0.summary.intake_pressure_Pa


@pytest.mark.parametrize("ac,pc", [(0.85, 1.31), (1.75, 1.02)])
def test_wide_unit_keeps_stroke_and_takes_proportions(ac, pc):
    p0, spm, p_in = _well(0)
    p, _ = W.wide_unit(p0, ac, pc, spm, p_in)
    g = p.geometry
    assert g.stroke_m == pytest.approx(p0.geometry.stroke_m, rel=1e-3)
    assert g.front_arm_m / g.rear_arm_m == pytest.approx(ac, rel=1e-9)
    assert g.pitman_length_m / g.rear_arm_m == pytest.approx(pc, rel=1e-9)
    # a short front arm needs a longer crank for the same stroke (S ~ 2 R A / C)
    assert g.crank_radius_m / g.rear_arm_m == pytest.approx(
        g.stroke_m / (2 * g.front_arm_m), rel=0.15)


def test_same_proportions_give_back_the_population_well():
    """On the population's own proportions the re-balanced well is the drawn one: the
    counterweight (mass and radius) the population gave it, so the imbalance is the
    population's."""
    for i in range(3):
        p0, spm, p_in = _well(i)
        if p0.geometry.unit_type != "conventional":
            continue
        g0 = p0.geometry
        p, _ = W.wide_unit(p0, g0.front_arm_m / g0.rear_arm_m,
                           g0.pitman_length_m / g0.rear_arm_m, spm, p_in)
        assert p.geometry.crank_radius_m == pytest.approx(g0.crank_radius_m, rel=1e-3)
        assert p.masses.counterweight_radius_m == pytest.approx(
            p0.masses.counterweight_radius_m, rel=1e-3)
        assert p.masses.counterweight_mass_kg == pytest.approx(
            p0.masses.counterweight_mass_kg, rel=0.01)


def test_balanced_wide_unit_equalises_the_torque_peaks():
    """At the balanced counterweight the quasi-static net crank torque's upstroke and
    downstroke peaks are equal (the balance criterion), on a short-front-arm unit; and
    the peak is well below that with no counterweight."""
    import dataclasses as dc
    import math

    from rodpump.states.population import _quasi_static_torque, unit_state

    p0, spm, p_in = _well(1)
    p, info = W.wide_unit(p0, 0.85, 1.31, spm, p_in)
    m = dc.replace(p.masses, counterweight_mass_kg=info["m_bal"])
    T = _quasi_static_torque(p.geometry, m, *info["loads"])
    g, mn = p.geometry.to_nt(), m.to_nt()
    up = np.array([unit_state(ph, g, mn, 0.0)[1] > 0 for ph in
                   g.phi_bottom + np.linspace(0.0, 2 * math.pi, 180, endpoint=False)])
    assert 60 < up.sum() < 120
    assert np.abs(T[up]).max() == pytest.approx(np.abs(T[~up]).max(), rel=0.02)
    T0 = _quasi_static_torque(p.geometry, dc.replace(m, counterweight_mass_kg=0.0),
                              *info["loads"])
    assert np.abs(T).max() < 0.7 * np.abs(T0).max()


def test_script_writes_extra_data(tmp_path):
    out = tmp_path / "w.pkl"
    W.main(["--out", str(out), "--wells", "2", "--seed", "42", "--per-well", "2"])
    rows = pickle.loads(out.read_bytes())
    assert 1 <= len(rows) <= 4
    assert all(r["state"] in W.COMMON and len(r["power_W"]) == 200 for r in rows)
    assert all(W.A_OVER_C[0] <= r["a_over_c"] <= W.A_OVER_C[1] for r in rows)
    res = W.evaluate(out, "builtin:power")
    assert res["all"][1] == len(rows) and 0.0 <= res["all"][0] <= 1.0
    assert sum(n for k, (_, n) in res.items() if k != "all") == len(rows)
