"""``--units field`` on the energy commands: console, CSV column names and values, figure
axes.

Independent reference: the definitions of the units (1 ft-lb = 0.3048 m x 4.4482216152605 N
exactly, 1 rpm = 2 pi / 60 rad/s, 1 hp = 745.69987158227 W, 1 bbl = 0.158987294928 m3,
1 in = 0.0254 m, 1 in-lb = 0.0254 x 4.4482216152605 N m, 1 kWh = 3.6e6 J); the SI run of the
same command is the other side of each comparison.
"""

from __future__ import annotations

import csv
import math
import subprocess
import sys

import numpy as np
import pytest

FT_LB = 0.3048 * 4.4482216152605
IN_LB = 0.0254 * 4.4482216152605
RPM = 2 * math.pi / 60.0
HP = 745.69987158227


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "rodpump.cli", "energy", *args],
                          capture_output=True, text=True, timeout=600)


def _read(path):
    rows = list(csv.reader(open(path)))
    return {k: np.array([float(r[i]) for r in rows[1:]]) for i, k in enumerate(rows[0])}


def test_flux_map_in_field_units(tmp_path):
    a = _cli("flux-map", "--out", str(tmp_path / "si"), "--quiet", "--torques", "6",
             "--speeds", "3")
    b = _cli("flux-map", "--out", str(tmp_path / "fu"), "--quiet", "--torques", "6",
             "--speeds", "3", "--units", "field", "--plot")
    assert a.returncode == 0 and b.returncode == 0, a.stderr + b.stderr
    assert " Nm" in a.stdout and "ft-lb" in b.stdout and "rpm" in b.stdout
    si, fu = _read(tmp_path / "si" / "flux_map.csv"), _read(tmp_path / "fu" / "flux_map.csv")
    assert "torque_ft_lb" in fu and "speed_rpm" in fu and "torque_Nm" not in fu
    assert fu["torque_ft_lb"] * FT_LB == pytest.approx(si["torque_Nm"], rel=1e-8)
    assert fu["speed_rpm"] * RPM == pytest.approx(si["speed_rad_s"], rel=1e-8)
    assert fu["psi_opt_Vs"] == pytest.approx(si["psi_opt_Vs"], rel=1e-8)   # V s both ways
    assert (tmp_path / "fu" / "flux_map.png").stat().st_size > 1000
    # the largest torque may be given in field units: 1.5 x rated either way
    c = _cli("flux-map", "--out", str(tmp_path / "mt"), "--quiet", "--torques", "6",
             "--speeds", "3", "--max-torque", "100 ft-lb")
    assert c.returncode == 0, c.stderr
    mt = _read(tmp_path / "mt" / "flux_map.csv")
    assert mt["torque_Nm"].max() == pytest.approx(100 * FT_LB, rel=1e-8)


def test_energy_tables_and_figures_in_field_units():
    """The tables of optimize-flux / counterbalance / speed-profile: every SI column renamed
    and divided by its unit's definition (motor torque ft-lb, speeds rpm, powers hp); the
    counterbalance figure's axes in in / kWh / kin-lb."""
    from types import SimpleNamespace as NS

    from rodpump.energy.cli import _sweep_figure, _table

    cols = {"t_s": np.array([0.0, 1.0]), "torque_Nm": np.array([FT_LB, 2 * FT_LB]),
            "speed_rad_s": np.array([RPM, 3 * RPM]), "p_in_rated_W": np.array([HP, 0.0]),
            "speed_optimal_rad_s": np.array([2 * RPM, 0.0]),
            "radius_m": np.array([0.0254, 0.0508]), "energy_J": np.array([3.6e6, 7.2e6]),
            "peak_torque_Nm": np.array([IN_LB, 0.0]), "i_md_rated_A": np.array([5.0, 6.0]),
            "peak_motor_torque_Nm": np.array([FT_LB, 0.0])}
    f = _table(cols, "field")
    assert f["torque_ft_lb"] == pytest.approx([1, 2]) and f["speed_rpm"] == pytest.approx([1, 3])
    assert f["p_in_rated_hp"] == pytest.approx([1, 0]) and f["speed_optimal_rpm"][0] == \
        pytest.approx(2)
    assert f["radius_in"] == pytest.approx([1, 2]) and f["energy_kWh"] == pytest.approx([1, 2])
    assert f["peak_torque_in_lb"][0] == pytest.approx(1) and list(f["i_md_rated_A"]) == [5, 6]
    assert f["t_s"].tolist() == [0.0, 1.0] and f["peak_motor_torque_ft_lb"][0] == pytest.approx(1)
    assert _table(cols, "si") == cols

    def b(R, E):
        return NS(radius_m=R, energy_J=E, energy_up_J=E / 2, energy_down_J=E / 2,
                  peak_torque_Nm=300e3 * IN_LB)

    sweep = [b(40 * 0.0254, 3.6e6), b(44 * 0.0254, 3.5e6), b(48 * 0.0254, 3.7e6)]
    st = NS(sweep=sweep, recommended=sweep[1], current=sweep[0], saving_percent=2.8)
    fig = _sweep_figure(st, "w", "field")
    ax = fig.axes
    assert ax[2].get_xlabel() == "counterweight radius [in]"
    assert ax[0].get_ylabel() == "energy per cycle [kWh]"
    assert ax[2].get_ylabel() == "peak gearbox torque [kin-lb]"
    assert ax[0].lines[0].get_xdata() == pytest.approx([40, 44, 48])
    assert ax[2].lines[0].get_ydata() == pytest.approx([300, 300, 300])
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_advise_options_table_in_field_units(tmp_path):
    """advise's options.csv: bbl/d, kWh/bbl and in-lb columns are the SI run's m3/d, kWh/m3
    and N m over the units' definitions (1 bbl = 0.158987294928 m3), and the console's
    headline matches the table's first row."""
    a = _cli("advise", "--levers", "spm", "--quiet", "--out", str(tmp_path / "si"))
    b = _cli("advise", "--levers", "spm", "--quiet", "--out", str(tmp_path / "fu"),
             "--units", "field")
    assert a.returncode == 0 and b.returncode == 0, a.stderr + b.stderr
    rows = {}
    for u in ("si", "fu"):
        r = list(csv.reader(open(tmp_path / u / "options.csv")))
        rows[u] = [dict(zip(r[0], x, strict=True)) for x in r[1:]]
    assert len(rows["si"]) == len(rows["fu"]) > 1
    bbl = 0.158987294928
    for s, f in zip(rows["si"], rows["fu"], strict=True):
        assert float(f["bbl_per_day"]) * bbl == pytest.approx(float(s["m3_per_day"]), rel=1e-5)
        assert float(f["kwh_per_bbl"]) / bbl == pytest.approx(float(s["kwh_per_m3"]), rel=1e-5)
        assert float(f["peak_gearbox_torque_in_lb"]) * IN_LB == pytest.approx(
            float(s["peak_gearbox_torque_Nm"]), rel=1e-5)
        assert f["spm"] == s["spm"] and f["name"] == s["name"]
    today = rows["fu"][0]
    assert f"{float(today['kwh_per_bbl']):.3f} kWh/bbl" in b.stdout, b.stdout
    assert f"{float(today['bbl_per_day']):.1f} bbl/d" in b.stdout, b.stdout


@pytest.mark.parametrize("cmd", ["optimize-flux", "flux-map", "counterbalance",
                                 "speed-profile", "advise"])
def test_every_energy_command_takes_units(cmd):
    r = _cli(cmd, "--help")
    assert r.returncode == 0 and "--units {si,field}" in r.stdout


def test_emulation_tables_in_field_units():
    """emulate bench's emulation.csv with --units field: speeds rpm, motor torques ft-lb,
    powers hp, the card in in / lb (the units' definitions)."""
    from rodpump.emulation.cli import _speed, _table

    cols = {"t_s": np.array([0.0]), "w_meas_rad_s": np.array([RPM]),
            "tau_drive_meas_Nm": np.array([FT_LB]), "p_drive_W": np.array([HP]),
            "card_true_position_m": np.array([0.0254]),
            "card_true_load_N": np.array([4.4482216152605]), "i_drive_rms_A": np.array([2.0])}
    f = _table(cols, "field")
    assert f["w_meas_rpm"] == pytest.approx([1]) and f["tau_drive_meas_ft_lb"] == \
        pytest.approx([1])
    assert f["p_drive_hp"] == pytest.approx([1]) and f["card_true_position_in"] == \
        pytest.approx([1])
    assert f["card_true_load_lb"] == pytest.approx([1]) and f["i_drive_rms_A"][0] == 2.0
    assert _speed(10 * RPM, "field") == "10 rpm" and _speed(1.5, "si") == "1.5 rad/s"


@pytest.mark.parametrize("cmd", [["emulate", "bench"], ["emulate", "compare"], ["realtime"]])
def test_emulation_commands_take_units(cmd):
    r = subprocess.run([sys.executable, "-m", "rodpump.cli", *cmd, "--help"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "--units {si,field}" in r.stdout
