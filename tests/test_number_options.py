"""Bad input is one clear line naming the parameter, its value and the allowed range.

* every number option of every ``rodpump`` command (walked from the parser, so a new option
  is covered the day it lands) refuses text that is no number of its kind, and a number
  outside its range, in one line with the option, the value and the range, exit 2;
* :func:`rodpump.errors.check_range` / :func:`check_int` refuse a value of the wrong type
  (a string, list, ``None``, complex, bool) naming the allowed range too.
"""

from __future__ import annotations

import contextlib
import io

import numpy as np
import pytest

from rodpump.cli import Number, _Parser, float_in, int_in, leaf_commands, main
from rodpump.errors import ParameterError, check_int, check_range


def _number_options():
    """(command path, option, Number) of every number option of every command."""
    out = []
    for path, p in leaf_commands():
        for a in p._actions:
            assert a.type not in (int, float), (path, a.option_strings)
            if isinstance(a.type, Number):
                out.append((path, max(a.option_strings, key=len), a.type))
    return out


OPTIONS = _number_options()
CASES = [pytest.param(p, o, t, id=f"{' '.join(p)}:{o}") for p, o, t in OPTIONS]


def _run(argv):
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            rc = main(argv)
        except SystemExit as e:  # argparse
            rc = e.code
    return rc, [ln for ln in err.getvalue().splitlines() if ln.strip()]


def test_the_walk_finds_the_number_options():
    found = {(" ".join(p), o) for p, o, _ in OPTIONS}
    assert {("simulate", "--cycles"), ("unit-table", "--points"), ("fleet alarms", "--persist-k"),
            ("dataset generate", "--n"), ("serve", "--port"),
            ("energy optimize-flux", "--T-phi")} <= found
    assert len(OPTIONS) >= 55


@pytest.mark.parametrize("path,opt,t", CASES)
def test_text_that_is_no_number_names_option_value_and_range(path, opt, t):
    rc, err = _run(path + [opt, "abc"])
    assert rc == 2 and len(err) == 1, err
    line = err[0]
    assert f"{opt} = 'abc' is not " in line and "argument " not in line, line
    if t.choices is None:
        assert f"in the allowed range {t.allowed}" in line, line
    else:
        assert "is not one of " + ", ".join(map(str, t.choices)) in line, line


@pytest.mark.parametrize("path,opt,t", [c for c in CASES if c.values[2].choices is None])
def test_a_number_outside_the_range_is_refused_with_the_same_range(path, opt, t):
    bad = [(t.lo - 1) if t.lo is not None else None, (t.hi * 2 + 1) if t.hi is not None else None]
    bad = [b for b in bad if b is not None] + ([] if t.integer else ["nan"])
    if t.integer:
        bad.append(f"{(t.lo if t.lo is not None else 0) + 0.5}")
    for b in bad:
        rc, err = _run(path + [opt, str(b)])
        assert rc == 2 and len(err) == 1, (b, err)
        assert f"{opt} = " in err[0] and f"allowed range {t.allowed}" in err[0], (b, err)
    # the bounds themselves are accepted by the option's type (closed bounds)
    for b in (t.lo, t.hi):
        if b is not None and not (t.lo_open and b == t.lo) and not (t.hi_open and b == t.hi):
            assert t(str(b)) == b


def test_example_lines_exactly():
    assert _run(["simulate", "--out", "x", "--cycles", "abc"]) == (2, [
        "rodpump simulate: error: --cycles = 'abc' is not an integer in the allowed range "
        "[1, 10000] (see rodpump simulate --help)"])
    assert _run(["serve", "--max-sim-time", "0"])[1] == [
        "rodpump serve: error: --max-sim-time = 0 s is outside the allowed range (0, 86400] s "
        "(see rodpump serve --help)"]
    assert _run(["emulate", "bench", "--out", "x", "--bandwidth", "fast"])[1] == [
        "rodpump emulate bench: error: --bandwidth = 'fast' is not a number in the allowed "
        "range [0.1, 100000] Hz or inf (see rodpump emulate bench --help)"]
    assert float_in(0.1, 1e5, "Hz", or_inf=True)("inf") == float("inf")


def test_a_bare_int_or_float_type_is_refused_when_the_parser_is_built():
    ap = _Parser(prog="x")
    for t in (int, float):
        with pytest.raises(TypeError, match="int_in"):
            ap.add_argument("--n", type=t)
    ap.add_argument("--n", type=int_in(0, 5))
    assert ap.parse_args(["--n", "5"]).n == 5


WRONG = ["abc", "0.5", b"1", None, [1.0], (1.0,), {"v": 1}, 1j, 1 + 0j, True, np.True_]


@pytest.mark.parametrize("value", WRONG, ids=repr)
def test_check_range_of_a_wrong_type_names_the_allowed_range(value):
    with pytest.raises(ParameterError) as e:
        check_range("pump.plunger_diameter_m", value, 0.01, 0.2, unit="m")
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(f"pump.plunger_diameter_m = {value!r} is "), msg
    assert "in the allowed range [0.01, 0.2] m" in msg, msg


@pytest.mark.parametrize("value", WRONG + [0.5, float("nan")], ids=repr)
def test_check_int_of_a_wrong_type_names_the_allowed_range(value):
    with pytest.raises(ParameterError) as e:
        check_int("rods.n_elements", value, 3, 500)
    assert str(e.value) == f"rods.n_elements = {value!r} is not an integer in the allowed range " \
                           f"[3, 500]"


def test_unbounded_sides_and_large_integers_in_the_range():
    with pytest.raises(ParameterError, match=r"= None is not a number in the allowed range "
                                             r"\(0, inf\) s$"):
        check_range("t", None, 0, None, unit="s", lo_open=True)
    with pytest.raises(ParameterError, match=r"= 0 is outside the allowed range \[1, inf\)$"):
        check_int("n", 0, 1, None)
    with pytest.raises(ParameterError, match=r"\[0, 9223372036854775807\]$"):
        check_int("seed", -1, 0, 2**63 - 1)
    assert check_int("seed", 2**63 - 1, 0, 2**63 - 1) == 2**63 - 1


def test_library_inputs_of_the_wrong_type_name_the_range():
    from rodpump.emulation.machines import BenchParams
    from rodpump.states import parse_state_spec
    from rodpump.states.measurement import CardSensor

    with pytest.raises(ParameterError, match=r"^state gas_interference severity = 'abc' is not "
                                             r"a number in the allowed range \[0\.05, 0\.8\]"):
        parse_state_spec("gas_interference:abc")
    with pytest.raises(ParameterError, match=r"^n_samples = 'abc' is not an integer in the "
                                             r"allowed range \[16, 100000\]$"):
        CardSensor(n_samples="abc").validate()
    with pytest.raises(ParameterError, match=r"^load_spikes = 2\.5 is not an integer in the "
                                             r"allowed range \[0, 20\]$"):
        CardSensor(load_spikes=2.5).validate()
    with pytest.raises(ParameterError, match=r"^bench\.drive_torque_bandwidth_Hz = None is not a "
                                             r"number in the allowed range \[0\.1, 100000\] Hz"):
        BenchParams(drive_torque_bandwidth_Hz=None)
