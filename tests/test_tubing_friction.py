"""Laminar friction of the liquid column a rising plunger lifts (viscous oil).

``pump.tubing_friction_coefficient`` is the closed form of annular Poiseuille-Couette flow
(tubing still, rods moving with the plunger): the column's force beyond the rods' Couette
drag.  It is checked here against a finite-difference solution of the annular Stokes
equation (rod shear plus the pressure on the plunger face) and the flow's dissipation, and
its effect on the pump card against the hand value ``A_pl R v_pl``.
"""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np
import pytest
from scipy.linalg import solve_banded

from rodpump.config import load_preset
from rodpump.simulator.pump import SUCTION, tubing_downstroke_friction_N_s_m, tubing_friction_coefficient
from rodpump.simulator.rod_string import RodTaper
from rodpump.simulator.simulation import simulate


def _annulus(r_in, r_out, v_in, dpdz_over_mu, n=4001):
    """Axial Stokes flow (1/r) d/dr (r du/dr) = -G/mu in r_in < r < r_out, u(r_in) = v_in,
    u(r_out) = 0, by second-order finite differences: (flow rate [m^3/s], r, u)."""
    r = np.linspace(r_in, r_out, n)
    h = r[1] - r[0]
    ab = np.zeros((3, n))  # tridiagonal: super-, main and sub-diagonal
    b = np.full(n, -dpdz_over_mu)
    rp, rm, ri = r[1:-1] + h / 2, r[1:-1] - h / 2, r[1:-1]
    ab[0, 2:] = rp / (ri * h * h)
    ab[1, 1:-1] = -(rp + rm) / (ri * h * h)
    ab[2, :-2] = rm / (ri * h * h)
    ab[1, 0] = ab[1, -1] = 1.0
    b[0], b[-1] = v_in, 0.0
    u = solve_banded((1, 1), ab, b)
    return float(np.trapezoid(2 * math.pi * r * u, r)), r, u


def _column_force(d_rod, d_tub, mu, L, v, Q, face):
    """Finite-difference force of the annulus flow on rods + plunger, against the rod
    motion [N], and the flow's dissipation [W]: rods at v, flux Q, pressure on ``face``."""
    ri, ro = d_rod / 2, d_tub / 2
    q_c, _, _ = _annulus(ri, ro, v, 0.0)            # rods dragging, no pressure gradient
    q_1 = _annulus(ri, ro, 0.0, 1.0)[0] / mu        # per unit dP/dz, still rods
    G = (Q - q_c) / q_1                             # -dP/dz that passes Q
    _, r, u = _annulus(ri, ro, v, G / mu)
    du = np.gradient(u, r)
    shear = -2 * math.pi * ri * mu * (-3 * u[0] + 4 * u[1] - u[2]) / (2 * (r[1] - r[0])) * L
    diss = float(np.trapezoid(mu * du**2 * 2 * math.pi * r, r)) * L
    F = shear + face * G * L                       # along the motion's opposite for v > 0
    return F, diss


@pytest.mark.parametrize("d_rod, d_tub, d_pl", [(0.01905, 0.062, 0.0445), (0.0254, 0.0759, 0.0572),
                                                (0.0222, 0.062, 0.0270)])
def test_tubing_friction_matches_a_finite_difference_annulus(d_rod, d_tub, d_pl):
    """Upstroke: the plunger pushes Q = (A_pl - A_r) v up a 1000 m annulus whose rods move at
    v; the rods' shear plus the pressure on the plunger face A_pl - A_r (finite-difference
    Stokes solution) equals the Couette drag plus A_pl R v (0.2 %), and the power it takes
    equals the flow's dissipation (energy balance, 0.5 %)."""
    mu, L, v = 0.4, 1000.0, 0.5
    A_pl, A_r = math.pi * d_pl**2 / 4, math.pi * d_rod**2 / 4
    R = tubing_friction_coefficient((RodTaper(L, d_rod),), d_tub, mu, A_pl)
    couette = 2 * math.pi * mu * L * v / math.log(d_tub / d_rod)
    F, diss = _column_force(d_rod, d_tub, mu, L, v, (A_pl - A_r) * v, A_pl - A_r)
    assert couette + A_pl * R * v == pytest.approx(F, rel=2e-3)
    assert F * v == pytest.approx(diss, rel=5e-3)
    assert R >= 0.0


def test_downstroke_column_friction_matches_a_finite_difference_annulus():
    """Downstroke, travelling valve open: rods falling at w push A_r w up the annulus; the
    force against the fall (their shear plus the pressure on the rod end A_r, finite
    differences) is the Couette drag plus tubing_downstroke_friction_N_s_m w (0.2 %)."""
    mu, L, w, d_rod, d_tub = 0.3, 800.0, 0.7, 0.0222, 0.062
    A_r = math.pi * d_rod**2 / 4
    C = tubing_downstroke_friction_N_s_m((RodTaper(L, d_rod),), d_tub, mu)
    couette = 2 * math.pi * mu * L * w / math.log(d_tub / d_rod)
    F, diss = _column_force(d_rod, d_tub, mu, L, -w, A_r * w, -A_r)
    assert couette + C * w == pytest.approx(-F, rel=2e-3)
    assert -F * w == pytest.approx(diss, rel=5e-3)


def test_viscous_column_raises_the_upstroke_pump_load_by_A_R_v():
    """seed-default with a 0.3 Pa s oil: while the standing valve is open on the upstroke,
    the plunger load exceeds A_pl (P_d,static - P) by A_pl R v_pl, and the mid-upstroke plunger
    load rises over that of a 0.005 Pa s oil by about A_pl (R_2 - R_1) v_pl (hand value,
    15 %: the chamber pressure and the speeds differ a little between the runs)."""
    p0 = load_preset("seed-default")

    def run(mu):
        p = dc.replace(p0, fluid=dc.replace(p0.fluid, viscosity_Pas=mu))
        c = simulate(p).last_cycle
        R = tubing_friction_coefficient(p.rods.tapers, p.wellbore.tubing_inner_diameter_m, mu,
                                        p.pump.plunger_area_m2)
        return p, c, R

    p1, c1, R1 = run(0.005)
    p2, c2, R2 = run(0.3)
    A = p2.pump.plunger_area_m2
    s = (c2["valve_mode"] == SUCTION) & (c2["plunger_velocity_m_s"] > 0)
    static = (p2.discharge_pressure_Pa
              - p2.fluid.density_kgm3 * 9.80665 * c2["tubing_level_depth_m"][s])
    extra = c2["plunger_load_N"][s] - A * (static - c2["pump_pressure_Pa"][s])
    np.testing.assert_allclose(extra, A * R2 * c2["plunger_velocity_m_s"][s], rtol=1e-6,
                               atol=1.0)

    def mid_up(c):
        x, v = c["plunger_position_m"], c["plunger_velocity_m_s"]
        k = (v > 0) & (np.abs(x - 0.5 * (x.min() + x.max())) < 0.1 * np.ptp(x))
        return float(np.median(c["plunger_load_N"][k])), float(np.median(v[k]))

    F1, v1 = mid_up(c1)
    F2, v2 = mid_up(c2)
    assert R2 > 20 * R1
    assert F2 - F1 == pytest.approx(A * (R2 * v2 - R1 * v1), rel=0.15)


def test_heavy_oil_drawn_viscosities_let_the_rods_fall():
    """The population's heavy-oil draw stops where the rods could not fall at the unit's
    speed: the downstroke viscous drag at the peak polished-rod speed (rods' Couette drag,
    the column they displace, the plunger's shear) against the buoyant rod weight, median
    over 40 population wells, is under 0.75 at the drawn maximum and above 1 at 1 Pa s."""
    from rodpump.states.population import sample_well
    from rodpump.states.registry import HEAVY_OIL_DRAWN, well_figures

    def ratio(mu):
        out = []
        for i in range(40):
            p = sample_well(5, i)
            f = well_figures(p)
            Dt = p.wellbore.tubing_inner_diameter_m
            v = math.pi * f.stroke_m * f.spm / 60.0
            C = sum(2 * math.pi * mu * t.length_m / math.log(Dt / t.diameter_m)
                    for t in p.rods.tapers)
            C += tubing_downstroke_friction_N_s_m(p.rods.tapers, Dt, mu)
            pu = p.pump
            C += math.pi * pu.plunger_diameter_m * pu.plunger_length_m * mu / pu.plunger_clearance_m
            out.append(C * v / f.rod_weight_N)
        return float(np.median(out))

    assert HEAVY_OIL_DRAWN[0] >= 0.05
    assert ratio(HEAVY_OIL_DRAWN[1]) < 0.75
    assert ratio(1.0) > 1.0
