"""V/f converter supply of the kernel (selected by data) and the speed profile within the
stroke."""

import math
from dataclasses import replace

import numpy as np
import pytest

from rodpump.config import apply_overrides, params_from_dict, preset_dict
from rodpump.errors import ParameterError
from rodpump.simulator.simulation import simulate
from rodpump.simulator.supply import GridSupply, supply_voltage, vf_frequency


def test_vf_profile_keeps_the_cycle_time():
    """The mean of 1/f over a revolution equals 1/f_mean (same SPM), by quadrature."""
    sp = GridSupply(kind="vf", frequency_Hz=50.0, speed_variation=0.3).to_nt(0.7)
    phi = np.linspace(0, 2 * math.pi, 20001)
    inv = np.array([1.0 / vf_frequency(x, sp) for x in phi])
    assert np.trapezoid(inv, phi) / (2 * math.pi) == pytest.approx(1 / 50.0, rel=1e-9)
    # lowest a quarter turn after the bottom (mid upstroke), V/f ratio kept below U_max
    assert vf_frequency(0.7 + math.pi / 2, sp) == pytest.approx(50 / math.sqrt(0.91) * 0.7)
    u_d, u_q, w_s = supply_voltage(0.0, 0.7 + math.pi / 2, sp)
    assert u_d == pytest.approx(math.sqrt(2 / 3) * 380 * w_s / (2 * math.pi * 50))
    u_d, _, _ = supply_voltage(0.0, 0.7 - math.pi / 2, sp)       # above 50 Hz: capped
    assert u_d == pytest.approx(math.sqrt(2 / 3) * 380)


def test_vf_at_constant_frequency_is_the_grid(seed_result):
    p = seed_result.params
    q = replace(p, supply=replace(p.supply, kind="vf"))
    r = simulate(q)
    assert r.summary.energy_per_cycle_J == pytest.approx(
        seed_result.summary.energy_per_cycle_J, rel=1e-9)


def test_slow_upstroke_profile(seed_result):
    p = seed_result.params
    q = replace(p, supply=replace(p.supply, kind="vf", speed_variation=0.25))
    r = simulate(q)
    assert r.converged and abs(r.energy_balance.relative_residual) < 1e-6
    c = r.last_cycle
    t = c["t_s"]
    k = int(np.argmax(c["polished_rod_position_m"]))
    T = t[-1] - t[0]
    assert (t[k] - t[0]) > 0.55 * T                       # upstroke takes longer
    assert r.summary.spm == pytest.approx(seed_result.summary.spm, rel=0.01)
    assert r.summary.pprl_N < seed_result.summary.pprl_N  # slower upstroke: less dynamic load


def test_bad_supply():
    d = preset_dict("seed-default")
    with pytest.raises(ParameterError, match="supply.speed_variation"):
        params_from_dict(apply_overrides(d, ["supply.speed_variation=0.2"]))
    with pytest.raises(ParameterError, match="supply.kind"):
        params_from_dict(apply_overrides(d, ["supply.kind='dc'"]))
    with pytest.raises(ParameterError, match="supply.speed_variation"):
        params_from_dict(apply_overrides(d, ["supply.kind='vf'", "supply.speed_variation=0.7"]))


def test_speed_profile_mean_is_the_exact_integral():
    """mean(1/g) of the piecewise-linear profile: closed form against fine quadrature, and
    the sine table tends to 1/sqrt(1 - k^2)."""
    from rodpump.simulator.supply import speed_profile_mean

    g = np.array([1.0, 0.6, 1.4, 1.4, 0.9])
    n = g.size
    x = np.linspace(0.0, n, 200001)
    gi = np.interp(x, np.arange(n + 1), np.append(g, g[0]))
    assert speed_profile_mean(g) == pytest.approx(np.trapezoid(1 / gi, x) / n, rel=1e-8)
    k = 0.3
    th = 2 * math.pi * np.arange(3600) / 3600
    assert speed_profile_mean(1 - k * np.sin(th)) == pytest.approx(1 / math.sqrt(1 - k * k),
                                                                    rel=1e-6)


@pytest.mark.parametrize("shape", ["sine", "square", "bottom", "reversals"])
@pytest.mark.parametrize("direction", [1, -1])
def test_speed_profile_table_keeps_the_cycle_time(shape, direction):
    """Every shape, both directions: the time average of 1/f over a revolution is 1/f_mean
    (quadrature of the compiled frequency), so the SPM is that of constant frequency."""
    from rodpump.energy.speed import profile_shape

    g = profile_shape(shape, 0.3, direction, up_fraction=0.55, n=36)
    sp = GridSupply(kind="vf", frequency_Hz=50.0, speed_profile=g).to_nt(0.7)
    phi = np.linspace(0.7, 0.7 + 2 * math.pi, 36 * 400 + 1)
    inv = np.array([1.0 / vf_frequency(x, sp) for x in phi])
    assert np.trapezoid(inv, phi) / (2 * math.pi) == pytest.approx(1 / 50.0, rel=1e-6)
    f = np.array([vf_frequency(x, sp) for x in phi[:-1:400]])
    assert f / f.mean() == pytest.approx(np.array(g) / np.mean(g), rel=1e-9)


def test_sine_table_is_the_sine_profile():
    """The table of the sine shape (upstroke half the revolution) gives the frequency of
    ``speed_variation`` within the interpolation error of 720 points."""
    from rodpump.energy.speed import profile_shape

    k = 0.25
    a = GridSupply(kind="vf", speed_variation=k).to_nt(1.1)
    b = GridSupply(kind="vf", speed_profile=profile_shape("sine", k, n=720)).to_nt(1.1)
    for x in np.linspace(0, 7, 57):
        assert vf_frequency(x, b) == pytest.approx(vf_frequency(x, a), rel=2e-5)


def test_speed_profile_in_the_kernel(seed_result):
    """A faster upstroke (square shape) in the kernel: the upstroke takes less than half
    the cycle, the SPM stays that of the grid frequency, the energy balance closes."""
    from rodpump.energy.speed import profile_shape

    p = seed_result.params
    q = replace(p, supply=replace(p.supply, kind="vf",
                                  speed_profile=profile_shape("square", 0.2, -1)))
    r = simulate(q)
    assert r.converged and abs(r.energy_balance.relative_residual) < 1e-6
    c = r.last_cycle
    t = c["t_s"]
    k = int(np.argmax(c["polished_rod_position_m"]))
    assert (t[k] - t[0]) < 0.45 * (t[-1] - t[0])
    assert r.summary.spm == pytest.approx(seed_result.summary.spm, rel=0.01)


@pytest.mark.parametrize("kw, match", [
    (dict(speed_profile=(1.0, 0.8)), "supply.speed_profile needs supply.kind"),
    (dict(kind="vf", speed_profile=(1.0, 0.1)), r"supply.speed_profile\[1\]"),
    (dict(kind="vf", speed_profile=(1.0,)), "supply.speed_profile has 1 values"),
    (dict(kind="vf", speed_variation=0.1, speed_profile=(1.0, 0.8)), "two profiles"),
])
def test_speed_profile_bad_input(kw, match):
    with pytest.raises(ParameterError, match=match):
        GridSupply(**kw)


def test_speed_profile_round_trips_through_a_parameter_file(supply_through_file):
    from rodpump.energy.speed import profile_shape

    g = profile_shape("bottom", 0.3, -1, up_fraction=0.52)
    back = supply_through_file(kind="vf", speed_profile=g)
    assert back.supply.speed_profile == pytest.approx(g, rel=1e-12)
    assert back.supply.kind == "vf"


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.2, 2.0), min_size=2, max_size=40), st.floats(0.0, 6.3))
def test_any_speed_profile_keeps_the_cycle_time(values, phi_b):
    """Any admissible table: the compiled frequency is finite, positive and its 1/f averages
    to 1/f_mean over a revolution (quadrature over each linear piece)."""
    sp = GridSupply(kind="vf", frequency_Hz=50.0, speed_profile=values).to_nt(phi_b)
    n = len(values)
    phi = phi_b + np.linspace(0.0, 2 * math.pi, n * 200 + 1)
    f = np.array([vf_frequency(x, sp) for x in phi])
    assert np.all(np.isfinite(f)) and np.all(f > 0)
    assert np.trapezoid(1.0 / f, phi) / (2 * math.pi) == pytest.approx(1 / 50.0, rel=2e-4)
