"""`rodpump analyze`: runs on any simulation's output, reads CSV and .DYN, one clear line
on malformed input."""

import json
import subprocess
import sys

import numpy as np
import pytest

from rodpump.analysis import read_card
from rodpump.errors import ParameterError
from rodpump.units import parse_quantity


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "rodpump.cli", "analyze", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, timeout=600)


def _refused(capsys, *args):
    """``rodpump analyze ARGS`` through the command line's own function in this process (a
    refusal needs no interpreter of its own; the runs above are processes): exit code and
    stderr."""
    from rodpump.cli import main

    try:
        rc = main(["analyze", *map(str, args)])
    except SystemExit as e:
        rc = e.code
    return rc, capsys.readouterr().err


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory, seed_result):
    from rodpump.io import write_result

    d = tmp_path_factory.mktemp("run")
    write_result(seed_result, d)
    return d


def test_analyze_simulation_output(run_dir, tmp_path, seed_result):
    out = tmp_path / "an"
    r = _cli(run_dir / "card.csv", "--params", run_dir / "params.toml", "--out", out, "--plot",
             "--diagnose")
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["diagnosis"]["applied_to"] == "pump card"
    assert s["diagnosis"]["surface_card"]["applied_to"] == "surface card"
    assert 0.0 <= s["diagnosis"]["confidence"] <= 1.0
    assert s["diagnosis"]["best_state"] == "normal"      # seed-default runs normally
    for k in ("fillage", "gross_stroke_m", "net_stroke_m", "fluid_level_depth_m", "production_m3_d"):
        assert np.isfinite(s[k]), k
    assert s["gross_stroke_m"] == pytest.approx(seed_result.summary.plunger_stroke_m, rel=0.01)
    pc = np.genfromtxt(out / "pump_card.csv", delimiter=",", names=True)
    assert pc.dtype.names[:2] == ("position_m", "load_N")
    # same convention as the simulator's pump card (position from the static bottom)
    card = np.genfromtxt(run_dir / "card.csv", delimiter=",", names=True)
    assert pc["position_m"].min() == pytest.approx(card["plunger_position_m"].min(), abs=0.01)
    assert pc["load_N"].max() == pytest.approx(card["plunger_load_N"].max(), rel=0.03)
    for f in ("pump_card.png", "goodman.png", "torque.png"):
        assert (out / f).stat().st_size > 1000
    r2 = _cli(run_dir / "card.csv", "--params", run_dir / "params.toml", "--out", tmp_path / "fd",
              "--method", "fd")
    assert r2.returncode == 0, r2.stderr
    s2 = json.loads((tmp_path / "fd" / "summary.json").read_text())
    assert s2["fillage"] == pytest.approx(s["fillage"], abs=0.01)


def test_field_unit_csv_reversed_order_and_dyn(run_dir, tmp_path):
    card = np.genfromtxt(run_dir / "card.csv", delimiter=",", names=True)
    x, F = card["polished_rod_position_m"][:-1], card["polished_rod_load_N"][:-1]
    s = json.loads((run_dir / "summary.json").read_text())
    inch, lb = parse_quantity("1 in", "", "m"), parse_quantity("1 lb", "", "N")
    # every 10th point, in inches and pounds, stored in reverse time order
    xi, Fi = (x[::10] / inch)[::-1], (F[::10] / lb)[::-1]
    p = tmp_path / "field.csv"
    rows = "\n".join(f"{a:.4f},{b:.2f}" for a, b in zip(xi, Fi, strict=True))
    p.write_text("position [in],load [lb]\n" + rows)
    r = _cli(p, "--params", run_dir / "params.toml", "--out", tmp_path / "f", "--spm", s["spm"])
    assert r.returncode == 0, r.stderr
    sf = json.loads((tmp_path / "f" / "summary.json").read_text())
    assert sf["reversed_input_flipped"] is True
    ref = json.loads(_cli(run_dir / "card.csv", "--params", run_dir / "params.toml", "--out",
                          tmp_path / "ref").stdout and (tmp_path / "ref" / "summary.json").read_text())
    assert sf["fillage"] == pytest.approx(ref["fillage"], abs=0.02)
    assert sf["gross_stroke_m"] == pytest.approx(ref["gross_stroke_m"], rel=0.01)
    # the same card as a .DYN file (field units, SPM in the header)
    dyn = tmp_path / "well.dyn"
    dyn.write_text(f"WELL = test\nSPM = {s['spm']:.4f}\nSTROKE = {np.ptp(xi):.2f}\n"
                   f"POINTS = {len(xi)}\n# position [in]  load [lb]\n"
                   + "\n".join(f"{a:.4f} {b:.2f}" for a, b in zip(xi[::-1], Fi[::-1], strict=False)))
    c = read_card(dyn)
    assert c.spm == pytest.approx(s["spm"], rel=1e-4)
    assert c.meta["stroke_m"] == pytest.approx(np.ptp(x[::10]), rel=1e-3)
    r = _cli(dyn, "--params", run_dir / "params.toml", "--out", tmp_path / "d")
    assert r.returncode == 0, r.stderr
    sd = json.loads((tmp_path / "d" / "summary.json").read_text())
    assert sd["fillage"] == pytest.approx(sf["fillage"], abs=1e-3)
    assert sd["reversed_input_flipped"] is False


BAD = [
    ("nofile.csv", None, "no such file"),
    ("empty.csv", "", "is empty"),
    # no header: read as position, load (rodpump.measured), then refused for its 2 points
    ("nohdr.csv", "1,2\n3,4\n", "card points = 2"),
    ("cols.csv", "a,b\n1,2\n3,4\n", "cannot find the position and load"),
    ("text.csv", "position_m,load_N\n" + "0.1,abc\n" * 20, "is not a number"),
    ("nan.csv", "position_m,load_N\n" + "".join(f"{i / 20},{'nan' if i == 5 else 1000 + i}\n"
                                                 for i in range(40)), "not a finite number"),
    ("short.csv", "position_m,load_N\n0,1\n1,2\n0.5,3\n", "card points = 3"),
    ("flat.csv", "position_m,load_N\n" + "".join(f"{np.sin(i / 5)},100\n" for i in range(40)),
     "load range"),
    ("unit.csv", "position [furlong],load [N]\n" + "".join(f"{i},{i}\n" for i in range(40)),
     None),
    ("bad.dyn", "SPM = 6\n1 2 3\n", "neither"),
]


@pytest.mark.parametrize("name,text,msg", BAD)
def test_malformed_input_one_clear_line(tmp_path, capsys, run_dir, name, text, msg):
    p = tmp_path / name
    if text is not None:
        p.write_text(text)
    rc, err = _refused(capsys, p, "--params", run_dir / "params.toml", "--out", tmp_path / "o",
                       "--spm", "6")
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rodpump: error:"), err
    assert "Traceback" not in err
    if msg:
        assert msg in lines[0]


def test_bad_options_one_line(tmp_path, capsys, run_dir):
    for extra, msg in ((["--spm", "-3"], "--spm"), (["--damping", "x"], "--damping"),
                       (["--damping", "9"], "--damping"), (["--harmonics", "0"], "--harmonics")):
        rc, err = _refused(capsys, run_dir / "card.csv", "--params", run_dir / "params.toml",
                           "--out", tmp_path / "o", *extra)
        assert rc == 2 and msg in err and len(err.strip().splitlines()) == 1


def test_reader_rejects_wrong_dimension_unit(tmp_path):
    p = tmp_path / "c.csv"
    p.write_text("position_m,load_N\n" + "".join(f"{np.sin(i / 5)},{i}\n" for i in range(40)))
    with pytest.raises(ParameterError, match="--load-unit"):
        read_card(p, load_unit="in")


def test_buckling_warning_length_never_reads_zero():
    """A compressed length that rounds to 0 reads 'less than 1 ft'; finite differences (the
    force at the pump only) print no length and no neutral point."""
    from types import SimpleNamespace

    from rodpump.analysis.cli import buckling_warning

    def bk(length_m, L=1892.2):
        return SimpleNamespace(compressed_length_m=length_m, neutral_point_depth_m=L - length_m,
                               min_bottom_force_N=-4448.2216)   # -1000 lb

    w = buckling_warning(bk(0.1), "field", "gibbs")
    assert w.startswith("less than 1 ft at the bottom of the string goes into effective "
                        "compression (least force at the pump -1000 lb)")
    assert " 0 ft" not in w
    assert buckling_warning(bk(0.2), "si", "gibbs").startswith("less than 1 m at the bottom")
    # 37.5 m = 123.03 ft; neutral point 1854.7 m = 6085 ft
    w = buckling_warning(bk(37.5), "field", "gibbs")
    assert w.startswith("the bottom 123 ft of the string goes into effective compression")
    assert "neutral point 6085 ft" in w
    w = buckling_warning(bk(0.0), "field", "fd")
    assert w.startswith("the bottom of the string goes into effective compression")
    assert "neutral point" not in w and " 0 ft" not in w
