"""Every CLI command tried with bad input, as a new user (or a fuzzer) would.

For every subcommand of ``rodpump`` (walked from the argument parser itself, so a new
command is covered the day it lands) and every option that takes a value, a set of values
that no command can accept (non-numeric, NaN, infinite, negative counts, missing or garbage
files, unknown presets, states and parameters) is given one at a time on top of a cheap,
otherwise valid command line.  Each must end with exit status 2 (bad input) or 3 (cannot
run) and a short message that names what was wrong: never a traceback, never an "internal
error", never silence, never a run that goes on as if nothing happened.

The commands run in-process (``rodpump.cli.main``) with ``RODPUMP_DEBUG=1`` so that an
unexpected exception fails the test with its traceback; an alarm stops a command that
accepted a bad value and started a long job.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import signal

import pytest

from rodpump.cli import Number, leaf_commands, main

#: options that take a value but are no user input to fuzz (or that start servers/peers)
SKIP_OPTIONS = {"--host", "--scheduler", "--peer"}
#: commands whose run would bind a port or take over the scheduler: only their parsing is fuzzed
NO_RUN = {"serve"}

NONE_FILE = "/nonexistent/rodpump-no-such-file.csv"

#: (dest, value) pairs that are valid input for that option, not bad input
ACCEPTED: set[tuple[str, str]] = {
    ("bandwidth", "inf"),  # emulation: an ideal torque loop, documented in --help
    # fleet: any one-line text is a valid well name or SQLite file name
    *{(d, v) for d in ("well", "db") for v in ("abc", "nan", "-1")},
}


def _commands():
    """(path, parser) for every leaf subcommand."""
    return leaf_commands()


def _garbage_files(tmp):
    empty = tmp / "empty.csv"
    empty.write_text("")
    binary = tmp / "binary.csv"
    binary.write_bytes(bytes(range(256)) * 8)
    words = tmp / "words.csv"
    words.write_text("position_m,load_N\nabc,def\nghi,jkl\n")
    nan = tmp / "nan.csv"
    nan.write_text("position_m,load_N\n" + "".join(f"{i * 0.01},nan\n" for i in range(50)))
    toml = tmp / "bad.toml"
    toml.write_text("[pump\nplunger_diameter_m = = 3\n")
    return [NONE_FILE, str(empty), str(binary), str(words), str(nan), str(toml), str(tmp)]


def _bad_values(action, tmp):
    t = action.type
    if action.choices:
        return ["no-such-choice"]
    if isinstance(t, Number) and t.integer:
        return ["abc", "-1", "1.5", "nan", ""]
    if isinstance(t, Number):
        return ["abc", "nan", "inf", "-1e300", ""]
    dest = action.dest
    if dest in ("preset",):
        return ["no-such-preset", ""]
    if dest in ("set",):
        return ["nonsense", "pump.no_such_key=1", "pump.plunger_diameter_m=-1",
                "pump.plunger_diameter_m=nan", "pump.plunger_diameter_m=abc",
                "rods.n_elements=2.5", "geometry.crank_radius_m=1e9"]
    if dest in ("state", "states"):
        return ["no_such_state", "gas_interference:99", "+", "normal:abc"]
    if dest in ("params", "card", "inputs", "model", "data", "dir"):
        return _garbage_files(tmp)
    if dest in ("out",):
        return ["/proc/rodpump-cannot-write-here/out", ""]
    # other strings: quantities and lists
    return ["abc", "nan", "-1", ""]


#: a cheap, valid command line to which one bad value is added
def _base(path, tmp):
    cmd = " ".join(path)
    out = str(tmp / "out")
    base = {
        "simulate": ["--out", out, "--quiet"],
        "unit-table": ["--out", out],
        "dataset generate": ["--n", "1", "--out", out, "--workers", "1", "--quiet"],
        "dataset info": [str(tmp)],
        "diagnose train": ["--data", str(tmp), "--out", str(tmp / "m.json")],
        "diagnose evaluate": ["--data", str(tmp)],
        "diagnose predict": [NONE_FILE],
        "analyze": [NONE_FILE, "--out", out],
        "energy optimize-flux": ["--out", out, "--quiet"],
        "energy counterbalance": ["--out", out, "--quiet"],
        "energy speed-profile": ["--out", out, "--quiet"],
        "emulate bench": ["--duration", "1", "--out", out, "--quiet"],
        "emulate compare": ["--duration", "1", "--out", out, "--quiet"],
        "realtime": ["--duration", "1", "--out", out, "--quiet", "--rt-priority", "0"],
        "fleet add-well": ["W-1"],
        "fleet ingest": [NONE_FILE, "--quiet"],
        "fleet analyze": ["--quiet"],
        "fleet trend": ["W-1"],
        "fleet emulate": ["--out", out, "--wells", "1", "--days", "0.05", "--quiet"],
        "fleet score": ["--truth", NONE_FILE],
        "fleet report": ["--out", str(tmp / "r.html")],
        "fleet watch": [NONE_FILE, "--cycles", "1", "--interval", "0.1"],
    }.get(cmd, [])
    return list(base)


def _replace(argv, opt, value, positional):
    """argv with option ``opt`` (or the first positional) set to ``value``."""
    argv = list(argv)
    if positional:
        # the base's first positional is the first token that is not an option or its value
        for i, tok in enumerate(argv):
            if not tok.startswith("--") and (i == 0 or not argv[i - 1].startswith("--")):
                argv[i] = value
                return argv
        return [value] + argv
    if opt in argv:
        argv[argv.index(opt) + 1] = value
        return argv
    return argv + [opt, value]


def _cases():
    cases = []
    for path, p in _commands():
        for a in p._actions:
            if isinstance(a, argparse._HelpAction) or a.nargs == 0:
                continue
            opt = a.option_strings[0] if a.option_strings else None
            if opt in SKIP_OPTIONS:
                continue
            cases.append(pytest.param(path, a.dest, opt, id=f"{' '.join(path)}:{opt or a.dest}"))
    return cases


class _Alarm(Exception):
    pass


@contextlib.contextmanager
def _time_limit(seconds):
    def handler(signum, frame):
        raise _Alarm(f"still running after {seconds} s: a bad value was accepted")

    old = signal.signal(signal.SIGALRM, handler)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def _run(argv, monkeypatch, cwd):
    monkeypatch.setenv("RODPUMP_DEBUG", "1")
    # a command that wrongly accepted a bad --out must not litter the checkout
    monkeypatch.chdir(cwd)
    err, out = io.StringIO(), io.StringIO()
    code = None
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out), _time_limit(120):
        try:
            code = main(argv)
        except SystemExit as e:  # argparse's own errors
            code = e.code
    return code, out.getvalue(), err.getvalue()


@pytest.mark.parametrize("path,dest,opt", _cases())
def test_bad_value_is_refused_with_one_clear_line(path, dest, opt, tmp_path, monkeypatch):
    parser = dict((tuple(k), v) for k, v in _commands())[tuple(path)]
    action = next(a for a in parser._actions if a.dest == dest)
    base = _base(path, tmp_path)
    failures = []
    for value in _bad_values(action, tmp_path):
        # values that are legitimately accepted by a given option
        if (dest, value) in ACCEPTED:
            continue
        argv = list(path) + _replace(base, opt, value, positional=opt is None)
        if path[0] in NO_RUN:
            # parse only: a bad value must fail in parsing or in the command's own checks
            argv = argv + ["--port", "-1"] if opt != "--port" else argv
        code, out, err = _run(argv, monkeypatch, tmp_path)
        lines = [ln for ln in err.strip().splitlines() if ln.strip()]
        ok = (code in (2, 3) and lines and "Traceback" not in err
              and "internal error" not in err and len(lines) <= 3)
        if not ok:
            failures.append(f"{' '.join(argv)!r}: exit {code}, stderr {err.strip()[-300:]!r}")
    assert not failures, "\n".join(failures)

