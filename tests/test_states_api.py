"""The states API (registry, spec parsing), the population sampler and the measurement model."""

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest

from rodpump.errors import ParameterError
from rodpump.states import apply_states, list_states, parse_state_spec
from rodpump.states.measurement import CardSensor, PowerSensor, measure_card, measure_power
from rodpump.states.population import rod_taper_fractions, sample_well


def test_registry_has_at_least_14_documented_states():
    st = list_states()
    assert len(st) >= 14
    names = [s.name for s in st]
    assert len(set(names)) == len(names)
    for s in st:
        assert s.description and s.physics
        assert s.severity_min <= s.severity_default <= s.severity_max


def test_spec_parsing_and_labels(seed_params):
    sp = parse_state_spec("gas_interference:0.6+travelling_valve_leak")
    assert sp.names == ("gas_interference", "travelling_valve_leak")
    assert sp.severities["gas_interference"] == 0.6
    assert sp.labels == ("gas_interference", "travelling_valve_leak")
    assert parse_state_spec("double_valve_leak").labels == ("standing_valve_leak",
                                                            "travelling_valve_leak")
    assert parse_state_spec("normal").is_normal and parse_state_spec("").is_normal
    for bad, msg in (("nope", "not a known working state"), ("gas_lock:2", "outside the allowed"),
                     ("gas_lock:x", "not a number"), ("gas_lock+gas_lock", "twice"),
                     ("gas_lock+", "empty term")):
        with pytest.raises(ParameterError, match=msg):
            parse_state_spec(bad)
    p = apply_states(seed_params, "gas_interference:0.6")
    assert p.pump.free_gas_fraction == 0.6 and "[state gas_interference:0.6]" in p.description
    assert apply_states(seed_params, "normal") is seed_params


def test_cli_states_json_lists_every_state():
    out = subprocess.run([sys.executable, "-m", "rodpump.cli", "states", "--json"],
                         capture_output=True, text=True, check=True).stdout
    d = json.loads(out)
    assert [x["name"] for x in d] == [s.name for s in list_states()]
    for x in d:
        assert {"name", "description", "severity_min", "severity_max"} <= set(x)
    txt = subprocess.run([sys.executable, "-m", "rodpump.cli", "states"], capture_output=True,
                         text=True, check=True).stdout
    assert len(txt.strip().splitlines()) == len(d)
    r = subprocess.run([sys.executable, "-m", "rodpump.cli", "simulate", "--state", "bogus",
                        "--out", "/tmp/i6-never"], capture_output=True, text=True)
    assert r.returncode == 2 and "bogus" in r.stderr and "Traceback" not in r.stderr


def test_rod_taper_rule_gives_equal_top_stress():
    # hand check of the API RP 11L rule: the static top stress of every taper is the same
    from rodpump.states.population import FT, IN, LBF, ROD_WEIGHT_LB_FT

    D, dp, grad = 2000.0, 1.5 * IN, 9.80665 * 1000.0
    tp = rod_taper_fractions(86, dp, D, grad)
    assert sum(L for L, _ in tp) == pytest.approx(D)
    F = np.pi * dp**2 / 4 * grad * D
    stresses = []
    for L, d in reversed(tp):
        F += ROD_WEIGHT_LB_FT[round(d / IN * 8)] * LBF / FT * L
        stresses.append(F / (np.pi * d**2 / 4))
    assert np.ptp(stresses) < 1e-9 * stresses[0]
    # the published RP 11L split for an 86 string with a 1.5 in plunger is about 22/24/54 %
    frac = [L / D for L, _ in tp]
    assert frac == pytest.approx([0.22, 0.24, 0.54], abs=0.03)


def test_population_is_reproducible_and_in_the_planned_ranges():
    a = sample_well(3, 7)
    assert a == sample_well(3, 7)
    assert a != sample_well(3, 8)
    ds, spms, bores = [], [], []
    for i in range(40):
        p = sample_well(11, i)
        ds.append(p.wellbore.pump_depth_m)
        bores.append(p.pump.plunger_diameter_m / 0.0254)
        spms.append(60 * p.supply.frequency_Hz / p.motor.pole_pairs / p.transmission.overall_ratio)
        assert 0.85 <= p.geometry.stroke_m <= 6.2  # 36-240 in (air-balanced long strokes)
    assert 300 <= min(ds) and max(ds) <= 3000 and np.ptp(ds) > 1000
    assert 1.06 <= min(bores) and max(bores) <= 3.75
    assert 1.4 <= min(spms) and max(spms) <= 12.5
    with pytest.raises(ParameterError, match="index"):
        sample_well(1, -1)


def test_measure_card_is_seeded_and_realistic():
    ph = np.linspace(0, 2 * np.pi, 2000, endpoint=False)
    x = 1.5 * (1 - np.cos(ph))
    F = 40e3 + 20e3 * (np.sin(ph) > 0)
    t = np.linspace(0, 10, 2000, endpoint=False)
    m1 = measure_card(x, F, t, seed=5)
    m2 = measure_card(x, F, t, seed=5)
    assert np.array_equal(m1.load_N, m2.load_N) and 100 <= m1.load_N.size <= 250
    m3 = measure_card(x, F, t, seed=6)
    assert not np.array_equal(m1.load_N, m3.load_N)
    # quantized to the load-cell resolution, noise of the order of the set level
    m = measure_card(x, F, t, seed=1, sensor=CardSensor(n_samples=200, position_source="ideal",
                                                       load_noise_fs=0.0, load_gain_error=0.0,
                                                       load_offset_fs=0.0, load_bits=12,
                                                       load_bandwidth_Hz=1e4,
                                                       position_noise_m=0.0, load_spikes=0,
                                                       load_resolution_N=0.0,
                                                       position_resolution_m=0.0,
                                                       vibration_fs=0.0))
    q = m.full_scale_N / 4096
    assert np.allclose(m.load_N / q, np.round(m.load_N / q))
    assert np.max(np.abs(m.load_N - np.interp(m.t_s, t, F))) <= 0.5 * q + 1e-9
    # electrical spikes: single samples off by 1-5 % of the full scale, the rest untouched
    ms = measure_card(x, F, t, seed=1, sensor=dataclasses.replace(m.sensor, load_spikes=2))
    off = np.abs(ms.load_N - m.load_N)
    assert 1 <= np.sum(off > 0.5 * q) <= 2
    assert 0.01 * m.full_scale_N - q <= off.max() <= 0.05 * m.full_scale_N + q
    with pytest.raises(ParameterError, match="position_source"):
        measure_card(x, F, t, sensor=CardSensor(position_source="laser"))
    with pytest.raises(ParameterError, match="load_spikes"):
        measure_card(x, F, t, sensor=CardSensor(load_spikes=-1))
    with pytest.raises(ParameterError, match="load_N"):
        measure_card(x, F[:10], t)


def test_measure_power_filter_and_rate():
    t = np.arange(0, 20, 0.005)
    P = 10e3 + 5e3 * np.sin(2 * np.pi * t / 10)
    m = measure_power(t, P, seed=2, sensor=PowerSensor(rate_Hz=10, tau_s=0.0, noise_frac=0.0,
                                                       gain_error=0.0, bits=16))
    assert np.median(np.diff(m.t_s)) == pytest.approx(0.1)
    assert np.max(np.abs(m.power_W - np.interp(m.t_s, t, P))) < 3 * 15e3 / 2**16
    # a first-order filter delays a slow sine by about tau (phase lag atan(w tau))
    mf = measure_power(t, P, seed=2, sensor=PowerSensor(rate_Hz=200, tau_s=0.5, noise_frac=0.0,
                                                        gain_error=0.0, bits=16))
    w = 2 * np.pi / 10
    sel = mf.t_s > 10
    ref = 10e3 + 5e3 / np.sqrt(1 + (w * 0.5) ** 2) * np.sin(w * mf.t_s[sel] - np.arctan(w * 0.5))
    assert np.max(np.abs(mf.power_W[sel] - ref)) < 30.0
    with pytest.raises(ParameterError, match="rate_Hz"):
        measure_power(t, P, sensor=PowerSensor(rate_Hz=1000))


def test_population_wells_simulate_without_stalling():
    """Motor sized for the load and counterweight balanced: random wells run to steady state,
    with a pump that is nearly full in the normal state and a loaded but not overloaded motor."""
    from rodpump.simulator.simulation import simulate

    for i in (*range(6), 'fibreglass'):
        p = sample_well(2024, i) if i != 'fibreglass' else next(
            q for q in (sample_well(7, j) for j in range(40)) if "fibreglass" in q.description)
        r = simulate(p)
        s = r.summary
        assert r.converged, p.description
        assert s.fillage > 0.93, p.description
        # not pumped off: the fluid level stands above the intake all cycle (the former
        # inflow design, 0.85-0.95 of a displacement without overtravel, left a third of the
        # normal wells at ~1 m submergence with fillage 0.77-0.9)
        assert r.last_cycle["submergence_m"].min() > 5.0, p.description
        assert 0.1 * p.motor.rated_power_W < s.mean_power_W < 1.1 * p.motor.rated_power_W
        assert s.mprl_N > 0, p.description


def test_every_state_at_every_severity_gives_valid_parameters():
    """apply_states never produces a parameter set the validators refuse: each state at its
    minimum, default and maximum severity, alone and combined, on presets and random wells
    (hypothesis draws the wells, states and severities)."""
    from hypothesis import given, settings
    from hypothesis import strategies as st

    from rodpump.config import load_preset

    states = [s for s in list_states() if s.name != "normal"]
    wells = [load_preset(n) for n in ("seed-default", "shallow-light", "deep-tapered")]

    @settings(max_examples=30, deadline=None)
    @given(w=st.integers(0, 30), i=st.integers(0, len(states) - 1),
           j=st.integers(0, len(states) - 1), a=st.floats(0, 1), b=st.floats(0, 1))
    def check(w, i, j, a, b):
        p = wells[w] if w < len(wells) else sample_well(5, w)
        s1, s2 = states[i], states[j]
        v1 = s1.severity_min + a * (s1.severity_max - s1.severity_min)
        v2 = s2.severity_min + b * (s2.severity_max - s2.severity_min)
        spec = f"{s1.name}:{v1!r}" if i == j else f"{s1.name}:{v1!r}+{s2.name}:{v2!r}"
        q = apply_states(p, spec)
        from rodpump.simulator.well import build_model

        build_model(q)  # the cross-checks of the compiled model pass too

    check()


def test_balance_counterweight_is_the_minimax_of_the_direct_torque():
    """The linear-in-mass shortcut against the torque curve evaluated directly at the
    chosen mass (Eq. (1.17) is linear in m_cw): same peak, and a local minimum of the
    peak net torque."""
    import dataclasses as dc

    from rodpump.states.population import _quasi_static_torque, balance_counterweight

    p = sample_well(4, 2)
    masses = dc.replace(p.masses, counterweight_mass_kg=0.0)
    args = (60e3, 25e3, 3000.0, 2 * np.pi * 6 / 60)
    m, pk = balance_counterweight(p.geometry, masses, *args)

    def direct(mm):
        return float(np.abs(_quasi_static_torque(
            p.geometry, dc.replace(masses, counterweight_mass_kg=mm), *args)).max())

    assert direct(m) == pytest.approx(pk, rel=1e-9)
    assert direct(m + 20.0) >= pk and direct(m - 20.0) >= pk


def test_population_draws_the_visible_part_of_each_allowed_range():
    """``State.drawn`` lies inside the allowed range, and the dataset plan draws every
    sample's severity inside its state's drawn range (the allowed range when none)."""
    from rodpump.dataset import DatasetConfig, plan_sample

    for s in list_states():
        lo, hi = s.drawn_range
        assert s.severity_min <= lo <= hi <= s.severity_max, s.name
        d = s.to_dict()
        assert (d["drawn_min"], d["drawn_max"]) == (lo, hi)
    by = {s.name: s for s in list_states()}
    names = ("rod_parting", "hitting_bottom", "travelling_valve_leak", "tubing_leak")
    cfg = DatasetConfig(seed=3, states=names, per_well=1)
    seen = set()
    for i in range(40):
        pl = plan_sample(cfg, i)
        lo, hi = by[pl.state].drawn_range
        assert lo <= pl.severities[0] <= hi, (pl.state, pl.severities)
        seen.add(pl.state)
    assert seen == set(names)
    assert by["rod_parting"].drawn_range[0] > by["rod_parting"].severity_min
