"""Every command in the README and in docs/*.md runs as written.

The commands are taken from the ```bash blocks (continuation lines joined, comments
removed).  Quick checks (always): no placeholders (``DIR``, ``[--plot]``, ``HOST``...),
every ``rodpump`` command parses with the real argument parser, and every input file it
names exists in the repository or is written by an earlier command of the same document.

The slow test runs every document's commands in a temporary folder holding a copy of
``examples/``, through a ``rodpump`` on ``PATH`` that is this interpreter's
``python -m rodpump``.  A few commands cannot run in a test as written and are run
reduced or not at all, each for the reason given in :data:`NOT_RUN` / :data:`REDUCED`
(they are still parsed above).  A command documented to fail says so in its comment
(``exit 3``).

The commands of a document are split into jobs, one test each (so that parallel workers
share them out): a command that names a file or folder written by an earlier command of
the same document (``--out``, ``--summary``, ``--plot``, ``> file``), shares the state
of :data:`IMPLICIT` with it, or writes a file into a folder it made, runs after it in the
same folder; every other command runs in a folder of its own.  A job that another
document (or the same one) repeats, up to the names of the outputs it writes, runs once,
and its test names every place; a command of :data:`SHARED` runs once per test session
and its output is copied to the other jobs that run the same command.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]

#: commands not run by the test, by a pattern of their text, with the reason
NOT_RUN = {
    r"^python3 -m venv|^\.venv/bin/": "installs the package / runs the whole suite: what CI "
                                       "itself does (.ci/run)",
    r"^rodpump serve": "starts a server that runs until stopped (tests/test_app.py serves)",
    r"^curl |\$\(curl ": "needs a running server (tests/test_app.py calls the same endpoint)",
    r"fleet watch (?!.*--cycles)": "watches a folder until stopped (--cycles N stops it)",
    r"--scheduler tcp://": "needs a Dask cluster",
    r"--peer \d+\.\d+\.\d+\.\d+:\d+": "needs the bench's network peer",
    r"^(PYTHONPATH=\S+ )?(nice -n \d+ )?python3? (scripts|docs/studies)/":
        "rebuilds shipped artefacts or studies (hours; writes tracked files)",
    r"^(PYTHONPATH=\S+ )?python3? docs/examples/": "a gallery script: tests/test_gallery.py "
                                                   "runs every one",
}

#: substitutions that make hour-long commands minutes long (the full command is parsed)
REDUCED = [
    (r"(dataset generate --n )\d{3,}(?= --out (sets/)?train )", r"\g<1>120",
     "a training set of 120 samples (every common state present), not 1000s"),
    (r"(dataset generate --n )\d{3,}(?!\d| --out (sets/)?train )", r"\g<1>24",
     "a set that is only read back or evaluated on: 24 samples, not 1000s"),
    (r"(realtime .*--duration )(\d{2,})", r"\g<1>2", "2 s of real time"),
    (r"(emulate compare .*)$", r"\1 --duration 1", "1 s per case"),
    (r"(diagnose train .*)$", r"\1 --min-coverage 0", "a 6-sample set covers few states"),
    (r"(fleet emulate .*--wells )[1-9]\d+", r"\g<1>6",
     "a fleet of 6 wells (W-0003 among them), not 20: the same commands, a third of the "
     "add-well, ingest and analysis work; tests/test_fleet*.py check what they find"),
    (r"(diagnose train .*--kind cnn.*)$", r"\1 --epochs 2",
     "2 training epochs, not 40, on a 120-sample set: the command runs through; "
     "tests/test_diagnosis_cnn.py checks what a CNN learns"),
]

PLACEHOLDER = re.compile(r"\bDIR\b|\[--|\bHOST\b|\bCARD\b|\bWELL\.toml\b|\bNAME\b|\bFILE\b|"
                         r"some_export_tool|\.\.\.")


def _blocks(path: Path):
    lang, buf, start = None, [], 0
    for i, line in enumerate(path.read_text(encoding="utf-8").split("\n"), 1):
        if line.strip().startswith("```"):
            if lang is None:
                lang, buf, start = line.strip()[3:].strip(), [], i
            else:
                yield lang, start, buf
                lang = None
        elif lang is not None:
            buf.append((i, line))


def _strip_comment(cmd: str) -> tuple[str, str]:
    """The command without its trailing ``# comment``, and the comment."""
    lex = shlex.shlex(cmd, posix=True, punctuation_chars=False)
    lex.whitespace_split = True
    lex.commenters = ""
    quote = None
    for k, ch in enumerate(cmd):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "'\"":
            quote = ch
        elif ch == "#" and (k == 0 or cmd[k - 1].isspace()):
            return cmd[:k].rstrip(), cmd[k + 1:].strip()
    return cmd.rstrip(), ""


def doc_commands(path: Path):
    """``(line, command, comment)`` of the ```bash blocks of ``path``; a compound command
    (``for ...; do`` ... ``done``, ``if`` ... ``fi``) is one command of several lines."""
    for lang, _start, lines in _blocks(path):
        if lang not in ("bash", "sh", "shell"):
            continue
        cur, first, body, depth = "", 0, [], 0
        for i, line in lines:
            text = line.strip()
            if not cur and not body:
                first = i
            cur = f"{cur} {text}" if cur else text
            if cur.endswith("\\"):
                cur = cur[:-1].rstrip()
                continue
            cmd, comment = _strip_comment(cur)
            cur = ""
            if not cmd:
                continue
            depth += bool(re.match(r"(for|while|until|if)\b", cmd))
            depth -= bool(re.search(r"(^|;\s*)(done|fi)$", cmd))
            body.append((cmd, comment))
            if depth <= 0:
                yield first, "\n".join(c for c, _m in body), body[0][1]
                body, depth = [], 0


ALL = [(p, line, cmd, comment) for p in DOCS for line, cmd, comment in doc_commands(p)]
IDS = [f"{p.relative_to(ROOT)}:{line}" for p, line, _c, _m in ALL]


def _not_run(cmd: str) -> str | None:
    for pat, why in NOT_RUN.items():
        if re.search(pat, cmd):
            return why
    return None


def _rodpump_argvs(cmd: str):
    """The argument lists of the ``rodpump`` commands in a shell line (``&&``, ``|``, ``;``,
    ``$(...)``), split by the shell's quoting (a ``;`` or ``|`` inside quotes stays)."""
    lex = shlex.shlex(cmd.replace("\n", " ; "), posix=True, punctuation_chars="|&;()")
    lex.whitespace_split = True
    lex.commenters = ""
    words: list[str] = []
    for tok in [*lex, ";"]:
        if tok and set(tok) <= set("|&;()"):
            if words and (words[0] == "rodpump" or words[0].endswith("/rodpump")):
                yield words[1:]
            words = []
        else:
            words.append(tok)


def test_the_docs_have_commands():
    assert len(ALL) > 40
    assert any("examples/my-well.toml" in c for _p, _l, c, _m in ALL)


@pytest.mark.parametrize("path,line,cmd,comment", ALL, ids=IDS)
def test_command_has_no_placeholders_and_parses(path, line, cmd, comment):
    if not cmd.startswith("curl "):      # a curl line shows the request's shape
        assert not PLACEHOLDER.search(cmd), f"a placeholder in {cmd!r}: write a runnable command"
    from rodpump.cli import build_parser

    for argv in _rodpump_argvs(cmd):
        try:
            build_parser().parse_args(argv)
        except SystemExit as e:
            pytest.fail(f"`rodpump {' '.join(argv)}` does not parse (exit {e.code})")


def _outputs_and_inputs(path: Path):
    """Inputs named by the commands of ``path`` that neither exist in the repository nor
    are written (``--out``) by an earlier command."""
    made, missing = set(), []
    for _line, cmd, _c in doc_commands(path):
        if _not_run(cmd):
            continue
        for argv in _rodpump_argvs(cmd):
            for k, w in enumerate(argv):
                if k and argv[k - 1] in ("--out", "--summary", "--plot"):
                    made.add(w.rstrip("/"))
                    continue
                if w.startswith("-") or "/" not in w and not re.search(r"\.(csv|toml|dyn|"
                                                                      r"gz|xlsx|txt)$", w):
                    continue
                for f in w.split(",") if k and argv[k - 1] == "--models" else [w]:
                    if k and argv[k - 1] in ("--model",) and f.startswith("builtin:"):
                        continue
                    root = f.split("/")[0].rstrip("/")
                    if "*" in f and list(ROOT.glob(f)):
                        continue
                    if (ROOT / f).exists() or any(f == m or f.startswith(m + "/")
                                                  for m in made):
                        continue
                    if root in made:
                        continue
                    missing.append((cmd, f))
    return missing


@pytest.mark.parametrize("path", [p for p in DOCS if any(q == p for q, *_ in ALL)],
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_every_input_exists_or_is_made_earlier(path):
    assert _outputs_and_inputs(path) == []


def _reduce(cmd: str) -> str:
    for pat, rep, _why in REDUCED:
        cmd = re.sub(pat, rep, cmd)
    return cmd


def _workdir(tmp_path: Path) -> tuple[Path, dict]:
    work = tmp_path / "work"
    shutil.copytree(ROOT / "examples", work / "examples")
    bindir = tmp_path / "bin"
    bindir.mkdir()
    exe = bindir / "rodpump"
    exe.write_text(f'#!/bin/sh\nexec {shlex.quote(sys.executable)} -m rodpump "$@"\n')
    exe.chmod(exe.stat().st_mode | stat.S_IEXEC)
    env = dict(os.environ, PATH=f"{bindir}{os.pathsep}{os.environ.get('PATH', '')}",
               MPLBACKEND="Agg")
    src = str(ROOT / "src")
    env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    return work, env


#: state that commands share without naming it, by a pattern of their text
IMPLICIT = {
    r"\brodpump fleet (?!emulate\b)": "the fleet store (--db default: fleet.sqlite in the "
                                      "working folder)",
}

#: commands whose only effect is the folder they write (``--out``) and that read no output of
#: an earlier command: run once per session, copied to every job that runs the same command
SHARED = {
    r"^rodpump dataset generate ": "a training or test set: README.md and docs/diagnosis.md "
                                  "generate the same ones",
}


def _outputs(cmd: str) -> list[str]:
    """Files and folders a command writes: ``--out``, ``--summary`` and ``--plot`` values of
    its ``rodpump`` commands and the targets of shell redirections."""
    out = []
    for argv in _rodpump_argvs(cmd):
        for k in range(1, len(argv)):
            if argv[k - 1] in ("--out", "--summary", "--plot") and not argv[k].startswith("-"):
                out.append(argv[k].rstrip("/"))
    out += [m.group(1).rstrip("/") for m in re.finditer(r"(?<![\d&>])>\s*([^\s;|&<>]+)", cmd)]
    return list(dict.fromkeys(out))


#: ``rodpump`` and its (sub)command names, which are no paths (``diagnose train``)
HEAD = re.compile(r"\brodpump(?: [a-z][\w-]*(?=\s|$)){1,2}")


def _reads(cmd: str, path: str) -> bool:
    """Whether ``cmd`` names ``path`` other than as an output it writes."""
    for o in _outputs(cmd):
        cmd = re.sub(r"(--out|--summary|--plot|>)\s*" + _path_pattern(o) + "/?", " ", cmd)
    return re.search(_path_pattern(path), HEAD.sub(" ", cmd)) is not None


def _path_pattern(path: str) -> str:
    return r"(?<![\w./-])" + re.escape(path) + r"(?![\w.-])"


def _implicit(cmd: str) -> set[str]:
    return {state for pat, state in IMPLICIT.items() if re.search(pat, cmd)}


def doc_jobs(path: Path) -> list[list[tuple[int, str, str]]]:
    """The commands of ``path`` that the test runs, as jobs: lists of ``(line, command,
    comment)`` in document order; a command is in the job of every earlier command whose
    output it reads (names, other than as its own output) or whose :data:`IMPLICIT` state
    it shares."""
    cmds = [c for c in doc_commands(path) if not _not_run(c[1])]
    root = list(range(len(cmds)))

    def find(i):
        while root[i] != i:
            i = root[i]
        return i

    for j, (_l, cmd, _m) in enumerate(cmds):
        for i in range(j):
            earlier = cmds[i][1]
            if (any(_reads(cmd, o) for o in _outputs(earlier))
                    or _implicit(earlier) & _implicit(cmd)):
                root[find(j)] = find(i)
        # a file written into a folder (`unit-table --out out/t.csv`) needs the folder: the
        # first earlier command that wrote into it made it
        for o in _outputs(cmd):
            folder = o.rpartition("/")[0]
            if folder and re.search(r"\.\w+$", o):
                made = [i for i in range(j) if any(e == folder or e.startswith(folder + "/")
                                                   for e in _outputs(cmds[i][1]))]
                if made:
                    root[find(j)] = find(made[0])
    jobs: dict[int, list] = {}
    for i, c in enumerate(cmds):
        jobs.setdefault(find(i), []).append(c)
    return list(jobs.values())


def _want(comment: str) -> int:
    m = re.search(r"\bexit (\d+)\b", comment)
    return int(m.group(1)) if m else 0


def _canonical(cmds: list[str]) -> list[str]:
    """The (reduced) commands of a job with the outputs they write renamed ``OUT0``,
    ``OUT1``... in order of appearance: two jobs that differ only in where they write are
    the same job."""
    names = list(dict.fromkeys(o for c in cmds for o in _outputs(c)))
    def rename(c: str) -> str:
        heads = HEAD.findall(c)      # (sub)command names stay: `diagnose train --data train`
        parts = HEAD.split(c)
        for k, o in sorted(enumerate(names), key=lambda ko: -len(ko[1])):
            parts = [re.sub(_path_pattern(o) + r"(/(?=[\s'\"]|$))?", f"OUT{k}", x) for x in parts]
        return "".join(x + h for x, h in zip(parts, [*heads, ""], strict=True))

    return [rename(_reduce(c)) for c in cmds]


def _all_jobs():
    """``(places, commands)`` of every distinct job of every document: ``commands`` are
    ``(path, line, command, expected exit code)`` of its first place, ``places`` the
    ``doc:line`` of the first command of each place it stands in."""
    seen: dict[tuple, tuple[list, list]] = {}
    for p in DOCS:
        rel = str(p.relative_to(ROOT))
        for job in doc_jobs(p):
            cmds = [(p, line, cmd, _want(comment)) for line, cmd, comment in job]
            key = tuple(zip(_canonical([c for _p, _l, c, _w in cmds]),
                            [w for *_x, w in cmds], strict=True))
            place = f"{rel}:" + "+".join(str(line) for _p, line, _c, _w in cmds)
            seen.setdefault(key, ([], cmds))[0].append(place)
    return list(seen.values())


JOBS = _all_jobs()


def test_every_command_that_is_run_is_in_one_job():
    """Every command of every document that the slow test runs is in exactly one job of its
    document, in document order, and every job is run, at its first place or at the first
    place of the same commands up to output names."""
    for p in DOCS:
        run = [(line, cmd) for line, cmd, _m in doc_commands(p) if not _not_run(cmd)]
        jobs = doc_jobs(p)
        assert sorted((line, cmd) for job in jobs for line, cmd, _m in job) == sorted(run), p
        for job in jobs:
            assert [line for line, _c, _m in job] == sorted(line for line, _c, _m in job)
    places = [pl for pls, _c in JOBS for pl in pls]
    assert len(places) == len(set(places)) == sum(len(doc_jobs(p)) for p in DOCS)


def test_jobs_follow_what_a_command_reads(tmp_path):
    doc = tmp_path / "doc.md"
    doc.write_text("""```bash
rodpump simulate --out out/a --plot
rodpump simulate --out out/ab
rodpump analyze out/a/card.csv --params out/a/params.toml --out out/an
rodpump diagnose predict examples/cards/ --summary s.csv
rodpump diagnose predict examples/card.csv --summary s.csv
python -c 'print(1)' > x.json
cat x.json
rodpump fleet emulate --wells 2 --days 1 --out stream
rodpump fleet add-well W-0001 --params examples/my-well.toml
rodpump fleet alarms
rodpump dataset generate --n 12 --out t --seed 1
rodpump diagnose train --data t --out m.json.gz --source card
rodpump diagnose evaluate --model m.json.gz --data t --out ev
rodpump dataset generate --n 12 --out train --seed 1
rodpump diagnose predict --model builtin:power-all examples/power.csv
rodpump diagnose train --data sets/x --out m2.json.gz --source card
rodpump unit-table --points 7 --out out/t.csv
```
""")
    jobs = [[line for line, _c, _m in job] for job in doc_jobs(doc)]
    # out/ab is not out/a; writing s.csv twice is no dependency; the fleet store is;
    # out/t.csv needs the folder out/ that the first simulate made
    assert jobs == [[2, 4, 18], [3], [5], [6], [7, 8], [9], [10, 11], [12, 13, 14], [15],
                    [16], [17]]
    assert _canonical(["rodpump simulate --out out/a --plot"]) == \
        _canonical(["rodpump simulate --out out/b/ --plot"]) != \
        _canonical(["rodpump simulate --out out/b --preset deep-tapered --plot"])
    assert _canonical(["rodpump dataset generate --out train", "rodpump diagnose train --data "
                       "train --out m"]) == ["rodpump dataset generate --out OUT0",
                                             "rodpump diagnose train --data OUT0 --out OUT1"
                                             " --min-coverage 0"]  # (and reduced)


def _shared_cache(tmp_path_factory) -> Path:
    """A folder shared by the workers of this test session (not by other sessions)."""
    base = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        base = base.parent
    d = base / "doc-commands-shared"
    d.mkdir(exist_ok=True)
    return d


def _run_shared(cmd: str, work: Path, env: dict, cache: Path) -> int:
    """Run a :data:`SHARED` command, or copy its output from the session's earlier run of
    the same command (up to the output's name); its exit code either way."""
    import hashlib

    from filelock import FileLock

    (out,) = _outputs(cmd)
    key = hashlib.sha1(_canonical([cmd])[0].encode()).hexdigest()[:16]
    entry = cache / key
    with FileLock(str(cache / f"{key}.lock")):
        if not (entry / "rc").exists():
            r = subprocess.run(["bash", "-c", _reduce(cmd)], cwd=work, env=env,
                               capture_output=True, text=True, timeout=1800)
            if (work / out).exists():
                shutil.copytree(work / out, entry / "out")
            (entry / "stderr").write_text(r.stderr)
            (entry / "rc").write_text(str(r.returncode))
            return r.returncode
        if (entry / "out").exists():
            shutil.copytree(entry / "out", work / out)
        return int((entry / "rc").read_text())


@pytest.mark.slow
@pytest.mark.parametrize("places,cmds", JOBS, ids=["=".join(pls) for pls, _c in JOBS])
def test_document_commands_run(places, cmds, tmp_path, tmp_path_factory):
    work, env = _workdir(tmp_path)
    earlier: list[str] = []
    for path, line, cmd, want in cmds:
        shared = (any(re.search(pat, cmd) for pat in SHARED) and len(_outputs(cmd)) == 1
                  and not any(_reads(cmd, o) for c in earlier for o in _outputs(c)))
        if shared:
            rc, err = _run_shared(cmd, work, env, _shared_cache(tmp_path_factory)), ""
        else:
            r = subprocess.run(["bash", "-c", _reduce(cmd)], cwd=work, env=env,
                               capture_output=True, text=True, timeout=1800)
            rc, err = r.returncode, r.stderr
        assert rc == want, (f"{path.name}:{line}: `{cmd}` exited {rc} (expected {want}; "
                            f"also run for {', '.join(places[1:]) or 'no other place'})"
                            f"\n{err[-2000:]}")
        earlier.append(cmd)
