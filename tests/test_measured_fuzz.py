"""Property-based tests of the measured-file reader: whatever a file holds, reading it (and
turning it into a model input) gives either a result or one ParameterError line, never a
traceback; tables written with any delimiter, header spelling and unit read back to the
values written; headerless tables of physical cards get physically sound unit guesses;
cards with a time column read back the right way up, written upside down or not."""

from __future__ import annotations

import json
import math
import os

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from rodpump.errors import ParameterError
from rodpump.measured import read_measured

# CI runs a longer profile (as tests/test_fuzz.py does with RODPUMP_FUZZ=ci)
SETTINGS = settings(max_examples=400 if os.environ.get("RODPUMP_FUZZ") == "ci" else 100,
                    deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])

CELLS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-10**12, 10**12).map(str),
    st.sampled_from(["", "nan", "NA", "-", "abc", "1,5", "1.234,5", "\"3,2\"", "12:00:01.5",
                     "2024-03-01T12:00:00Z", "2024-13-45 25:61:00", "°", "Position (in)",
                     "Load, lbs", "t_ms", "Power (kW)", "Sample rate: 50 Hz", "SPM: 8",
                     "Stroke: 86 in", "Units: field", "x", "F", "1e309", "0x10", "ünïcödé",
                     "位移", "载荷"]),
    st.text(max_size=8))


def _read_and_prepare(path):
    """What ``predict`` does with a file; returns None on a clean refusal."""
    from rodpump.diagnosis.api import prepare

    try:
        m = read_measured(path)
    except ParameterError as e:
        assert "\n" not in str(e)
        return None
    json.dumps(m.meta, default=str)       # the meta goes into predict's JSON
    try:
        if m.kind == "card":
            X = prepare("card", position_m=m.position_m, load_N=m.load_N)
        else:
            X = prepare("power", t_s=m.t_s, power_W=m.power_W, crank_angle_rad=m.crank_angle_rad)
    except ParameterError as e:
        assert "\n" not in str(e)
        return None
    assert np.all(np.isfinite(X))
    return X


@SETTINGS
@given(raw=st.binary(max_size=400))
def test_random_bytes_never_traceback(tmp_path, raw):
    f = tmp_path / "f.csv"
    f.write_bytes(raw)
    _read_and_prepare(f)


@SETTINGS
@given(rows=st.lists(st.lists(CELLS, min_size=1, max_size=5), min_size=1, max_size=25),
       delim=st.sampled_from([",", ";", "\t", " ", "  "]))
def test_random_tables_never_traceback(tmp_path, rows, delim):
    f = tmp_path / "f.csv"
    f.write_text("\n".join(delim.join(r) for r in rows), encoding="utf-8", errors="replace")
    _read_and_prepare(f)


JSONS = st.recursive(
    st.one_of(st.none(), st.booleans(), st.floats(allow_nan=False, allow_infinity=False),
              st.integers(-10**6, 10**6), st.sampled_from(["x", "12:00:00", "1e3", "in"])),
    lambda ch: st.one_of(st.lists(ch, max_size=20),
                         st.dictionaries(st.sampled_from(["position", "load", "t_s", "power_kW",
                                                          "units", "card", "data", "columns",
                                                          "spm", "x", "F"]), ch, max_size=5)),
    max_leaves=60)


@SETTINGS
@given(obj=JSONS)
def test_random_json_never_traceback(tmp_path, obj):
    f = tmp_path / "f.json"
    f.write_text(json.dumps(obj))
    _read_and_prepare(f)


@st.composite
def cards(draw):
    """A physical card: stroke 0.35-8.5 m (14-335 in), peak load 5-300 kN, 40-300 samples."""
    n = draw(st.integers(40, 300))
    S = draw(st.floats(0.35, 8.5))
    Fmax = draw(st.floats(5e3, 3e5))
    ratio = draw(st.floats(0.1, 0.8))
    ph = np.arange(n) / n
    x = S / 2 * (1 - np.cos(2 * np.pi * ph))
    up = 1 / (1 + np.exp(-(ph - 0.1) / 0.02)) - 1 / (1 + np.exp(-(ph - 0.55) / 0.02))
    F = Fmax * (ratio + (1 - ratio) * up)
    return x, F


POS_UNITS = {"m": 1.0, "in": 0.0254, "ft": 0.3048, "mm": 1e-3, "cm": 1e-2}
LOAD_UNITS = {"N": 1.0, "kN": 1e3, "lb": 4.4482216152605, "klb": 4448.2216152605,
              "kgf": 9.80665, "tf": 9806.65, "daN": 10.0}
POS_NAMES = ["Position ({})", "POS_{}", "Displacement [{}]", "x [{}]", "Polished Rod Position, {}",
             "surface_position_{}"]
LOAD_NAMES = ["Load ({})", "LOAD_{}", "Force [{}]", "F [{}]", "Polished Rod Load, {}", "PRL ({})"]


@SETTINGS
@given(card=cards(), pu=st.sampled_from(sorted(POS_UNITS)), lu=st.sampled_from(sorted(LOAD_UNITS)),
       pn=st.sampled_from(POS_NAMES), ln=st.sampled_from(LOAD_NAMES),
       delim=st.sampled_from([",", ";", "\t"]), dec=st.booleans(), shift=st.integers(0, 299))
def test_any_spelling_and_unit_reads_back(tmp_path, card, pu, lu, pn, ln, delim, dec, shift):
    x, F = card
    x, F = np.roll(x, shift), np.roll(F, shift)
    dec = dec and delim != ","
    hdr = [pn.format(pu), ln.format(lu)]
    fmt = (lambda v: f"{v:.9g}".replace(".", ",")) if dec else (lambda v: f"{v:.9g}")
    body = "\n".join(delim.join((fmt(a / POS_UNITS[pu]), fmt(b / LOAD_UNITS[lu])))
                     for a, b in zip(x, F, strict=True))
    f = tmp_path / "c.csv"
    hdr = [f'"{h}"' if delim in h else h for h in hdr]      # as csv writers quote
    f.write_text(delim.join(hdr) + "\n" + body + "\n")
    m = read_measured(f)
    assert "units_guessed" not in m.meta
    np.testing.assert_allclose(m.position_m, x, rtol=1e-6, atol=1e-7 * x.max())
    np.testing.assert_allclose(m.load_N, F, rtol=1e-6)


@SETTINGS
@given(card=cards(), system=st.sampled_from([("in", "lb"), ("in", "klb"), ("m", "N"),
                                             ("m", "kN")]),
       delim=st.sampled_from([",", ";", "\t", " "]))
def test_headerless_physical_cards_get_sound_guesses(tmp_path, card, system, delim):
    x, F = card
    pu, lu = system
    # a headerless position running exactly from 0 to 1 is read as a fraction of the stroke
    # (the reader's documented choice for normalised cards): a 1.000 m stroke in metres is
    # the one physical card it cannot tell from that
    assume(not (pu == "m" and abs(float(np.ptp(x)) - 1.0) < 1e-3))
    f = tmp_path / "c.txt"
    f.write_text("\n".join(f"{a / POS_UNITS[pu]:.9g}{delim}{b / LOAD_UNITS[lu]:.9g}"
                           for a, b in zip(x, F, strict=True)))
    m = read_measured(f)
    assert m.meta["units_guessed"] == f"{pu}, {lu}"
    np.testing.assert_allclose(m.position_m, x, rtol=1e-6, atol=1e-7 * x.max())
    np.testing.assert_allclose(m.load_N, F, rtol=1e-6)
    assert math.isfinite(float(np.ptp(m.position_m)))


@settings(max_examples=25, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(files=st.lists(st.one_of(
    st.binary(max_size=200),
    st.lists(st.lists(CELLS, min_size=1, max_size=4), min_size=1, max_size=30).map(
        lambda rows: "\n".join(",".join(r) for r in rows).encode("utf-8", "replace")),
    JSONS.map(lambda o: json.dumps(o).encode())), min_size=1, max_size=4),
    as_json=st.booleans())
def test_predict_over_random_files_never_tracebacks(tmp_path_factory, files, as_json):
    """``rodpump diagnose predict`` over a folder of random files: a result or a refusal
    line per file, exit code 0 or 2, no internal error."""
    import contextlib
    import io

    from rodpump.cli import main

    d = tmp_path_factory.mktemp("fz")
    for i, raw in enumerate(files):
        (d / f"f{i}.csv").write_bytes(raw)
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["diagnose", "predict", str(d)] + (["--json"] if as_json else []))
    assert code in (0, 2), err.getvalue()
    assert "internal error" not in err.getvalue() + out.getvalue()
    lines = [ln for ln in out.getvalue().splitlines() if not ln.startswith("  ")]
    # (a lone file that is refused gets its line on stderr, as a single input does)
    assert len(lines) >= len(files) or (len(files) == 1 and code == 2
                                        and len(err.getvalue().strip().splitlines()) == 1)
    if as_json:
        for ln in lines:
            json.loads(ln)


@st.composite
def layouts(draw):
    """A random export layout: delimiter, decimal comma, metadata lines, comment lines, a
    units row or units in the names, an extra text column, a sample-number column, a
    trailing delimiter, CRLF line ends, several strokes."""
    return dict(
        delim=draw(st.sampled_from([",", ";", "\t", "  "])),
        dec=draw(st.booleans()),
        meta=draw(st.lists(st.sampled_from(["Well: A-1", "SPM = 8", "Date: 2024-03-01 10:00",
                                            "Operator: J. Smith", "Comment:"]), max_size=3)),
        comment=draw(st.booleans()),
        units_row=draw(st.booleans()),
        text_col=draw(st.booleans()),
        sample_col=draw(st.booleans()),
        trailing=draw(st.booleans()),
        crlf=draw(st.booleans()),
        cycles=draw(st.sampled_from([1.0, 2.5, 3.2])),
        start=draw(st.floats(0.0, 0.99)))


@SETTINGS
@given(card=cards(), lay=layouts(), pu=st.sampled_from(["in", "m", "ft", "mm"]),
       lu=st.sampled_from(["lb", "kN", "klb", "N", "kgf"]))
def test_random_layouts_read_back(tmp_path, card, lay, pu, lu):
    x1, F1 = card
    n = len(x1)
    k = int(lay["start"] * n)
    m_ = int(lay["cycles"] * n)
    x = np.resize(np.roll(x1, -k), m_)
    F = np.resize(np.roll(F1, -k), m_)
    d = lay["delim"]
    dec = lay["dec"] and d != ","
    fmt = (lambda v: f"{v:.9g}".replace(".", ",")) if dec else (lambda v: f"{v:.9g}")
    names, units = ["Position", "Load"], [pu, lu]
    body_cols = [[fmt(v / POS_UNITS[pu]) for v in x], [fmt(v / LOAD_UNITS[lu]) for v in F]]
    if lay["text_col"]:
        names.insert(0, "Well")
        units.insert(0, "")
        body_cols.insert(0, ["A-1"] * m_)
    if lay["sample_col"]:
        names.insert(0, "Sample")
        units.insert(0, "")
        body_cols.insert(0, [str(i + 1) for i in range(m_)])
    sep = "\t" if d == "  " and lay["units_row"] else d       # names with spaces need tabs
    lines = list(lay["meta"])
    if lay["comment"]:
        lines.insert(0, "# exported by a test")
    if lay["units_row"]:
        lines += [sep.join(names), sep.join(units)]
    else:
        lines.append(sep.join(f"{nm} ({u})" if u else nm for nm, u in zip(names, units,
                                                                          strict=True)))
    tr = sep if lay["trailing"] else ""
    lines += [sep.join(r) + tr for r in zip(*body_cols, strict=True)]
    f = tmp_path / "c.csv"
    f.write_bytes(("\r\n" if lay["crlf"] else "\n").join(lines).encode())
    m = read_measured(f)
    assert "units_guessed" not in m.meta, m.meta
    xr, Fr = m.position_m, m.load_N
    # the record read is the source (one cycle) or one contiguous cycle of it
    i0 = int(np.argmin(np.abs(x - xr[0]) + np.abs(F - Fr[0]) / np.ptp(F)))
    np.testing.assert_allclose(xr, x[i0:i0 + len(xr)], rtol=1e-6, atol=1e-7 * x.max())
    np.testing.assert_allclose(Fr, F[i0:i0 + len(Fr)], rtol=1e-6)
    assert len(xr) >= n - 2


@SETTINGS
@given(lay=layouts(), tu=st.sampled_from(["s", "ms", "min", "iso", "clock", "rate"]),
       wu=st.sampled_from(["W", "kW", "hp"]), regen=st.booleans(),
       dt_s=st.sampled_from([0.01, 0.02, 0.05, 0.1]), n=st.integers(120, 600))
def test_random_power_layouts_read_back(tmp_path, lay, tu, wu, regen, dt_s, n):
    import datetime as dt

    t = np.arange(n) * dt_s
    P = 2e4 * (0.6 + 0.4 * np.sin(2 * np.pi * t / 6.0)) - (2.4e4 if regen else 0.0)
    d = lay["delim"] if lay["delim"] != "  " else "\t"
    dec = lay["dec"] and d != ","
    fmt = (lambda v: f"{v:.10g}".replace(".", ",")) if dec else (lambda v: f"{v:.10g}")
    wf = {"W": 1.0, "kW": 1e3, "hp": 745.69987158227}[wu]
    t0 = dt.datetime(2024, 5, 6, 23, 59, 59)
    lines = list(lay["meta"])
    if tu == "rate":
        lines.append(f"Sample rate: {fmt(1 / dt_s)} Hz")
        names, tcol = ["Sample"], [str(i) for i in range(n)]
    elif tu in ("iso", "clock"):
        form = "%Y-%m-%dT%H:%M:%S.%f" if tu == "iso" else "%H:%M:%S.%f"
        names = ["Timestamp"]
        tcol = [(t0 + dt.timedelta(seconds=float(a))).strftime(form)[:-3] for a in t]
        if dec:
            tcol = [c.replace(".", ",") for c in tcol]
    else:
        names = [f"Time ({tu})"]
        tcol = [fmt(a / {"s": 1.0, "ms": 1e-3, "min": 60.0}[tu]) for a in t]
    names.append(f"Power ({wu})")
    cols = [tcol, [fmt(p / wf) for p in P]]
    if lay["text_col"]:
        names.insert(0, "Well")
        cols.insert(0, ["A-1"] * n)
    lines.append(d.join(names))
    tr = d if lay["trailing"] else ""
    lines += [d.join(r) + tr for r in zip(*cols, strict=True)]
    f = tmp_path / "p.csv"
    f.write_bytes(("\r\n" if lay["crlf"] else "\n").join(lines).encode())
    m = read_measured(f)
    assert m.kind == "power" and "units_guessed" not in m.meta, m.meta
    np.testing.assert_allclose(m.t_s, t, atol=1.5e-3)
    np.testing.assert_allclose(m.power_W, P, rtol=1e-8, atol=1e-6 * 2e4)


@SETTINGS
@given(magic=st.sampled_from([b"PK\x03\x04", b"\x93NUMPY", b"MATLAB 5.0", b"PAR1",
                              b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1", b"\xff\xfe", b"{", b"["]),
       rest=st.binary(max_size=300))
def test_damaged_binary_files_are_refused_in_one_line(tmp_path, magic, rest):
    f = tmp_path / "f.bin"
    f.write_bytes(magic + rest)
    _read_and_prepare(f)


@SETTINGS
@given(card=cards(), flip=st.booleans(), pu=st.sampled_from(["in", "m", "ft", "mm"]),
       lu=st.sampled_from(["lb", "kN", "klb", "N"]), cycles=st.sampled_from([1.0, 2.5, 3.2]),
       start=st.floats(0.0, 0.99), period=st.floats(3.0, 20.0), offset=st.floats(0.0, 2.0))
def test_upside_down_cards_with_time_are_flipped_back_and_only_they(tmp_path, card, flip, pu,
                                                                   lu, cycles, start, period,
                                                                   offset):
    """A physical card with a time column reads back the right way up whether its position
    axis was written upside down (then with a note) or not (then untouched)."""
    x1, F1 = card
    n = len(x1)
    k = int(start * n)
    m_ = int(cycles * n)
    x = np.resize(np.roll(x1, -k), m_) + offset
    F = np.resize(np.roll(F1, -k), m_)
    t = np.arange(m_) * period / n
    xf = (x.max() + x.min() - x) if flip else x          # depth counted down over the range
    f = tmp_path / "c.csv"
    f.write_text(f"Time (s),Position ({pu}),Load ({lu})\n" + "\n".join(
        f"{a:.9g},{b / POS_UNITS[pu]:.9g},{c / LOAD_UNITS[lu]:.9g}"
        for a, b, c in zip(t, xf, F, strict=True)) + "\n")
    m = read_measured(f)
    assert ("position_axis" in m.meta) == flip
    assert any("upside down" in s for s in m.meta.get("notes", [])) == flip
    xr, Fr = m.position_m, m.load_N
    i0 = int(np.argmin(np.abs(x - xr[0]) + np.abs(F - Fr[0]) / np.ptp(F)))
    np.testing.assert_allclose(xr, x[i0:i0 + len(xr)], rtol=1e-6, atol=1e-7 * x.max())
    np.testing.assert_allclose(Fr, F[i0:i0 + len(Fr)], rtol=1e-6)
    assert len(xr) >= n - 2
