"""Bad input a new user gives by hand, one case per test: each ends in one line naming the
parameter, its value and what is allowed (exit 2), or in an answer that says why a figure
is not given, never in a misleading message or a number read from a misread input."""

from __future__ import annotations

import contextlib
import io
import math
import os
import sys

import pytest

from rodpump.cli import main


def _run(argv, monkeypatch, cwd):
    monkeypatch.setenv("RODPUMP_DEBUG", "1")   # an unexpected exception fails with its traceback
    monkeypatch.chdir(cwd)
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main(argv)
        except SystemExit as e:
            rc = e.code
    lines = [ln for ln in err.getvalue().splitlines() if ln.strip()]
    return rc, out.getvalue(), lines


def _card(path, load_offset_N=50000.0, n=100):
    rows = ["position_m,load_N"] + [
        f"{0.5 - 0.5 * math.cos(2 * math.pi * i / n):.4f},"
        f"{load_offset_N + 10000 * math.sin(2 * math.pi * i / n):.1f}" for i in range(n)]
    path.write_text("\n".join(rows) + "\n")
    return str(path)


@pytest.mark.skipif(not sys.platform.startswith("linux") or not os.path.isdir("/proc/self"),
                    reason="needs Linux /proc (a folder where no file can be created)")
def test_out_folder_where_no_file_can_be_created_is_not_called_busy(tmp_path, monkeypatch):
    rc, _, err = _run(["simulate", "--out", "/proc/rodpump-qa-out", "--quiet"], monkeypatch,
                      tmp_path)
    assert rc == 2 and len(err) == 1, err
    assert "cannot write there" in err[0] and "/proc/rodpump-qa-out" in err[0]
    assert "busy" not in err[0] and "another rodpump run" not in err[0]


@pytest.mark.parametrize("state", ["", " ", "\t"])
def test_blank_state_is_refused_not_read_as_normal(state, tmp_path, monkeypatch):
    rc, out, err = _run(["simulate", "--out", str(tmp_path / "o"), "--quiet", "--state", state],
                        monkeypatch, tmp_path)
    assert rc == 2 and len(err) == 1 and "--state = " in err[0] and "names no state" in err[0], err
    assert not (tmp_path / "o").exists()


def test_surface_card_without_any_tension_is_refused(tmp_path, monkeypatch):
    """Polished-rod loads all below 0 (a sign flip, a pump card, a wrong column)."""
    card = _card(tmp_path / "neg.csv", load_offset_N=-50000.0)
    rc, _, err = _run(["analyze", card, "--spm", "6", "--out", str(tmp_path / "a")],
                      monkeypatch, tmp_path)
    assert rc == 2 and len(err) == 1, err
    assert "peak load = -40000 N" in err[0] and "(0, 2e6] N" in err[0]


def test_fluid_level_without_damping_match_is_not_silently_ignored(tmp_path, monkeypatch):
    card = _card(tmp_path / "c.csv")
    rc, _, err = _run(["analyze", card, "--spm", "6", "--fluid-level", "3000 ft",
                       "--out", str(tmp_path / "a")], monkeypatch, tmp_path)
    assert rc == 2 and len(err) == 1, err
    assert "--fluid-level = '3000 ft'" in err[0] and "--damping match" in err[0]


def test_counterweight_factor_words_never_print_nan_or_a_negative_counterweight():
    from rodpump.analysis.cli import counterweight_words

    assert counterweight_words(1.39, 1.333) == (
        "counterweight x1.390 for equal peaks, x1.333 for minimum RMS")
    w = counterweight_words(float("nan"), -0.079)
    assert "nan" not in w and "no counterweight factor in [0, 4] for equal peaks" in w
    assert "no factor for minimum RMS (the card asks for x-0.079, below 0)" in w


@pytest.mark.parametrize("argv", [
    ["dataset", "generate", "--n", "1", "--out", "{tmp}/d", "--states", ","],
    ["dataset", "generate", "--n", "1", "--out", "{tmp}/d", "--states", " "],
    ["energy", "advise", "--out", "{tmp}/e", "--levers", ","],
])
def test_a_list_option_that_names_nothing_is_refused_not_read_as_all(argv, tmp_path,
                                                                      monkeypatch):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    rc, _, err = _run(argv, monkeypatch, tmp_path)
    opt = argv[-2]
    assert rc == 2 and len(err) == 1 and f"{opt} = " in err[0] and "names no" in err[0], err


def test_serve_names_its_own_option_for_a_bad_fleet_store(tmp_path, monkeypatch):
    pytest.importorskip("sqlalchemy")
    rc, _, err = _run(["serve", "--port", "0", "--fleet-db", str(tmp_path)], monkeypatch,
                      tmp_path)
    assert rc == 2 and len(err) == 1 and err[0].startswith("rodpump: error: --fleet-db = "), err


def test_fleet_store_option_before_or_after_the_command(tmp_path, monkeypatch):
    pytest.importorskip("sqlalchemy")
    db = str(tmp_path / "f.sqlite")
    rc, out, err = _run(["fleet", "--db", db, "add-well", "W-1"], monkeypatch, tmp_path)
    assert rc == 0 and db in out, err
    assert not (tmp_path / "fleet.sqlite").exists()        # not the default store
    rc, out, _ = _run(["fleet", "alarms", "--db", db], monkeypatch, tmp_path)
    assert rc == 0
    # the command's own --db wins over the group's
    rc, _, err = _run(["fleet", "--db", str(tmp_path / "other.sqlite"), "alarms", "--db", db],
                      monkeypatch, tmp_path)
    assert rc == 0 and not (tmp_path / "other.sqlite").exists(), err


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_a_non_finite_set_point_names_the_allowed_range(value, tmp_path, monkeypatch):
    rc, _, err = _run(["fleet", "alarms", f"--fillage-set-point={value}"], monkeypatch, tmp_path)
    assert rc == 2 and err == [f"rodpump fleet alarms: error: --fillage-set-point = {value} is "
                               "not a finite number in the allowed range [0, 1] (see rodpump "
                               "fleet alarms --help)"], err


@pytest.mark.parametrize("cmd", [["alarms"], ["trend", "W-1"], ["analyze"],
                                 ["report", "--out", "r.html"]])
def test_fleet_reading_commands_refuse_a_store_that_is_not_there(cmd, tmp_path, monkeypatch):
    """A typo in --db must not answer '0 alarms' from a new, empty store."""
    pytest.importorskip("sqlalchemy")
    db = tmp_path / "typo.sqlite"
    rc, _, err = _run(["fleet", *cmd, "--db", str(db)], monkeypatch, tmp_path)
    assert rc == 2 and len(err) == 1 and "does not exist" in err[0] and "--db" in err[0], err
    assert not db.exists()


@pytest.mark.skipif(not sys.platform.startswith("linux") or not os.path.isdir("/proc/self"),
                    reason="needs Linux /proc (a folder where no file can be created)")
def test_fleet_store_where_no_file_can_be_created_is_one_line_not_a_hang(tmp_path, monkeypatch):
    pytest.importorskip("sqlalchemy")
    import signal

    def stop(signum, frame):
        raise TimeoutError("fleet add-well still waiting after 30 s")

    old = signal.signal(signal.SIGALRM, stop)
    signal.alarm(30)
    try:
        rc, _, err = _run(["fleet", "add-well", "W-1", "--db", "/proc/rodpump-qa.sqlite"],
                          monkeypatch, tmp_path)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    assert rc == 2 and len(err) == 1 and "cannot write there" in err[0], err


def test_fleet_blank_well_name_and_an_ingest_that_stores_nothing(tmp_path, monkeypatch):
    pytest.importorskip("sqlalchemy")
    db = str(tmp_path / "f.sqlite")
    rc, _, err = _run(["fleet", "add-well", "  ", "--db", db], monkeypatch, tmp_path)
    assert rc == 2 and len(err) == 1 and "well = '  '" in err[0], err
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    rc, out, err = _run(["fleet", "ingest", str(empty), "--db", db, "--quiet"], monkeypatch,
                        tmp_path)
    assert rc == 2 and "refused" in out and len(err) == 1 and "nothing stored" in err[0], err
    card = _card(tmp_path / "c.csv")
    for well in (" ", "", "a\nb"):
        rc, _, err = _run(["fleet", "ingest", card, "--db", db, "--quiet", "--well", well],
                          monkeypatch, tmp_path)
        assert rc == 2 and len(err) == 1 and f"well = {well!r}" in err[0], (well, err)


@pytest.mark.parametrize("opt, value", [("--position-unit", "ft"), ("--load-unit", "kN")])
def test_analyze_unit_options_on_a_dyn_card_are_refused_not_ignored(opt, value, tmp_path,
                                                                    monkeypatch):
    from pathlib import Path

    dyn = Path(__file__).resolve().parents[1] / "examples" / "well.dyn"
    rc, _, err = _run(["analyze", str(dyn), "--out", str(tmp_path / "a"), opt, value],
                      monkeypatch, tmp_path)
    assert rc == 2 and len(err) == 1 and f"{opt} = '{value}'" in err[0] and ".DYN" in err[0], err


def test_analyze_blank_unit_option_is_refused(tmp_path, monkeypatch):
    card = _card(tmp_path / "c.csv")
    rc, _, err = _run(["analyze", card, "--spm", "6", "--load-unit", "", "--out",
                       str(tmp_path / "a")], monkeypatch, tmp_path)
    assert rc == 2 and len(err) == 1 and "--load-unit = ''" in err[0], err


@pytest.mark.parametrize("out", ["{tmp}", "{tmp}/afile/m.json", "/proc/rodpump-qa/m.json"])
def test_diagnose_train_refuses_an_unwritable_out_before_training(out, tmp_path, monkeypatch):
    """The output file is checked before the (long) training, not when it is written."""
    if out.startswith("/proc") and not os.path.isdir("/proc/self"):
        pytest.skip("needs Linux /proc")
    (tmp_path / "afile").write_text("x")
    out = out.replace("{tmp}", str(tmp_path))
    # --data does not exist: an --out refusal proves the order of the checks
    rc, _, err = _run(["diagnose", "train", "--data", str(tmp_path / "no-set"), "--out", out],
                      monkeypatch, tmp_path)
    assert rc == 2 and len(err) == 1 and err[0].startswith(f"rodpump: error: --out = {out!r}"), err


def test_merge_states_message_reads_right():
    from rodpump.diagnosis.cli import _with_flags
    from rodpump.diagnosis.training import merge_map
    from rodpump.errors import ParameterError

    with pytest.raises(ParameterError) as e:
        merge_map("nope")
    msg = str(_with_flags(e.value))
    assert msg.startswith("--merge-states = 'nope'") and "--out" not in msg, msg
    assert "`rodpump states`" in msg, msg


@pytest.mark.parametrize("argv, names", [([], "simulate, presets"), (["fleet"], "add-well"),
                                         (["energy"], "optimize-flux")])
def test_a_missing_command_is_named_by_its_choices(argv, names, tmp_path, monkeypatch):
    rc, _, err = _run(argv, monkeypatch, tmp_path)
    assert rc == 2 and len(err) == 1 and "a command is required: one of " in err[0], err
    assert names in err[0] and "_cmd" not in err[0] and "required: cmd" not in err[0], err


@pytest.mark.parametrize("argv, line", [
    (["nope"], "rodpump: error: 'nope' is not a command: one of simulate, presets, "),
    (["fleet", "status"], "rodpump fleet: error: 'status' is not a command: one of add-well, "),
])
def test_an_unknown_command_is_named_not_the_internal_dest(argv, line, tmp_path, monkeypatch):
    """It said ``argument fleet_cmd: invalid choice: 'status'`` (argparse's dest)."""
    rc, _, err = _run(argv, monkeypatch, tmp_path)
    assert rc == 2 and len(err) == 1 and err[0].startswith(line), err
    assert "_cmd" not in err[0] and "argument cmd" not in err[0], err


def test_an_unknown_option_is_named_by_its_command(tmp_path, monkeypatch):
    """It said ``rodpump: error: unrecognized arguments: --bogus 3 (see rodpump --help)``."""
    rc, _, err = _run(["simulate", "--out", "o", "--bogus", "3"], monkeypatch, tmp_path)
    assert rc == 2 and err == ["rodpump simulate: error: unrecognized arguments: --bogus 3 "
                               "(see rodpump simulate --help)"], err
    rc, _, err = _run(["fleet", "--db", "f.sqlite", "trend", "W", "--well", "W"], monkeypatch,
                      tmp_path)
    assert rc == 2 and err[0].startswith("rodpump fleet trend: error: unrecognized arguments: "
                                         "--well W (see rodpump fleet trend --help)"), err


def test_counterbalance_sweep_of_repeated_radii_is_refused(tmp_path, monkeypatch):
    rc, _, err = _run(["energy", "counterbalance", "--out", str(tmp_path / "e"), "--quiet",
                       "--radii", "1,1,1"], monkeypatch, tmp_path)
    assert rc == 2 and len(err) == 1 and "--radii = '1,1,1'" in err[0] and "different" in err[0]


def test_fleet_score_refuses_a_truth_of_other_wells_or_a_malformed_one(tmp_path, monkeypatch):
    """Scoring a store against the truth of another fleet is not '0 of 1 detected'."""
    pytest.importorskip("sqlalchemy")
    import json

    db = str(tmp_path / "f.sqlite")
    assert _run(["fleet", "add-well", "W-1", "--db", db], monkeypatch, tmp_path)[0] == 0
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"days": 1, "wells": {"W-9": {"onset": None}}}))
    rc, _, err = _run(["fleet", "score", "--db", db, "--truth", str(other)], monkeypatch,
                      tmp_path)
    assert rc == 2 and len(err) == 1 and "none of its 1 wells (W-9)" in err[0], err
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"days": 1, "wells": {"W-1": 5}}))
    rc, _, err = _run(["fleet", "score", "--db", db, "--truth", str(bad)], monkeypatch, tmp_path)
    assert rc == 2 and len(err) == 1 and "'W-1' has no 'onset'" in err[0], err
    # named by its option; a bad onset or day count, a file that is no JSON: one line each
    # (a bad onset was an internal error; the rest said "truth: ..." or only "Expecting
    # value: line 1 column 1 (char 0)")
    assert err[0].startswith(f"rodpump: error: --truth = '{bad}': well 'W-1'"), err
    for text, line in ((json.dumps({"days": 1, "wells": {"W-1": {"onset": "soon"}}}),
                        "well 'W-1' has the onset 'soon', not an ISO date-time or null"),
                       (json.dumps({"days": "x", "wells": {"W-1": {"onset": None}}}),
                        "'days' = 'x' is not a number of days"),
                       ("W-1,normal\n", "not a JSON file (Expecting value")):
        bad.write_text(text)
        rc, _, err = _run(["fleet", "score", "--db", db, "--truth", str(bad)], monkeypatch,
                          tmp_path)
        assert rc == 2 and len(err) == 1 and f"--truth = '{bad}': " in err[0], err
        assert line in err[0], err
    ok = tmp_path / "ok.json"
    ok.write_text(json.dumps({"days": 1, "wells": {"W-1": {"onset": None}}}))
    rc, out, err = _run(["fleet", "score", "--db", db, "--truth", str(ok)], monkeypatch, tmp_path)
    assert rc == 0 and "false alarms 0" in out, err


def test_a_truncated_dataset_shard_is_one_line_not_a_pyarrow_traceback(tmp_path, monkeypatch):
    d = tmp_path / "set"
    rc, _, err = _run(["dataset", "generate", "--n", "1", "--out", str(d), "--workers", "1",
                       "--quiet"], monkeypatch, tmp_path)
    assert rc == 0, err
    (shard,) = sorted((d / "shards").glob("*.parquet"))
    shard.write_bytes(shard.read_bytes()[: shard.stat().st_size // 2])
    for argv in (["dataset", "info", str(d)],
                 ["diagnose", "evaluate", "--data", str(d), "--model", "builtin:card"]):
        rc, _, err = _run(argv, monkeypatch, tmp_path)
        assert rc == 2 and len(err) == 1 and "a shard is unreadable" in err[0], (argv, err)


def test_an_error_that_echoes_a_line_break_stays_on_one_line(tmp_path, monkeypatch):
    rc, _, err = _run(["unit-table", "--set", "pump.plunger\ndiameter_m=1"], monkeypatch,
                      tmp_path)
    assert rc == 2 and len(err) == 1 and "pump.plunger\\ndiameter_m" in err[0], err


def test_a_decimal_comma_is_named_in_the_unit_error():
    from rodpump.errors import ParameterError
    from rodpump.units import parse_quantity

    with pytest.raises(ParameterError) as e:
        parse_quantity("1,75 in", "pump.plunger_diameter_m", "m")
    assert "write the decimal with a point, e.g. '1.75 in'" in str(e.value)
    with pytest.raises(ParameterError) as e:
        parse_quantity("1.75 furlong", "pump.plunger_diameter_m", "m")
    assert "decimal" not in str(e.value)


@pytest.mark.parametrize("blank", ['""', '"   "'])
def test_a_blank_well_name_in_a_parameter_file_is_refused(blank, tmp_path, monkeypatch):
    from importlib import resources

    text = (resources.files("rodpump") / "presets" / "seed-default.toml").read_text()
    lines = [f"name = {blank}" if ln.startswith("name =") else ln for ln in text.splitlines()]
    f = tmp_path / "blank.toml"
    f.write_text("\n".join(lines) + "\n")
    rc, out, err = _run(["unit-table", "--params", str(f)], monkeypatch, tmp_path)
    assert rc == 2 and len(err) == 1 and "name = " in err[0] and "blank" in err[0], err
    assert "# :" not in out
    rc, _, err = _run(["unit-table", "--set", "name="], monkeypatch, tmp_path)
    assert rc == 2 and len(err) == 1 and "name = ''" in err[0], err


def test_analyze_refuses_an_empty_preset_like_simulate(tmp_path, monkeypatch):
    card = _card(tmp_path / "c.csv")
    for cmd in (["analyze", card, "--spm", "6", "--out", str(tmp_path / "a")],
                ["simulate", "--out", str(tmp_path / "s"), "--quiet"]):
        rc, _, err = _run(cmd + ["--preset", ""], monkeypatch, tmp_path)
        assert rc == 2 and len(err) == 1, (cmd, err)
        assert "preset = '' is not a built-in preset" in err[0], err
    assert not (tmp_path / "a").exists() and not (tmp_path / "s").exists()


@pytest.mark.parametrize("argv, line", [
    (["energy", "counterbalance", "--out", "o", "--gearbox-rating", "abc"],
     "--gearbox-rating = 'abc' is not a number or a '<number> <unit>' string in the allowed "
     "range [1, 1e+07] Nm"),
    (["energy", "advise", "--out", "o", "--gearbox-rating", "-36 kNm"],
     "--gearbox-rating = -36000 Nm is outside the allowed range [1, 1e+07] Nm"),
    (["fleet", "--db", "f.sqlite", "add-well", "W1", "--gearbox-rating", "abc"],
     "--gearbox-rating = 'abc' is not a number or a '<number> <unit>' string in the allowed "
     "range (0, 1e+07] Nm"),
    (["energy", "counterbalance", "--out", "o", "--cbe", "0 lb"],
     "--cbe = 0 N is outside the allowed range (0, 1e+07] N"),
    (["energy", "flux-map", "--out", "o", "--max-torque", "3 furlong"],
     "--max-torque = '3 furlong': unknown unit 'furlong'"),
])
def test_a_quantity_option_names_its_allowed_range(argv, line, tmp_path, monkeypatch):
    """A quantity option ('456 kin-lb' or a number in SI) is refused at parsing, in one line
    with the range (it was "is not a number or a '<number> <unit>' string" alone, or the
    library's name gearbox_rating_Nm for a value out of range)."""
    rc, _, err = _run(argv, monkeypatch, tmp_path)
    assert rc == 2 and len(err) == 1 and line in err[0], err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("opt, value, line", [
    ("--fluid-level", "abc", "--fluid-level = 'abc' is not a number or a '<number> <unit>' "
                             "string in the allowed range [0, 1140] m (pump depth)"),
    ("--pull-rod-diameter", "abc", "--pull-rod-diameter = 'abc' is not a number or a "
                                   "'<number> <unit>' string in the allowed range 0 or "
                                   "[0.005, 0.06] m"),
    ("--pull-rod-diameter", "3 in", "--pull-rod-diameter = '3 in' is outside the allowed "
                                    "range 0 or [0.005, 0.06] m"),
])
def test_analyze_quantity_options_name_their_range(opt, value, line, tmp_path, monkeypatch):
    argv = ["analyze", _card(tmp_path / "c.csv"), "--spm", "8", "--out", "o", opt, value]
    if opt == "--fluid-level":
        argv += ["--damping", "match"]
    rc, _, err = _run(argv, monkeypatch, tmp_path)
    assert rc == 2 and len(err) == 1 and line in err[0], err


def test_energy_advise_names_an_unknown_lever_by_its_option(tmp_path, monkeypatch):
    """It said ``levers: 'nope' is not one of ...`` (the library's name) after starting."""
    rc, _, err = _run(["energy", "advise", "--levers", "spm,nope", "--out", "o"], monkeypatch,
                      tmp_path)
    assert rc == 2 and err == ["rodpump: error: --levers = 'spm,nope': 'nope' is not one of "
                               "spm, pump-off, stroke, counterweight, drive, flux, "
                               "speed-profile"], err


@pytest.mark.parametrize("assignment, line", [
    ("pump.plunger_diameter_m=abc", "pump.plunger_diameter_m = 'abc' is not a number or a "
                                    "'<number> <unit>' string in the allowed range [0.02, "
                                    "0.15] m"),
    ("wellbore.pump_depth_m=12 bananas", "wellbore.pump_depth_m = '12 bananas': unknown unit "
                                         "'bananas'"),
])
def test_a_set_value_that_is_no_number_names_the_allowed_range(assignment, line, tmp_path,
                                                               monkeypatch):
    """``--set KEY=abc`` said only "is not a number or a '<number> <unit>' string"; the range
    is the one the parameter's own check states (an unknown unit keeps its list of units)."""
    rc, _, err = _run(["simulate", "--set", assignment, "--out", "o"], monkeypatch, tmp_path)
    assert rc == 2 and len(err) == 1 and err[0].startswith(f"rodpump: error: {line}"), err
    assert not (tmp_path / "o").exists()
    (tmp_path / "w.toml").write_text('[pump]\nplunger_diameter_m = "abc"\n')
    rc, _, err = _run(["simulate", "--params", "w.toml", "--out", "o"], monkeypatch, tmp_path)
    assert rc == 2 and "in the allowed range [0.02, 0.15] m" in err[0], err


@pytest.mark.parametrize("argv, line", [
    (["energy", "speed-profile", "--shape", "Sine", "--out", "o"],
     "rodpump energy speed-profile: error: --shape = 'Sine' is not one of sine, square, "
     "bottom, reversals (see rodpump energy speed-profile --help)"),
    (["simulate", "--units", "imperial", "--out", "o"],
     "rodpump simulate: error: --units = 'imperial' is not one of si, field (see rodpump "
     "simulate --help)"),
])
def test_a_bad_choice_is_worded_as_the_other_refusals(argv, line, tmp_path, monkeypatch):
    """It was argparse's ``argument --shape: invalid choice: 'Sine' (choose from 'sine', ...)``."""
    rc, _, err = _run(argv, monkeypatch, tmp_path)
    assert rc == 2 and err == [line], err


def test_predict_refuses_unusable_output_paths_before_diagnosing(tmp_path, monkeypatch):
    """A folder as --summary, a file as --plot: one line before any input is read (they
    were refused after the diagnosis, as "cannot write there (Is a directory)")."""
    (tmp_path / "folder").mkdir()
    (tmp_path / "a-file").write_text("mine\n")
    card = _card(tmp_path / "c.csv")
    for opt, path, line in (("--summary", "folder", "--summary = 'folder' is a folder; give a "
                                                    "file name"),
                            ("--plot", "a-file", "--plot = 'a-file' is an existing file, not "
                                                 "a folder")):
        rc, out, err = _run(["diagnose", "predict", card, opt, path], monkeypatch, tmp_path)
        assert rc == 2 and len(err) == 1 and line in err[0], err
        assert out == ""  # nothing diagnosed first
    assert (tmp_path / "a-file").read_text() == "mine\n"


def test_a_set_folder_that_does_not_exist_is_named_so(tmp_path, monkeypatch):
    rc, _, err = _run(["dataset", "info", "nowhere"], monkeypatch, tmp_path)
    assert rc == 2 and err == ["rodpump: error: DIR = 'nowhere' does not exist (a generated "
                               "set: a folder written by `rodpump dataset generate`)"], err
    rc, _, err = _run(["diagnose", "evaluate", "--data", "nowhere", "--out", "o"], monkeypatch,
                      tmp_path)
    assert rc == 2 and err[0].startswith("rodpump: error: --data = 'nowhere' does not exist"), err


@pytest.mark.parametrize("opt, line", [
    ("--sample-rate", "--sample-rate = 'abc' is not a number or a '<number> <unit>' string in "
                      "the allowed range [0.01, 100000] Hz"),
    ("--stroke", "--stroke = 'abc' is not a number or a '<number> <unit>' string in the "
                 "allowed range [0.05, 15] m (e.g. '86 in', '3.5 m')"),
])
def test_predict_quantity_options_name_their_range(opt, line, tmp_path, monkeypatch):
    rc, _, err = _run(["diagnose", "predict", _card(tmp_path / "c.csv"), opt, "abc"],
                      monkeypatch, tmp_path)
    assert rc == 2 and err == [f"rodpump: error: {line}"], err
