"""CLI as a new user runs it: outputs, presets, unit table, and one-line errors."""

import csv
import json
import subprocess
import sys

import pytest

from rodpump.cli import main

REQUIRED_TS = ["t_s", "crank_angle_rad", "polished_rod_position_m", "polished_rod_load_N",
               "plunger_position_m", "plunger_load_N", "pump_pressure_Pa", "motor_speed_rad_s",
               "motor_torque_Nm", "motor_active_power_W", "motor_reactive_power_var",
               "stator_current_rms_A"]
REQUIRED_SUMMARY = ["stroke_m", "plunger_stroke_m", "pprl_N", "mprl_N", "peak_gearbox_torque_Nm",
                    "energy_per_cycle_J", "volume_per_cycle_m3", "spm", "fillage", "clf"]


def test_simulate_writes_outputs(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", "--out", str(out), "--cycles", "2", "--quiet"]) == 0
    with open(out / "timeseries.csv") as f:
        header = next(csv.reader(f))
        rows = sum(1 for _ in f)
    assert all(c in header for c in REQUIRED_TS)
    assert rows > 100
    with open(out / "card.csv") as f:
        assert next(csv.reader(f)) == ["polished_rod_position_m", "polished_rod_load_N",
                                       "plunger_position_m", "plunger_load_N"]
    s = json.loads((out / "summary.json").read_text())
    for k in REQUIRED_SUMMARY:
        assert isinstance(s[k], float)
    assert s["cycles"] == 2
    assert "seed-default" in capsys.readouterr().out
    assert not list(out.glob(".*.tmp"))  # atomic writes leave no temporaries
    assert not list(tmp_path.glob(".run.*"))  # no temporary folder or lock beside it


def test_presets_lists_each_preset_once(capsys):
    import tomllib
    from pathlib import Path

    import rodpump
    from rodpump.config import preset_names

    assert main(["presets"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    # against the files shipped in the package, read here (not through preset_names)
    files = sorted((Path(rodpump.__file__).parent / "presets").glob("*.toml"))
    assert [ln.split()[0] for ln in lines] == [f.stem for f in files]
    for ln, f in zip(lines, files, strict=True):
        desc = tomllib.loads(f.read_text(encoding="utf-8")).get("description", "")
        assert ln.split(None, 1)[1].strip() == desc.strip()
    assert sorted(preset_names()) == [f.stem for f in files]


def test_unit_table_csv(tmp_path):
    f = tmp_path / "t.csv"
    assert main(["unit-table", "--points", "73", "--out", str(f)]) == 0
    rows = list(csv.reader(open(f)))
    assert len(rows) == 74
    assert "torque_factor" in ",".join(rows[0])


def test_units_in_params_file(tmp_path):
    from rodpump.config import resolve_params

    f = tmp_path / "w.toml"
    f.write_text('[pump]\nplunger_diameter_m = "1.75 in"\n[wellbore]\nwellhead_pressure_Pa = "150 psi"\n')
    p = resolve_params(None, str(f), ['rods.tapers.0.length_m="2100 ft"', "rods.tapers.1.length_m=500"])
    assert p.pump.plunger_diameter_m == pytest.approx(0.04445)
    assert p.wellbore.wellhead_pressure_Pa == pytest.approx(150 * 6894.757, rel=1e-6)
    assert p.rods.tapers[0].length_m == pytest.approx(640.08)


BAD = [
    (["--set", "rods.tapers.0.length_m=-640"], "rods.tapers[0].length_m"),
    (["--set", "geometry.pitman_length_m=0.5"], "pitman_length_m"),
    (["--set", "rods.tapers.1.length_m=300"], "pump_depth_m"),
    (["--set", "simulation.dt_s=0.008"], "simulation.dt_s"),
    (["--set", "pump.plunger_diameter_m=3 ft"], "pump.plunger_diameter_m"),
    (["--set", "pump.plunger_diameter_m=3 kg"], "pump.plunger_diameter_m"),
    (["--set", "fluid.density_kgm3=-1"], "fluid.density_kgm3"),
    (["--set", "pump.nonsense=1"], "pump.nonsense"),
    (["--preset", "no-such-well"], "no-such-well"),
    (["--cycles", "0"], "--cycles"),
]


@pytest.mark.parametrize("args, name", BAD)
def test_bad_input_gives_one_clear_line(tmp_path, args, name):
    r = subprocess.run([sys.executable, "-m", "rodpump.cli", "simulate", "--out",
                        str(tmp_path / "o"), "--quiet", *args], capture_output=True, text=True)
    assert r.returncode == 2
    err = r.stderr.strip().splitlines()
    assert len(err) == 1, r.stderr
    # a number option outside its range is refused by the parser, which names the command
    assert err[0].startswith(("rodpump: error:", "rodpump simulate: error:"))
    assert name in err[0]
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "o" / "summary.json").exists()


def test_field_units_summary(tmp_path, capsys):
    assert main(["simulate", "--out", str(tmp_path), "--cycles", "2", "--quiet",
                 "--units", "field"]) == 0
    out = capsys.readouterr().out
    s = json.loads((tmp_path / "summary.json").read_text())
    assert f"PPRL {s['pprl_N'] / 4.4482216152605:.0f} lb" in out
    assert f"stroke {s['stroke_m'] / 0.0254:.1f} in" in out
    assert "bbl/d" in out


def test_stalled_motor_is_a_clear_simulation_error(tmp_path):
    r = subprocess.run([sys.executable, "-m", "rodpump.cli", "simulate", "--out", str(tmp_path),
                        "--quiet", "--set", "masses.counterweight_mass_kg=20000"],
                       capture_output=True, text=True)
    assert r.returncode == 3
    assert r.stderr.strip().startswith("rodpump: simulation failed:")
    assert "stalled" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.parametrize("preset", ["seed-default", "shallow-light", "deep-tapered"])
def test_params_toml_round_trip(tmp_path, preset):
    """The run's params.toml reads back to exactly the same parameter set."""
    from rodpump.config import load_preset, params_to_toml, resolve_params

    p = load_preset(preset)
    f = tmp_path / "params.toml"
    f.write_text(params_to_toml(p))
    # merged over a *different* preset, the file still defines everything
    other = "deep-tapered" if preset != "deep-tapered" else "seed-default"
    q = resolve_params(other, str(f), None)
    assert q == p


def test_simulate_writes_params_file(tmp_path):
    assert main(["simulate", "--out", str(tmp_path), "--cycles", "1", "--quiet",
                 "--set", "pump.plunger_diameter_m=1.5 in"]) == 0
    import tomllib

    d = tomllib.loads((tmp_path / "params.toml").read_text())
    assert d["pump"]["plunger_diameter_m"] == pytest.approx(0.0381)
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["converged"] is False  # one cycle cannot show a periodic state


def test_default_run_to_steady_state(tmp_path):
    """The README's main job: seed-default until periodic, convergence history in the summary."""
    assert main(["simulate", "--out", str(tmp_path), "--quiet", "--plot"]) == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["converged"] is True
    assert len(s["convergence"]) == s["cycles"] >= 3
    assert s["convergence"][-1]["card_change"] < 2e-3
    for f in ("card.png", "power.png", "torque.png", "speed.png", "kinematics.png"):
        assert (tmp_path / f).stat().st_size > 10_000


def test_unit_table_field_units(capsys):
    from rodpump.config import load_preset

    assert main(["unit-table", "--preset", "deep-tapered", "--units", "field", "--points", "13"]) == 0
    out = capsys.readouterr().out
    stroke_in = load_preset("deep-tapered").geometry.stroke_m / 0.0254
    assert f"stroke {stroke_in:.4f} in" in out
    assert len(out.strip().splitlines()) == 3 + 13   # header, convention, column names
