"""Normal-card realism: the rod string against closed forms and hand calculations.

The shape of a normal surface card is set by the rod string: the pick-up slope (the
string's spring constant), the decay of the free vibration the fluid-load step excites
(the damping) and the resonance of the fluid-load harmonics with the first rod mode
(the frequency ratio N / N_0 the population is drawn with).  Each is checked here against
something independent of the simulator.
"""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.signal import find_peaks

from rodpump.config import load_preset
from rodpump.simulator.rod_string import (
    RodStringParams,
    RodTaper,
    discretize,
    natural_frequencies,
    rod_accelerations,
    static_displacements,
    stiffness_matrix,
)
from rodpump.simulator.simulation import simulate
from rodpump.states.population import first_mode_spm, natural_spm, sample_well


def _rep(p, sec, **kw):
    return dc.replace(p, **{sec: dc.replace(getattr(p, sec), **kw)})


def _uniform_string(L=1500.0, D=0.2, beta=0.0, n=60):
    # (viscous damping only: the closed forms below have no dry friction)
    rods = RodStringParams(tapers=(RodTaper(L, 0.0222),), n_elements=n, damping_factor=D,
                           structural_damping_s=beta, plunger_mass_kg=0.0,
                           plunger_friction_N=0.0, stuffing_box_friction_N=0.0)
    return rods, discretize(rods, 0.0)


def test_lumped_string_modes_match_the_fixed_free_rod():
    """omega_k = (2k-1) pi a / (2L) of the continuous rod (top fixed, bottom free): the
    lumped discretisation of Eq. (1.2) has no spurious dispersion in the modes that shape
    the card (60 elements: within 0.2 % up to the third mode)."""
    rods, ra = _uniform_string()
    a, L = rods.average_wave_speed_m_s(), rods.length_m
    w = natural_frequencies(ra, 3)
    exact = np.array([(2 * k - 1) * math.pi * a / (2 * L) for k in (1, 2, 3)])
    np.testing.assert_allclose(w, exact, rtol=2e-3)


def test_free_vibration_decays_as_the_gibbs_damping_closed_form():
    """Released from a static stretch, the string rings in its first mode and decays with
    the damping ratio zeta_1 = c / (2 omega_1) = D / 2 (c = pi a D / (2L),
    omega_1 = pi a / (2L)): the logarithmic decrement of the bottom displacement."""
    D = 0.2
    rods, ra = _uniform_string(D=D)
    n = len(ra.m)
    zero = np.zeros(n)
    u0 = static_displacements(ra._replace(w_b=zero), 0.0, 1e4)

    def f(t, y):
        out = np.empty(n)
        rod_accelerations(y[:n], y[n:], 0.0, 0.0, 0.0, ra.m, ra.K, ra.Cs, zero, ra.c_v,
                          ra.F_c, ra.v_eps, out)
        return np.concatenate([y[n:], out])

    w1 = math.pi * rods.average_wave_speed_m_s() / (2 * rods.length_m)
    T1 = 2 * math.pi / w1
    sol = solve_ivp(f, (0, 5 * T1), np.concatenate([u0, zero]), max_step=T1 / 300,
                    rtol=1e-8, atol=1e-10)
    ub = sol.y[n - 1]
    pk, _ = find_peaks(ub)
    assert len(pk) >= 4
    zeta = -np.polyfit(sol.t[pk], np.log(ub[pk]), 1)[0] / w1
    assert zeta == pytest.approx(D / 2, rel=0.03)
    # and the period is the first mode's 4 L / a
    assert np.median(np.diff(sol.t[pk])) == pytest.approx(T1, rel=0.01)


@pytest.mark.parametrize("beta", [3e-3, 1e-2])
def test_free_vibration_decays_as_the_kelvin_voigt_closed_form(beta):
    """Strain-rate (Kelvin-Voigt) damping C_j = beta K_j, no viscous damping: the continuous
    rod's modes decay with zeta_k = omega_k beta / 2, so the first mode (omega_1 = pi a /
    (2L)) rings with zeta_1 = pi a beta / (4 L), and a rigid motion of the string (the
    pumping stroke's mid-stroke speed) meets no damping force at all, unlike Gibbs'
    viscous term.  Logarithmic decrement of the bottom displacement released in the first
    mode shape (second solver: SciPy's RK45 on the same element equations)."""
    from scipy.linalg import eigh

    rods, ra = _uniform_string(D=0.0, beta=beta)
    n = len(ra.m)
    zero = np.zeros(n)
    _, shapes = eigh(stiffness_matrix(ra), np.diag(ra.m))
    u0 = 0.01 * shapes[:, 0] / np.abs(shapes[:, 0]).max()

    def f(t, y):
        out = np.empty(n)
        rod_accelerations(y[:n], y[n:], 0.0, 0.0, 0.0, ra.m, ra.K, ra.Cs, zero, ra.c_v,
                          ra.F_c, ra.v_eps, out)
        return np.concatenate([y[n:], out])

    w1 = math.pi * rods.average_wave_speed_m_s() / (2 * rods.length_m)
    T1 = 2 * math.pi / w1
    sol = solve_ivp(f, (0, 5 * T1), np.concatenate([u0, zero]), max_step=T1 / 300,
                    rtol=1e-8, atol=1e-10)
    ub = sol.y[n - 1]
    pk, _ = find_peaks(ub)
    assert len(pk) >= 4
    zeta = -np.polyfit(sol.t[pk], np.log(np.abs(ub[pk])), 1)[0] / w1
    assert zeta == pytest.approx(w1 * beta / 2, rel=0.05)
    # a rigid motion: polished rod and every node moving at 1 m/s, no strain rate, no
    # damping force (a viscous c_v would decelerate every node by c_v / m)
    out = np.empty(n)
    _, power = rod_accelerations(zero, np.ones(n), 0.0, 1.0, 0.0, ra.m, ra.K, ra.Cs, zero,
                                 ra.c_v, ra.F_c, ra.v_eps, out)
    np.testing.assert_allclose(out, 0.0, atol=1e-9)
    assert power == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("ratio", [0.1, 0.25, 0.3])
def test_bottom_force_harmonic_reaches_the_top_as_one_over_cos(ratio):
    """Undamped continuous rod, top fixed, harmonic force F_b at the bottom: the top force
    is F_b / cos(omega L / a).  For the n-th harmonic of the pumping speed
    omega L / a = n (pi/2) N / N_0, so at N / N_0 ~ 0.2-0.33 the 3rd-5th harmonics of the
    square fluid-load wave are amplified several times (the peaked "diamond" cards of a
    resonating string; the population keeps N / N_0 <= 0.30).  Lumped string solved in
    the frequency domain against the closed form."""
    rods, ra = _uniform_string(D=0.0)
    a, L = rods.average_wave_speed_m_s(), rods.length_m
    n = len(ra.m)
    Kmat = stiffness_matrix(ra)
    for harmonic in (1, 3, 5):
        om = harmonic * ratio * math.pi * a / (2 * L)   # n * 2 pi N/60 with N = ratio N_0
        rhs = np.zeros(n)
        rhs[-1] = -1.0  # unit downward force on the bottom node
        u = np.linalg.solve(Kmat - om * om * np.diag(ra.m), rhs)
        T_top = -ra.K[0] * u[0]
        exact = 1.0 / math.cos(om * L / a)
        assert T_top == pytest.approx(exact, rel=0.03, abs=0.02), (harmonic, ratio)


def _fibreglass_well():
    for i in range(40):
        p = sample_well(7, i)
        if "fibreglass" in p.description:
            return p
    raise AssertionError("no fibreglass well in 40 draws")


@pytest.mark.parametrize("which", ["seed-default", "fibreglass"])
def test_low_spm_card_picks_up_with_the_rod_spring_constant(which):
    """Quasi-static limit: at N / N_0 ~ 0.02 the surface card's pick-up line rises with
    the string's spring constant k_r = 1 / sum(L_i / (E_i A_i)) (hand calculation from
    the tapers), as on the static card of the textbooks; for a steel string and for a
    population fibreglass-steel string with sinker bars (E ~ 50 GPa: k_r ~ 3x softer)."""
    if which == "seed-default":
        p = load_preset("seed-default")
        N0 = natural_spm(p.wellbore.pump_depth_m)
    else:
        # (without the rod-tubing friction of a deviated well and with seed-default's
        # damping 0.1: friction and the viscous force add their own load to the pick-up
        # line, 5 % at D = 0.4; the check is of the string's spring constant)
        p = _rep(_rep(_fibreglass_well(), "rods", coulomb_friction_N=0.0, damping_factor=0.1),
                 "pump", free_gas_fraction=0.0)   # (and no free gas, whose compression adds
        #                                           travel to the pick-up)
        assert 48e9 <= p.rods.tapers[0].youngs_modulus_Pa <= 55e9
        N0 = first_mode_spm(p.rods.tapers, p.fluid.density_kgm3)
    c0 = simulate(p).last_cycle
    f = 0.02 * N0 * (c0["t_s"][-1] - c0["t_s"][0]) / 60.0   # slow-down for N/N0 = 0.02
    q = _rep(p, "transmission", gear_ratio=p.transmission.gear_ratio / f)
    kr = 1.0 / sum(t.length_m / (t.youngs_modulus_Pa * t.area_m2) for t in p.rods.tapers)
    c = simulate(q).last_cycle
    x, F, t = c["polished_rod_position_m"], c["polished_rod_load_N"], c["t_s"]
    assert 60 / (t[-1] - t[0]) / N0 < 0.03
    x = x - x.min()
    ib, it = int(np.argmin(x)), int(np.argmax(x))
    idx = np.arange(ib, it) if it > ib else np.r_[ib:len(x), 0:it]
    xu, Fu = x[idx], F[idx]
    lo, hi = Fu.min(), Fu.max()
    k = int(np.argmax(Fu > lo + 0.8 * (hi - lo)))
    sel = np.arange(k)
    sel = sel[Fu[sel] > lo + 0.2 * (hi - lo)]
    slope = np.polyfit(xu[sel], Fu[sel], 1)[0]
    # fibreglass: 6 % (pop-7-6 of the 05:00 population, 0.875 in fibreglass on a 1.5 in pump
    # at 1819 m, gives 0.947 k_r: its plunger moves 2-3 cm during the pick-up; compressing
    # the liquid of its chamber (spaced 0.3 S high) accounts for 1.7 %, the rest is NOT
    # explained yet -- open finding in docs/states.md)
    assert slope == pytest.approx(kr, rel=0.03 if which == "seed-default" else 0.06)


def _upper_minus_lower(x, F):
    """(upstroke load at 85 % of the stroke - downstroke load at 15 %) / load range [-]:
    about 1 for a rectangle or parallelogram with flat upper and lower lines, near 0 for
    a diamond whose load peaks at mid-upstroke and is back to the lower line's level at
    the top of the stroke."""
    x = x - x.min()
    S, lo = x.max(), F.min()
    ib, it = int(np.argmin(x)), int(np.argmax(x))
    n = len(x)
    up = (np.arange(n) - ib) % n <= (it - ib) % n
    ou, od = np.argsort(x[up]), np.argsort(x[~up])
    u = np.interp(0.85 * S, x[up][ou], F[up][ou])
    d = np.interp(0.15 * S, x[~up][od], F[~up][od])
    return (u - d) / (F.max() - lo)


def test_population_normal_cards_are_not_resonant_diamonds():
    """On random population wells in the normal state the upper line stays above the
    lower line across the stroke (measured on the simulated card) by at least half the
    fluid load (the pump card's load range).  The previous sampler (N / N_0 up to 0.45)
    gave diamonds with 0.17 and 0.32 of the surface card's load range (seed 1, wells 0 and
    1).  The measure is taken against the fluid load, not the surface card's range: on a
    deep well with a small pump (fluid load a fifth of the rod weight) the range is mostly
    rod dynamics, a lightly damped string rings, and the card is still no diamond."""
    bad = []
    for i in range(8):
        p = sample_well(17, i)
        c = simulate(p).last_cycle
        F = c["polished_rod_load_N"]
        m = _upper_minus_lower(c["polished_rod_position_m"], F) * np.ptp(F) / np.ptp(
            c["plunger_load_N"])
        if m < 0.5:
            bad.append((i, p.description, round(m, 2)))
    assert not bad, bad


def _loop_work(x, F):
    return float(abs(np.sum(0.5 * (F + np.roll(F, -1)) * (np.roll(x, -1) - x))))


def test_deviated_well_friction_work_is_twice_the_friction_over_the_mean_rod_stroke():
    """A deviated well's rod-tubing friction (population: 3-12 % of the rod weight, spread
    along the string) dissipates ``2 F_c`` times the mean stroke of the rod nodes per cycle;
    the rod stroke falls about linearly from the polished rod's ``S`` to the plunger's
    ``S_p``, so the surface-card work minus the pump-card work grows by
    ``F_c (S + S_p)`` (energy balance of the string; within 5 %: measured 0.7 % on
    seed-default at 8 % of the rod weight)."""
    p = load_preset("seed-default")
    W = sum(t.density_kgm3 * t.area_m2 * t.length_m for t in p.rods.tapers) * 9.80665
    F_c = 0.08 * W

    def loss(q):
        c = simulate(q).last_cycle
        x, F = c["polished_rod_position_m"][:-1], c["polished_rod_load_N"][:-1]
        xp, Fp = c["plunger_position_m"][:-1], c["plunger_load_N"][:-1]
        return _loop_work(x, F) - _loop_work(xp, Fp), float(np.ptp(x)), float(np.ptp(xp))

    l0, _, _ = loss(_rep(p, "rods", coulomb_friction_N=0.0))
    l1, S, S_p = loss(_rep(p, "rods", coulomb_friction_N=F_c))
    assert l1 - l0 == pytest.approx(F_c * (S + S_p), rel=0.05)


def test_card_ripple_frequency_is_the_first_rod_mode_over_the_pumping_speed():
    """The load lines of a normal population card ripple at the string's first mode: the
    dominant ripple frequency of :func:`rodpump.states.realism.card_stats`, in cycles per
    pumping cycle, is ``f_1 / N`` with ``f_1`` from the eigenvalues of the lumped string
    (:func:`first_mode_spm`, top fixed, bottom free) within 5 %.  This is what lets the
    ripple frequency of real cards measure the field's speed ratio (the population's
    ``NN0_MEDIAN``)."""
    from rodpump.states.realism import card_stats

    bad = []
    for i in range(4):
        p = sample_well(5, i)
        r = simulate(p)
        c = r.last_cycle
        s = card_stats(c["polished_rod_position_m"], c["polished_rod_load_N"])
        f1 = first_mode_spm(p.rods.tapers, p.fluid.density_kgm3, p.rods.plunger_mass_kg)
        if abs(s["ripple_freq"] / (f1 / r.summary.spm) - 1.0) > 0.05:
            bad.append((i, p.description, s["ripple_freq"], f1 / r.summary.spm))
    assert not bad, bad
