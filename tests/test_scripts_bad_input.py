"""The bench/ and scripts/ entry points: bad input is one line naming the option, its value
and the allowed range (exit 2), as for the rodpump commands; never a traceback."""

from __future__ import annotations

import ast
import importlib.util
import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from rodpump.cli import run_script

ROOT = Path(__file__).resolve().parents[1]
ENTRY_POINTS = sorted(p for d in ("bench", "scripts") for p in (ROOT / d).glob("*.py")
                      if not p.name.startswith("_"))


def _module(rel):
    path = ROOT / rel
    sys.path.insert(0, str(path.parent))  # bench/_probe.py, bench/field_realism.py
    try:
        spec = importlib.util.spec_from_file_location(path.stem + "_under_test", path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
    finally:
        sys.path.remove(str(path.parent))
    return mod


def _run(rel, args, monkeypatch, capsys):
    """Exit status and stderr lines of ``python REL ARGS`` (in this process)."""
    mod = _module(rel)
    monkeypatch.setattr(sys, "argv", [str(ROOT / rel), *args])
    try:
        rc = run_script(mod.main)
    except SystemExit as e:  # the parser's one line
        rc = e.code
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return rc, [ln for ln in err.splitlines() if ln.strip()]


def _tiny_ts(path, labels):
    """A .ts file of closed, rectangle-like cards (positions m, loads kN), one per label."""
    t = np.linspace(0, 1, 60, endpoint=False)
    x = 1.5 * (1 - np.cos(2 * np.pi * t))
    lines = ["@problemName tiny", "@data"]
    for k, lab in enumerate(labels):
        F = 50 + 10 * np.tanh(8 * np.sin(2 * np.pi * t)) + 0.3 * k * np.sin(6 * np.pi * t)
        lines.append(",".join(f"{v:.3f}" for v in x) + ":" + ",".join(f"{v:.2f}" for v in F)
                     + ":" + lab)
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("rel", [str(p.relative_to(ROOT)) for p in ENTRY_POINTS])
def test_every_entry_point_states_its_number_ranges(rel):
    """script_parser refuses a bare type=int / type=float: every number option has a range,
    and run_script turns a ParameterError into one line."""
    text = (ROOT / rel).read_text()
    if "add_argument" in text:
        assert "argparse.ArgumentParser(" not in text and "script_parser(" in text, rel
        assert "run_script(main)" in text, rel


@pytest.mark.parametrize("rel, args, line", [
    ("bench/field_realism.py", ["--sim-wells", "-1"],
     "--sim-wells = -1 is outside the allowed range [0, 100000]"),
    ("bench/field_realism.py", ["--quick", "abc"],
     "--quick = 'abc' is not an integer in the allowed range [0, 100000]"),
    ("bench/bench_dataset.py", ["--n", "0"], "--n = 0 is outside the allowed range [1, 10000000]"),
    ("bench/bench_simulator.py", ["--elements", "10", "abc"],
     "--elements = 'abc' is not an integer in the allowed range [2, 10000]"),
    ("bench/bench_realtime.py", ["--minutes", "0"],
     "--minutes = 0 min is outside the allowed range (0, 1440] min"),
    ("bench/field_finetune.py", ["--cv", "1"], "--cv = 1 is outside the allowed range [2, 50]"),
    ("scripts/train_builtin_models.py", ["--min-coverage", "2"],
     "--min-coverage = 2 is outside the allowed range [0, 1]"),
    ("scripts/diagnosis_slow_wells.py", ["--out", "x.parquet", "--per-well", "10"],
     "--per-well = 10 is outside the allowed range [1, 9]"),
])
def test_a_bad_number_is_one_line_with_the_range(rel, args, line, monkeypatch, capsys):
    rc, err = _run(rel, args, monkeypatch, capsys)
    assert rc == 2
    assert len(err) == 1 and line in err[0], err


def test_bad_files_and_folders_are_one_line(tmp_path, monkeypatch, capsys):
    f = tmp_path / "a-file"
    f.write_text("x\n")
    absent = str(tmp_path / "absent")
    cases = [
        ("scripts/make_examples.py", ["--out", str(f)], "--out = .* is an existing file"),
        ("scripts/diagnosis_fast_wells.py", ["--out", str(tmp_path), "--wells", "1"],
         "--out = .* is a folder"),
        ("scripts/diagnosis_fast_wells.py", ["--out", str(tmp_path / "x.parquet"), "--nn0",
                                             "abc"], "--nn0 = 'abc': two ratios"),
        ("scripts/train_pump_card_model.py", ["--data", absent, "--out", str(tmp_path / "m.gz"),
                                              "--report", str(tmp_path / "r.json")],
         "--data = .* does not exist"),
        ("scripts/diagnosis_known_well.py", ["--train-dir", absent, "--steps", "references",
                                             "--cache", str(tmp_path / "c")],
         "--train-dir = .* does not exist"),
        ("bench/bench_fleet.py", ["--stream", absent], "--stream = .*no wells/ folder"),
        ("bench/field_realism.py", ["--cards", str(f), "--sim-wells", "0",
                                    "--out", str(tmp_path / "o")], "--cards = .* holds no cards"),
        ("bench/field_realism.py", ["--cards", str(_tiny_ts(tmp_path / "u.ts", ["NOPE"])),
                                    "--sim-wells", "0", "--out", str(tmp_path / "o")],
         "unknown label.*'NOPE'"),
        ("bench/field_realism.py", ["--cards", str(tmp_path / "u.ts"), "--out", str(f)],
         "--out = .* is an existing file"),
        ("bench/field_realism.py", ["--remeasure", "--sim-wells", "0"],
         "--remeasure with --sim-wells 0"),
    ]
    for rel, args, pattern in cases:
        rc, err = _run(rel, args, monkeypatch, capsys)
        assert rc == 2 and len(err) == 1 and re.search(pattern, err[0]), (rel, args, err)


def test_field_realism_sim_wells_0_scores_the_model_only(tmp_path, monkeypatch, capsys):
    cards = _tiny_ts(tmp_path / "c.ts", ["REGULAR_WORK", "GAS_EFFECTIVE", "ROD_BROKEN"])
    out = tmp_path / "o"
    rc, _ = _run("bench/field_realism.py", ["--cards", str(cards), "--sim-wells", "0",
                                           "--no-figures", "--out", str(out)],
                 monkeypatch, capsys)
    assert rc == 0
    rep = json.loads((out / "realism.json").read_text())
    assert rep["sim_set"] is None and rep["n_real"] == 3
    assert not any(p.name.startswith("sim-") for p in out.iterdir())  # nothing simulated
    assert 0.0 <= rep["accuracy_nine"] <= 1.0
    # a file whose every card the input checks refuse: all counted wrong, no crash
    one = tmp_path / "one.ts"
    one.write_text("@data\n0,1,2,1:50,60,40,50:REGULAR_WORK\n")
    rc, _ = _run("bench/field_realism.py", ["--cards", str(one), "--sim-wells", "0",
                                           "--no-figures", "--out", str(tmp_path / "o1")],
                 monkeypatch, capsys)
    assert rc == 0
    rep = json.loads((tmp_path / "o1" / "realism.json").read_text())
    assert rep["n_refused_nine"] == 1 and rep["accuracy_nine"] == 0.0


@pytest.mark.parametrize("rel", [str(p.relative_to(ROOT)) for p in ENTRY_POINTS]
                         + ["docs/studies/measured_layouts.py"])
def test_the_usage_examples_name_paths_a_user_has(rel):
    """A docstring's example runs for a user: sets they make (``rodpump dataset generate``)
    or /tmp, not the developers' /work/data folders."""
    doc = ast.get_docstring(ast.parse((ROOT / rel).read_text())) or ""
    assert "/work/data" not in doc, rel
