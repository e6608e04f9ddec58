"""A corpus of field-file variants, generated here from a synthetic card and power curve,
written the way dynamometer systems and SCADA exports write them, read back by
:func:`rodpump.measured.read_measured` and checked against the source values; and files
that must be refused with one line naming the file, the problem and what is accepted.

Nothing here is copied from a real export: each writer reproduces a layout (delimiters,
header spellings, units, metadata lines, several strokes, row-wise cards, JSON, .xlsx)."""

from __future__ import annotations

import datetime as dt
import json

import numpy as np
import pytest

from rodpump.errors import ParameterError
from rodpump.measured import read_measured

IN, FT, LB, KGF, TF = 0.0254, 0.3048, 4.4482216152605, 9.80665, 9806.65
N_CARD = 200
T_PERIOD = 7.5           # [s] (8 SPM)


def source_card(n=N_CARD, cycles=1.0, start=0.0, reverse=False):
    """A beam-pump-like surface card [m], [N] and its sample times [s]: four-bar motion
    (fundamental plus a second harmonic), rod stretch at the load transfers, fluid load on
    the upstroke, a damped rod vibration."""
    k = np.arange(int(round(n * cycles)))
    ph = (k / n + start) % 1.0
    S = 2.6
    x = S / 2 * (1 - np.cos(2 * np.pi * ph)) + 0.06 * np.sin(4 * np.pi * ph) * np.sin(np.pi * ph)
    up = 1 / (1 + np.exp(-(ph - 0.08) / 0.015)) - 1 / (1 + np.exp(-(ph - 0.55) / 0.015))
    F = 42e3 + 30e3 * up + 2.5e3 * np.exp(-3 * ph) * np.sin(2 * np.pi * 6 * ph)
    t = k * T_PERIOD / n
    if reverse:
        x, F = x[::-1], F[::-1]
    return x, F, t


def source_power(cycles=3.0, n_per=250, regen=False):
    """A motor power curve [W] over ``cycles`` periods and its times [s]: two humps a cycle
    (up- and downstroke); with ``regen`` the trough goes negative (the motor generates)."""
    k = np.arange(int(cycles * n_per))
    t = k * T_PERIOD / n_per
    ph = t / T_PERIOD
    P = 18e3 + 11e3 * np.sin(2 * np.pi * ph) + 6e3 * np.sin(4 * np.pi * ph + 0.7)
    if regen:
        P = P - 22e3
    return t, P


def _fmt(v, dec=False, nd=6):
    s = f"{v:.{nd}f}"
    return s.replace(".", ",") if dec else s


def _write_table(path, header, cols, delim=",", dec=False, pre=(), post=(), nd=6, crlf=False,
                 trailing=False, enc="utf-8"):
    lines = list(pre)
    if header is not None:
        lines.append(delim.join(header) + (delim if trailing else ""))
    for row in zip(*cols, strict=True):
        lines.append(delim.join(c if isinstance(c, str) else _fmt(c, dec, nd) for c in row)
                     + (delim if trailing else ""))
    lines += list(post)
    nl = "\r\n" if crlf else "\n"
    path.write_bytes((nl.join(lines) + nl).encode(enc))
    return path


def _check_card(m, x, F, rtol=1e-5):
    """The card read back equals the source (the whole record, or, for a record of several
    strokes, one contiguous stretch of it bottom to bottom)."""
    assert m.kind == "card"
    xm, Fm = m.position_m, m.load_N
    if len(xm) == len(x):
        np.testing.assert_allclose(xm, x, rtol=rtol, atol=2e-5 * np.ptp(x))
        np.testing.assert_allclose(Fm, F, rtol=rtol, atol=1e-5 * np.ptp(F))
    else:
        i0 = int(np.argmin(np.abs(x - xm[0]) + np.abs(F - Fm[0]) / np.ptp(F)))
        seg = slice(i0, i0 + len(xm))
        np.testing.assert_allclose(xm, x[seg], rtol=rtol, atol=2e-5 * np.ptp(x))
        np.testing.assert_allclose(Fm, F[seg], rtol=rtol, atol=1e-5 * np.ptp(F))


# ---------------------------------------------------------------------------------------
# cards
# ---------------------------------------------------------------------------------------
def _card_csv_in_lb(p, x, F, t):
    return _write_table(p, ["Position (in)", "Load (lbs)"], [x / IN, F / LB])


def _card_tsv_klb(p, x, F, t):
    return _write_table(p, ["POS_IN", "LOAD_KLB"], [x / IN, F / LB / 1e3], delim="\t", nd=7)


def _card_semicolon_decimal_comma_kN(p, x, F, t):
    return _write_table(p, ["Displacement [m]", "Force [kN]"], [x, F / 1e3], delim=";",
                        dec=True, pre=["Well: Pozo 7", "Date: 2024-05-03 10:12", "SPM: 8,0"])


def _card_whitespace_x_F_si(p, x, F, t):
    return _write_table(p, ["x", "F"], [x, F], delim="   ")


def _card_whitespace_names_with_spaces(p, x, F, t):
    return _write_table(p, ["Polished Rod Position (in)", "Polished Rod Load (lb)"],
                        [x / IN, F / LB], delim="    ")


def _card_time_ft_kgf(p, x, F, t):
    return _write_table(p, ["Time (s)", "Position (ft)", "Load (kgf)"], [t, x / FT, F / KGF],
                        nd=7)


def _card_sample_mm_tf(p, x, F, t):
    return _write_table(p, ["Sample", "Position [mm]", "Load [tf]"],
                        [[str(i + 1) for i in range(len(x))], x * 1e3, F / TF], nd=7)


def _card_cm_daN_extra_columns(p, x, F, t):
    return _write_table(p, ["No.", "Time [ms]", "Position [cm]", "Load [daN]", "Temp [C]"],
                        [[str(i) for i in range(len(x))], t * 1e3, x * 100, F / 10,
                         np.full(len(x), 21.5)], delim=";")


def _card_percent_with_stroke(p, x, F, t):
    S = np.ptp(x)
    return _write_table(p, ["Position (%)", "Load (N)"], [100 * (x - x.min()) / S, F],
                        pre=[f"Stroke length: {S / IN:.6f} in", "SPM: 8"], nd=8)


def _card_headerless_in_lb(p, x, F, t):
    return _write_table(p, None, [x / IN, F / LB])


def _card_headerless_m_kN(p, x, F, t):
    return _write_table(p, None, [x, F / 1e3], delim="\t", nd=7)


def _card_headerless_t_in_lb(p, x, F, t):
    return _write_table(p, None, [t, x / IN, F / LB], delim=" ")


def _card_units_line_field(p, x, F, t):
    return _write_table(p, ["Position", "Load"], [x / IN, F / LB],
                        pre=["Units: field", "Well = A-12", "Stroke = 102.36 in"])


def _card_latin1_crlf_trailing(p, x, F, t):
    return _write_table(p, ["Posición (in)", "Carga/Load (lb)"], [x / IN, F / LB], delim=";",
                        pre=["Pozo: Ñandú-3 (Señal)"], crlf=True, trailing=True, enc="cp1252")


def _card_downhole_first(p, x, F, t):
    return _write_table(p, ["Pump Position (in)", "Pump Load (lb)", "Surface Position (in)",
                            "Surface Load (lb)"],
                        [0.7 * x / IN, (F - 40e3) / LB, x / IN, F / LB])


def _card_row_wise(p, x, F, t):
    lines = ["Well,B-4", "SPM,8.0",
             "Position (in)," + ",".join(_fmt(v) for v in x / IN),
             "Load (lb)," + ",".join(_fmt(v) for v in F / LB)]
    p.write_text("\n".join(lines) + "\n")
    return p


def _card_json_columns(p, x, F, t):
    p.write_text(json.dumps({"well": "C-1", "spm": 8.0, "position_in": list(x / IN),
                             "load_lb": list(F / LB)}))
    return p


def _card_json_nested_units(p, x, F, t):
    p.write_text(json.dumps({"well": "C-2", "units": {"position": "m", "load": "kN"},
                             "surface_card": {"position": list(x), "load": list(F / 1e3)}}))
    return p


def _card_json_records(p, x, F, t):
    p.write_text(json.dumps([{"t_s": a, "position_m": b, "load_N": c}
                             for a, b, c in zip(t, x, F, strict=True)]))
    return p


def _card_json_split(p, x, F, t):
    p.write_text(json.dumps({"columns": ["Position (in)", "Load (klb)"],
                             "data": [[a, b] for a, b in zip(x / IN, F / LB / 1e3, strict=True)]}))
    return p


def _card_xlsx(p, x, F, t):
    openpyxl = pytest.importorskip("openpyxl")
    wb = openpyxl.Workbook()
    ws = wb.active
    ws.title = "Card"
    ws.append(["Well:", "X-9"])
    ws.append(["SPM", 8.0])
    ws.append([])
    ws.append(["Time (s)", "Position (in)", "Load (lb)"])
    for a, b, c in zip(t, x / IN, F / LB, strict=True):
        ws.append([float(a), float(b), float(c)])
    wb.save(p)
    return p


CARD_WRITERS = [_card_csv_in_lb, _card_tsv_klb, _card_semicolon_decimal_comma_kN,
                _card_whitespace_x_F_si, _card_whitespace_names_with_spaces, _card_time_ft_kgf,
                _card_sample_mm_tf, _card_cm_daN_extra_columns, _card_percent_with_stroke,
                _card_headerless_in_lb, _card_headerless_m_kN, _card_headerless_t_in_lb,
                _card_units_line_field, _card_latin1_crlf_trailing, _card_downhole_first,
                _card_row_wise, _card_json_columns, _card_json_nested_units, _card_json_records,
                _card_json_split, _card_xlsx]


@pytest.mark.parametrize("writer", CARD_WRITERS, ids=lambda w: w.__name__[6:])
def test_card_layouts_are_read_to_the_source_values(tmp_path, writer):
    x, F, t = source_card()
    f = writer(tmp_path / ("card.xlsx" if "xlsx" in writer.__name__ else "card.csv"), x, F, t)
    m = read_measured(f)
    if writer is _card_percent_with_stroke:
        x = x - x.min()
    _check_card(m, x, F, rtol=2e-5)
    # what was guessed is said, and only then
    headerless = "headerless" in writer.__name__ or writer is _card_whitespace_x_F_si
    assert bool(m.meta.get("units_guessed")) == headerless, m.meta
    if m.t_s is not None:
        np.testing.assert_allclose(m.t_s, t - t[0], atol=1e-6)


@pytest.mark.parametrize("writer, want", [
    (_card_headerless_in_lb, "in, lb"), (_card_headerless_m_kN, "m, kN"),
    (_card_whitespace_x_F_si, "m, N"), (_card_headerless_t_in_lb, "s, in, lb")])
def test_guessed_units_are_named(tmp_path, writer, want):
    x, F, t = source_card()
    m = read_measured(writer(tmp_path / "c.txt", x, F, t))
    assert m.meta["units_guessed"] == want
    assert m.units_note == f"units guessed: {want}"
    assert m.meta["notes"]


def test_overrides_win_over_guesses_and_headers(tmp_path):
    x, F, t = source_card()
    f = _card_headerless_in_lb(tmp_path / "c.csv", x, F, t)
    # the file really is in cm and daN: the override is taken, nothing is guessed
    m = read_measured(f, position_unit="cm", load_unit="daN")
    np.testing.assert_allclose(m.position_m, x / IN / 100, rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(m.load_N, F / LB * 10, rtol=1e-6)
    assert "units_guessed" not in m.meta
    g = _card_csv_in_lb(tmp_path / "d.csv", x, F, t)
    m = read_measured(g, load_unit="klb")     # a header that lies: the user knows better
    np.testing.assert_allclose(m.load_N, F / LB * 4448.2216152605, rtol=1e-6)
    with pytest.raises(ParameterError, match="--load-unit.*'furlong'"):
        read_measured(g, load_unit="furlong")


def test_normalised_position_without_stroke_is_kept_as_shape_and_said(tmp_path):
    x, F, t = source_card()
    u = (x - x.min()) / np.ptp(x)
    f = _write_table(tmp_path / "c.csv", ["Position (frac)", "Load (lb)"], [u, F / LB], nd=8)
    m = read_measured(f)
    assert m.meta["position_normalised"] is True and any("stroke" in s for s in m.meta["notes"])
    np.testing.assert_allclose(m.position_m, u, atol=1e-7)
    m = read_measured(f, stroke_m=2.5)
    np.testing.assert_allclose(m.position_m, 2.5 * u, atol=1e-6)
    # a headerless 0..1 position is taken as a fraction too (and the guess is said)
    g = _write_table(tmp_path / "d.csv", None, [u, F / LB], nd=8)
    m = read_measured(g)
    assert m.meta["position_normalised"] and "frac" in m.meta["units_guessed"]


@pytest.mark.parametrize("cycles, start, reverse", [
    (2.6, 0.0, False), (3.3, 0.37, False), (2.2, 0.8, True), (4.0, 0.5, False)])
def test_several_strokes_started_anywhere_either_way(tmp_path, cycles, start, reverse):
    x, F, t = source_card(cycles=cycles, start=start, reverse=reverse)
    f = _write_table(tmp_path / "c.csv", ["Position (m)", "Load (N)"], [x, F])
    m = read_measured(f)
    assert m.meta["cycles_in_file"] >= 2
    assert N_CARD - 2 <= len(m.position_m) <= N_CARD + 2     # one cycle, bottom to bottom
    _check_card(m, x, F)
    assert m.position_m[0] == pytest.approx(x.min(), abs=0.01)


def test_repeated_closing_point_and_single_cycle_kept_whole(tmp_path):
    x, F, t = source_card(start=0.3)
    xc, Fc = np.append(x, x[0]), np.append(F, F[0])
    m = read_measured(_write_table(tmp_path / "c.csv", ["position_m", "load_N"], [xc, Fc]))
    assert len(m.position_m) == N_CARD + 1 and "cycles_in_file" not in m.meta


def test_card_records_diagnose_the_same_whatever_the_layout(tmp_path):
    """The diagnosis input row of a card does not depend on how the file was written."""
    from rodpump.diagnosis.api import prepare

    x, F, t = source_card()
    rows = []
    for w in (_card_csv_in_lb, _card_semicolon_decimal_comma_kN, _card_headerless_in_lb,
              _card_row_wise, _card_json_columns, _card_latin1_crlf_trailing):
        m = read_measured(w(tmp_path / f"{w.__name__}.csv", x, F, t))
        rows.append(prepare("card", position_m=m.position_m, load_N=m.load_N)[0])
    xs, Fs, _ = source_card(cycles=2.5, start=0.6, reverse=True)
    m = read_measured(_write_table(tmp_path / "multi.csv", ["Position (in)", "Load (lb)"],
                                   [xs / IN, Fs / LB]))
    rows.append(prepare("card", position_m=m.position_m, load_N=m.load_N)[0])
    ref = rows[0]
    for r in rows[1:]:
        np.testing.assert_allclose(r, ref, atol=0.02)


# ---------------------------------------------------------------------------------------
# power curves
# ---------------------------------------------------------------------------------------
T0 = dt.datetime(2024, 3, 1, 23, 59, 50)     # crosses midnight


def _pw_csv_s_kW(p, t, P):
    return _write_table(p, ["Time (s)", "Power (kW)"], [t, P / 1e3])


def _pw_semicolon_ms_kW_decimal_comma(p, t, P):
    return _write_table(p, ["t_ms", "P_kW"], [t * 1e3, P / 1e3], delim=";", dec=True,
                        pre=["Gerät: PowerLogger 3", "Kanal; 1"])


def _pw_iso_timestamps_W(p, t, P):
    ts = [(T0 + dt.timedelta(seconds=float(s))).isoformat(timespec="milliseconds") for s in t]
    return _write_table(p, ["Timestamp", "Active Power (W)"], [ts, P], nd=3)


def _pw_whitespace_datetime_hp(p, t, P):
    ts = [(T0 + dt.timedelta(seconds=float(s))).strftime("%Y-%m-%d %H:%M:%S.%f")[:-3]
          for s in t]
    return _write_table(p, ["Date Time", "Motor Power [hp]"], [ts, P / 745.69987158227],
                        delim="  ", nd=7)


def _pw_time_of_day_tab(p, t, P):
    ts = [(T0 + dt.timedelta(seconds=float(s))).strftime("%H:%M:%S.%f")[:-3] for s in t]
    return _write_table(p, ["Time", "Power (kW)"], [ts, P / 1e3], delim="\t")


def _pw_european_datetime_semicolon(p, t, P):
    ts = [(T0 + dt.timedelta(seconds=float(s))).strftime("%d.%m.%Y %H:%M:%S,%f")[:-3]
          for s in t]
    return _write_table(p, ["Datum/Zeit", "Leistung P [kW]"], [ts, P / 1e3], delim=";",
                        dec=True)


def _pw_sample_with_rate(p, t, P):
    rate = 1 / (t[1] - t[0])
    return _write_table(p, ["Sample", "Power (kW)"], [[str(i) for i in range(len(t))], P / 1e3],
                        pre=[f"Sample rate: {rate:.6f} Hz", "Motor: 45 kW"])


def _pw_one_column_interval(p, t, P):
    return _write_table(p, ["Power (W)"], [P], pre=[f"Sampling interval: {(t[1] - t[0]) * 1e3:.6f} ms"])


def _pw_headerless_s_W(p, t, P):
    return _write_table(p, None, [t, P])


def _pw_headerless_ms_kW(p, t, P):
    return _write_table(p, None, [t * 1e3, P / 1e3], delim="\t", nd=6)


def _pw_minutes(p, t, P):
    return _write_table(p, ["Time [min]", "kW"], [t / 60, P / 1e3], nd=9)


def _pw_json_records(p, t, P):
    p.write_text(json.dumps([{"time_s": a, "power_kW": b / 1e3} for a, b in zip(t, P, strict=True)]))
    return p


def _pw_json_columns(p, t, P):
    p.write_text(json.dumps({"well": "D-3", "units": {"time": "ms", "power": "W"},
                             "time": list(t * 1e3), "power": list(P)}))
    return p


def _pw_xlsx_datetimes(p, t, P):
    openpyxl = pytest.importorskip("openpyxl")
    wb = openpyxl.Workbook()
    ws = wb.active
    ws.append(["Motor power log"])
    ws.append(["Date/Time", "Power (kW)"])
    for a, b in zip(t, P, strict=True):
        ws.append([T0 + dt.timedelta(seconds=float(a)), float(b) / 1e3])
    wb.save(p)
    return p


POWER_WRITERS = [_pw_csv_s_kW, _pw_semicolon_ms_kW_decimal_comma, _pw_iso_timestamps_W,
                 _pw_whitespace_datetime_hp, _pw_time_of_day_tab, _pw_european_datetime_semicolon,
                 _pw_sample_with_rate, _pw_one_column_interval, _pw_headerless_s_W,
                 _pw_headerless_ms_kW, _pw_minutes, _pw_json_records, _pw_json_columns,
                 _pw_xlsx_datetimes]


@pytest.mark.parametrize("regen", [False, True], ids=["motoring", "regenerating"])
@pytest.mark.parametrize("writer", POWER_WRITERS, ids=lambda w: w.__name__[4:])
def test_power_layouts_are_read_to_the_source_values(tmp_path, writer, regen):
    t, P = source_power(regen=regen)
    f = writer(tmp_path / ("p.xlsx" if "xlsx" in writer.__name__ else "p.csv"), t, P)
    m = read_measured(f)
    assert m.kind == "power"
    tol = 2e-3 if "datetime" in writer.__name__ or "time" in writer.__name__ else 1e-5
    np.testing.assert_allclose(m.t_s, t, atol=tol)
    np.testing.assert_allclose(m.power_W, P, rtol=1e-5, atol=2.0)
    assert bool(m.meta.get("units_guessed")) == ("headerless" in writer.__name__)
    if regen:
        assert "regeneration" in m.meta["negative_power"]


def test_power_headerless_guesses_are_named(tmp_path):
    t, P = source_power()
    m = read_measured(_pw_headerless_ms_kW(tmp_path / "p.txt", t, P))
    assert m.meta["units_guessed"] == "ms, kW"
    m = read_measured(_pw_headerless_s_W(tmp_path / "q.txt", t, P))
    assert m.meta["units_guessed"] == "s, W"
    m = read_measured(_pw_headerless_s_W(tmp_path / "q.txt", t, P), time_unit="s",
                      power_unit="W")
    assert "units_guessed" not in m.meta


def test_sample_numbers_with_a_sampling_rate_option(tmp_path):
    t, P = source_power()
    f = _write_table(tmp_path / "p.csv", ["n", "P (kW)"], [[str(i) for i in range(len(t))],
                                                            P / 1e3])
    with pytest.raises(ParameterError, match="no time column.*--sample-rate"):
        read_measured(f)
    m = read_measured(f, sample_rate_Hz=1 / (t[1] - t[0]))
    np.testing.assert_allclose(m.t_s, t, atol=1e-9)


def test_power_layouts_give_the_same_model_input(tmp_path):
    from rodpump.diagnosis.api import prepare

    t, P = source_power(regen=True)
    rows = []
    for w in (_pw_csv_s_kW, _pw_iso_timestamps_W, _pw_sample_with_rate, _pw_json_records,
              _pw_european_datetime_semicolon):
        m = read_measured(w(tmp_path / f"{w.__name__}.csv", t, P))
        rows.append(prepare("power", t_s=m.t_s, power_W=m.power_W)[0])
    for r in rows[1:]:
        np.testing.assert_allclose(r, rows[0], rtol=1e-3, atol=5.0)


# ---------------------------------------------------------------------------------------
# refused, in one line naming the file, the problem and what is accepted
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("content, msg", [
    (b"Time,Power\n", "no rows of numbers"),
    (b"", "empty"),
    (bytes(range(256)) * 4, "not a text"),
    (b"position,load\nabc,def\n", "no rows of numbers"),
    (b"speed,torque\n1,2\n3,4\n5,6\n", "cannot find the position and load"),
    (b"position,load\n1,2\n3\n", "columns, expected 2"),
    (b"position,load\n1,2\n3,x\n", "is not a number"),
    (b"42\n43\n44\n", "one column of numbers"),
    (b"speed;torque\n1;2\n3;4\n5;6\n", "cannot find the position and load"),
    (b"Sample,Power (kW)\n0,1\n1,2\n2,3\n3,4\n", "no time column"),
    (b"{\"well\": \"A\", \"spm\": 8}", "no arrays of numbers"),
    (b"{\"position\": [1, 2, 3], \"load\": [1, 2", "not valid JSON"),
    (b"[{\"t\": 1, \"power\": 2}, 3]", "mixes records"),
    (b"[{\"t\": 0, \"power\": 1}, {\"t\": 1, \"power\": \"high\"}]", "'high' is not a number"),
    (b"position,load\n" + b"\n".join(b"%d,%d" % (i * 1e5, i) for i in range(30)),
     "no polished-rod stroke"),
    (b"Position (in),Load (lb)\n" + b"\n".join(b"%d,%d,%d,%d" % (i, 3, 20000, 5)
                                                for i in range(30)), "more cells than the header"),
    (b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1" + bytes(600), "old Excel .xls"),
    (b"PK\x03\x04" + bytes(100), "not a readable .xlsx"),
    (b"Position (furlong),Load (lb)\n1,2\n2,3\n3,4\n", "unknown unit 'furlong'"),
    (b"Position (in),Load (s)\n1,2\n2,3\n3,4\n", "is a s unit, expected a N unit"),
])
def test_refused_with_one_clear_line(tmp_path, content, msg):
    f = tmp_path / "field-export.csv"
    f.write_bytes(content)
    with pytest.raises(ParameterError, match=msg) as e:
        read_measured(f)
    s = str(e.value)
    assert "\n" not in s and "field-export.csv" in s


def test_refusals_say_what_is_accepted(tmp_path):
    f = tmp_path / "x.csv"
    f.write_bytes(b"just some words\nand more words\n")
    with pytest.raises(ParameterError, match="accepted: CSV/TSV/text tables, JSON, .xlsx"):
        read_measured(f)


# ---------------------------------------------------------------------------------------
# more layouts: a units row, spreadsheet serial days, crank angle without time, per-phase
# powers, a digitised "x, y" card, implausible declared units
# ---------------------------------------------------------------------------------------
def test_units_row_under_the_names(tmp_path):
    x, F, t = source_card()
    f = _write_table(tmp_path / "c.csv", None, [t, x / IN, F / LB],
                     pre=["Well: K-7", "Time,Position,Load", "s,in,lbs"])
    m = read_measured(f)
    _check_card(m, x, F)
    assert m.meta["units"] == {"time": "s", "position": "in", "load": "lb"}
    assert "units_guessed" not in m.meta and m.meta["well"] == "K-7"
    g = _write_table(tmp_path / "p.csv", None, [t * 1e3, 10 + np.sin(t)], delim=";", dec=True,
                     pre=["Zeit;P", "[ms];[kW]"])
    m = read_measured(g)
    assert m.kind == "power" and m.meta["units"] == {"time": "ms", "power": "kW"}
    np.testing.assert_allclose(m.t_s, t, atol=1e-9)
    np.testing.assert_allclose(m.power_W, 1e3 * (10 + np.sin(t)), atol=1e-3)


def test_spreadsheet_serial_days(tmp_path):
    t, P = source_power()
    days = 45352.25 + t / 86400.0
    f = _write_table(tmp_path / "p.csv", ["Timestamp", "Power (kW)"], [days, P / 1e3], nd=10)
    m = read_measured(f)
    np.testing.assert_allclose(m.t_s, t, atol=5e-5)
    assert "serial" in m.meta["time_unit"]


def test_power_against_crank_angle_without_time(tmp_path):
    from rodpump.diagnosis.api import prepare

    t, P = source_power(cycles=1.0)
    ang = 360.0 * t / T_PERIOD
    f = _write_table(tmp_path / "p.csv", ["Crank angle (deg)", "Power (kW)"], [ang, P / 1e3],
                     pre=["SPM: 8"])
    m = read_measured(f)
    assert m.kind == "power" and "crank angle" in m.meta["time_from"]
    np.testing.assert_allclose(m.t_s, t, atol=1e-6)
    np.testing.assert_allclose(m.crank_angle_rad, np.deg2rad(ang), atol=1e-9)
    ref = prepare("power", t_s=t, power_W=P)[0]
    got = prepare("power", t_s=m.t_s, power_W=m.power_W)[0]
    np.testing.assert_allclose(got, ref, rtol=1e-4, atol=5.0)
    prepare("power", t_s=m.t_s, power_W=m.power_W, crank_angle_rad=m.crank_angle_rad)


def test_per_phase_powers_are_summed(tmp_path):
    t, P = source_power()
    f = _write_table(tmp_path / "p.csv", ["Time (s)", "P_L1 (kW)", "P_L2 (kW)", "P_L3 (kW)",
                                          "I_L1 (A)"],
                     [t, 0.30 * P / 1e3, 0.33 * P / 1e3, 0.37 * P / 1e3, np.full(t.size, 40.0)])
    m = read_measured(f)
    np.testing.assert_allclose(m.power_W, P, rtol=1e-5, atol=1.0)
    assert m.meta["power_phases_summed"] == ["P_L1 (kW)", "P_L2 (kW)", "P_L3 (kW)"]
    g = _write_table(tmp_path / "q.csv", ["Time (s)", "P_L1 (kW)", "P total (kW)"],
                     [t, 0.3 * P / 1e3, P / 1e3])
    np.testing.assert_allclose(read_measured(g).power_W, P, rtol=1e-5, atol=1.0)


def test_digitised_x_y_card(tmp_path):
    x, F, t = source_card()
    f = _write_table(tmp_path / "c.csv", ["X", "Y"], [x / IN, F / LB / 1e3])
    m = read_measured(f)
    _check_card(m, x, F)
    assert m.meta["units_guessed"] == "in, klb"


def test_implausible_declared_units_are_warned(tmp_path):
    x, F, t = source_card()
    f = _write_table(tmp_path / "c.csv", ["Position (m)", "Load (kN)"], [x / IN, F / LB])
    m = read_measured(f)          # in and lb written under m and kN headers
    w = [s for s in m.meta["notes"] if s.startswith("warning")]
    assert any("stroke of 102" in s for s in w) and any("peak load" in s for s in w)


def test_docs_scada_example_three_decimals_are_not_thousands(tmp_path):
    """docs/diagnosis.md's SCADA example: ';' between columns and '5,400' is 5.4 kW (a
    decimal comma with three decimals looks like a thousands separator)."""
    t, P = source_power()
    ts = [(T0 + dt.timedelta(seconds=float(s))).strftime("%d.%m.%Y %H:%M:%S,%f")[:-3] for s in t]
    f = _write_table(tmp_path / "p.csv", ["Timestamp", "P_L1 (kW)", "P_L2 (kW)", "P_L3 (kW)"],
                     [ts, 0.3 * P / 1e3, 0.33 * P / 1e3, 0.37 * P / 1e3], delim=";", dec=True,
                     nd=3, pre=["Gerät: PowerLogger 3"], enc="cp1252")
    m = read_measured(f)
    np.testing.assert_allclose(m.power_W, P, atol=3.0)
    np.testing.assert_allclose(m.t_s, t, atol=2e-3)
    # and a ',' file with quoted thousands separators
    g = _write_table(tmp_path / "c.csv", ["Position (in)", "Load (lb)"],
                     [[f"{v:.2f}" for v in np.linspace(0, 100, 50)],
                      [f'"{v:,.1f}"' for v in np.linspace(12000, 20000, 50)]])
    np.testing.assert_allclose(read_measured(g).load_N[-1], 20000 * LB, rtol=1e-9)


def test_text_columns_are_skipped_and_records_selected(tmp_path):
    """Exports with a well name, date or card type in every row; several cards in one
    table (the surface card when labelled, else the last one)."""
    x, F, t = source_card()
    f = _write_table(tmp_path / "c.csv", ["Well", "Date", "Position (in)", "Load (lb)"],
                     [["A-12"] * len(x), ["2024-03-01"] * len(x), x / IN, F / LB])
    m = read_measured(f)
    _check_card(m, x, F)
    assert m.meta["text_columns"] == {"Well": "A-12", "Date": "2024-03-01"}
    # two dates: the last card; a surface and a downhole card: the surface one
    x2, F2 = 0.8 * x, F + 5e3
    g = _write_table(tmp_path / "d.csv", ["CardDate", "Point", "Position (in)", "Load (lb)"],
                     [["2024-03-01 10:00"] * len(x) + ["2024-03-01 11:00"] * len(x),
                      [str(i) for i in range(2 * len(x))],
                      np.r_[x, x2] / IN, np.r_[F, F2] / LB])
    m = read_measured(g)
    _check_card(m, x2, F2)
    assert m.meta["records_in_file"] == 2 and "11:00" in m.meta["record_used"]
    h = _write_table(tmp_path / "e.csv", ["Type", "Position (in)", "Load (lb)"],
                     [["Surface"] * len(x) + ["Downhole"] * len(x),
                      np.r_[x, 0.7 * x] / IN, np.r_[F, F - 40e3] / LB], delim=";")
    m = read_measured(h)
    _check_card(m, x, F)
    # a stray word in a numeric column is still an error naming it
    bad = _write_table(tmp_path / "b.csv", ["Well", "Position (in)", "Load (lb)"],
                       [["A"] * 50, [f"{v}" for v in range(49)] + ["oops"], ["1000"] * 50])
    import pytest as _pt

    with _pt.raises(ParameterError, match="'oops' is not a number"):
        read_measured(bad)


def test_dyn_style_order_line(tmp_path):
    x, F, t = source_card()
    f = _write_table(tmp_path / "c.dyn", None, [F / LB, x / IN], delim=" ",
                     pre=["WELL = Z-1", "UNITS = field", "ORDER = load,position", "SPM = 8"])
    m = read_measured(f)
    _check_card(m, x, F)
    assert "units_guessed" not in m.meta


def test_one_card_per_row_and_json_lists_of_cards(tmp_path):
    from rodpump.measured import read_measured_all

    cards = [source_card(start=s) for s in (0.0, 0.4, 0.7)]
    n = N_CARD
    hdr = ["Well", "Date"] + [f"x{i + 1}" for i in range(n)] + [f"y{i + 1}" for i in range(n)]
    rows = [",".join(["W-1", f"2024-03-0{k + 1}"] + [f"{v / IN:.6f}" for v in x]
                     + [f"{v / LB / 1e3:.7f}" for v in F]) for k, (x, F, _) in enumerate(cards)]
    f = tmp_path / "cards.csv"
    f.write_text("\n".join([",".join(hdr)] + rows) + "\n")
    ms = read_measured_all(f)
    assert [m.meta["record"] for m in ms] == ["row 1", "row 2", "row 3"]
    for m, (x, F, _) in zip(ms, cards, strict=True):
        _check_card(m, x, F, rtol=1e-5)
        assert m.meta["units_guessed"] == "in, klb"
    m = read_measured(f)
    assert m.meta["records_in_file"] == 3 and "row 3" in m.meta["record_used"]
    g = tmp_path / "cards.json"
    g.write_text(json.dumps({"well": "W-2", "units": {"position": "m", "load": "kN"},
                             "cards": [{"id": k, "position": list(x), "load": list(F / 1e3)}
                                       for k, (x, F, _) in enumerate(cards)]}))
    ms = read_measured_all(g)
    assert len(ms) == 3 and ms[1].meta["record"] == "record 2 (id 1)"
    for m, (x, F, _) in zip(ms, cards, strict=True):
        _check_card(m, x, F)
        assert "units_guessed" not in m.meta


def test_headerless_wide_table_is_refused(tmp_path):
    f = tmp_path / "w.csv"
    f.write_text("\n".join(",".join(str(i + j) for j in range(40)) for i in range(3)))
    with pytest.raises(ParameterError, match="40 columns and no header"):
        read_measured(f)


def test_commented_header_and_metadata_and_unit_multipliers(tmp_path):
    x, F, t = source_card()
    f = tmp_path / "c.csv"
    np.savetxt(f, np.column_stack([t, x / IN, F / LB / 1e3]), delimiter=",", comments="# ",
               header="SPM: 8\nt_s,Position (in),Load (lb x 1000)")
    m = read_measured(f)
    _check_card(m, x, F)
    assert m.meta["spm"] == 8 and m.meta["header_from_comment"] and "units_guessed" not in m.meta
    g = _write_table(tmp_path / "d.csv", ["Position [in]", "Load [1000 lbs]"],
                     [x / IN, F / LB / 1e3], nd=8)
    _check_card(read_measured(g), x, F)


def test_percent_cells_apparent_power_and_dyn_files(tmp_path):
    x, F, t = source_card()
    u = (x - x.min()) / np.ptp(x)
    f = tmp_path / "c.csv"
    f.write_text("Position,Load (N)\n" + "\n".join(f"{100 * a:.4f} %,{b:.2f}"
                                                  for a, b in zip(u, F, strict=True)))
    m = read_measured(f)
    assert m.meta["position_normalised"]
    np.testing.assert_allclose(m.position_m, u, atol=1e-6)
    g = _write_table(tmp_path / "p.csv", ["Time (s)", "Power (kVA)"], [t, F / 1e4])
    with pytest.raises(ParameterError, match="apparent power"):
        read_measured(g)
    h = _write_table(tmp_path / "w.dyn", None, [x / IN, F / LB], delim=" ",
                     pre=["WELL = X", "UNITS = field", "SPM = 8", "POINTS = 200"])
    m = read_measured(h)
    _check_card(m, x, F)
    assert m.meta["spm"] == 8 and "units_guessed" not in m.meta


def test_cards_side_by_side_and_workbook_sheets(tmp_path):
    from rodpump.measured import read_measured_all

    a = source_card(start=0.2)
    b = source_card(n=150, start=0.6)
    n = max(len(a[0]), len(b[0]))
    pad = lambda v: [f"{u:.6f}" for u in v] + [""] * (n - len(v))  # noqa: E731
    f = _write_table(tmp_path / "pairs.csv",
                     ["Card 1 Position (in)", "Card 1 Load (lb)", "Card 2 Position (in)",
                      "Card 2 Load (lb)"],
                     [pad(a[0] / IN), pad(a[1] / LB), pad(b[0] / IN), pad(b[1] / LB)])
    ms = read_measured_all(f)
    assert [m.meta["record"] for m in ms] == ["Card 1", "Card 2"]
    _check_card(ms[0], a[0], a[1])
    _check_card(ms[1], b[0], b[1])
    # a surface and a pump card side by side stay one (surface) card
    g = _card_downhole_first(tmp_path / "dh.csv", *a)
    assert len(read_measured_all(g)) == 1
    openpyxl = pytest.importorskip("openpyxl")
    wb = openpyxl.Workbook()
    ws = wb.active
    ws.title = "Info"
    ws.append(["Well", "X-1"])
    ws.append(["Depth (m)", "Rods"])
    ws.append([1500, 3])
    ws.append([1600, 4])
    for name, (x, F, _) in (("2024-03-01", a), ("2024-03-02", b)):
        s = wb.create_sheet(name)
        s.append(["Position (m)", "Load (kN)"])
        for u, v in zip(x, F / 1e3, strict=True):
            s.append([float(u), float(v)])
    wb.save(tmp_path / "book.xlsx")
    ms = read_measured_all(tmp_path / "book.xlsx", errors="keep")
    assert [m.meta["record"] for m in ms] == ["sheet '2024-03-01'", "sheet '2024-03-02'"]
    _check_card(ms[1], b[0], b[1])
    m = read_measured(tmp_path / "book.xlsx")
    assert m.meta["records_in_file"] == 2 and "2024-03-02" in m.meta["record_used"]


def test_unknown_names_with_known_units(tmp_path):
    x, F, t = source_card()
    f = _write_table(tmp_path / "c.csv", ["Displ. (in)", "Ch2 [klbs]"], [x / IN, F / LB / 1e3],
                     nd=8)
    _check_card(read_measured(f), x, F)
    tp, P = source_power()
    g = _write_table(tmp_path / "p.csv", ["Elapsed [ms]", "Motor (kW)", "Temp (C)"],
                     [tp * 1e3, P / 1e3, np.full(tp.size, 40.0)])
    m = read_measured(g)
    np.testing.assert_allclose(m.power_W, P, rtol=1e-6)
    # a depth column does not become a position when a position column exists
    h = _write_table(tmp_path / "d.csv", ["Depth (m)", "Position (in)", "Load (lb)"],
                     [np.full(x.size, 1500.0), x / IN, F / LB])
    _check_card(read_measured(h), x, F)


def test_sections_surface_card_preferred(tmp_path):
    x, F, t = source_card()
    rows = lambda a, b: "\n".join(f"{u:.6f},{v:.4f}" for u, v in zip(a, b, strict=True))  # noqa: E731
    f = tmp_path / "s.csv"
    f.write_text("Well: Q\nDownhole Card\nPosition (in),Load (lb)\n" + rows(0.7 * x / IN, (F - 4e4) / LB)
                 + "\nSurface Card\nPosition (in),Load (lb)\n" + rows(x / IN, F / LB) + "\n")
    m = read_measured(f)
    _check_card(m, x, F)
    assert "surface" in m.meta["tables_in_file"] and m.meta["well"] == "Q"
    g = tmp_path / "t.csv"
    g.write_text("Surface Card\nPosition (in),Load (lb)\n" + rows(x / IN, F / LB)
                 + "\nDownhole Card\nPosition (in),Load (lb)\n" + rows(0.7 * x / IN, (F - 4e4) / LB))
    _check_card(read_measured(g), x, F)


def test_a_pump_card_alone_is_read_and_flagged(tmp_path):
    x, F, t = source_card()
    f = _write_table(tmp_path / "c.csv", ["Pump Position (in)", "Pump Load (lb)"],
                     [x / IN, F / LB])
    m = read_measured(f)
    _check_card(m, x, F)
    assert m.meta["downhole_card"] and any("downhole" in s for s in m.meta["notes"])
    assert "downhole_card" not in read_measured(_card_downhole_first(tmp_path / "d.csv", x, F,
                                                                     t)).meta


def test_headerless_time_power_angle_and_repeated_stamps(tmp_path):
    t, P = source_power()
    ang = (360.0 * t / T_PERIOD) % 360.0
    m = read_measured(_write_table(tmp_path / "p.txt", None, [t, P, ang], delim=" "))
    assert m.kind == "power"
    np.testing.assert_allclose(m.crank_angle_rad, np.deg2rad(ang), atol=1e-6)
    tr = np.round(t, 1)                         # a logger's 0.1 s stamps repeat
    m = read_measured(_write_table(tmp_path / "q.txt", None, [tr, P]))
    assert m.kind == "power"


def test_coarse_time_stamps_are_spread(tmp_path):
    import datetime as _d

    t = np.arange(0, 30, 0.04)                     # 25 Hz, stamps to the second
    P = 1e4 + 5e3 * np.sin(2 * np.pi * t / T_PERIOD)
    ts = [(T0 + _d.timedelta(seconds=float(np.floor(a)))).strftime("%H:%M:%S") for a in t]
    f = _write_table(tmp_path / "p.csv", ["Time", "Power (W)"], [ts, P])
    m = read_measured(f)
    assert "spread" in m.meta["time_stamps"]
    # stamps are floor(t) and cross midnight: the spread times match to a sample
    np.testing.assert_allclose(m.t_s, t - t[0], atol=0.041)


def test_numpy_matlab_and_parquet_files(tmp_path):
    import scipy.io

    from rodpump.measured import read_measured_all

    x, F, t = source_card()
    np.save(tmp_path / "c.npy", np.column_stack([x / IN, F / LB]))
    m = read_measured(tmp_path / "c.npy")
    _check_card(m, x, F)
    assert m.meta["units_guessed"] == "in, lb"
    np.savez(tmp_path / "c.npz", position_m=x, load_N=F, spm=8.0)
    m = read_measured(tmp_path / "c.npz")
    _check_card(m, x, F)
    assert m.meta["spm"] == 8.0 and "units_guessed" not in m.meta
    scipy.io.savemat(tmp_path / "c.mat", {"Position_in": x / IN, "Load_lb": F / LB})
    _check_card(read_measured(tmp_path / "c.mat"), x, F)
    # a MATLAB matrix of cards, one a row
    cards = [source_card(start=s) for s in (0.0, 0.5, 0.25)]
    scipy.io.savemat(tmp_path / "cards.mat", {"X": np.array([c[0] for c in cards]),
                                              "Y": np.array([c[1] / 1e3 for c in cards])})
    ms = read_measured_all(tmp_path / "cards.mat")
    assert len(ms) == 3
    _check_card(ms[2], cards[2][0], cards[2][1])
    import pandas as pd

    tp, P = source_power()
    pd.DataFrame({"time_s": tp, "power_kW": P / 1e3}).to_parquet(tmp_path / "p.parquet")
    m = read_measured(tmp_path / "p.parquet")
    np.testing.assert_allclose(m.power_W, P, rtol=1e-12)
    (tmp_path / "bad.npy").write_bytes(b"\x93NUMPY" + bytes(50))
    with pytest.raises(ParameterError, match="not a readable npy file"):
        read_measured(tmp_path / "bad.npy")


def test_headerless_load_position_order_is_recognised(tmp_path):
    x, F, t = source_card(start=0.3)
    f = _write_table(tmp_path / "c.txt", None, [F / LB, (x - x.min()) / IN], delim="\t")
    m = read_measured(f)
    _check_card(m, x - x.min(), F)
    assert any("load, position" in s for s in m.meta["notes"])
    # position, load (the usual order) is kept
    g = _write_table(tmp_path / "d.txt", None, [(x - x.min()) / IN, F / LB], delim="\t")
    assert not any("load, position" in s for s in read_measured(g).meta["notes"])


def test_whitespace_header_with_bare_unit_words(tmp_path):
    x, F, t = source_card()
    f = _write_table(tmp_path / "c.txt", None, [x / IN, F / LB], delim=" ",
                     pre=["Pos in Load lbs"])
    m = read_measured(f)
    _check_card(m, x, F)
    assert "units_guessed" not in m.meta


@pytest.mark.parametrize("hx, hF, fx, fF", [
    ("Ход (м)", "Нагрузка (кН)", 1.0, 1e3), ("位移(米)", "载荷(千牛)", 1.0, 1e3),
    ("SurfacePosition", "PolishedRodLoadKlb", IN, 1e3 * LB), ("PosIn", "LoadLbs", IN, LB)])
def test_other_scripts_and_camel_case(tmp_path, hx, hF, fx, fF):
    x, F, t = source_card()
    f = _write_table(tmp_path / "c.csv", [hx, hF], [x / fx, F / fF], nd=8)
    m = read_measured(f)
    _check_card(m, x, F)


def test_a_position_spike_does_not_make_a_cycle(tmp_path):
    from rodpump.measured import last_full_cycle, stroke_bottoms

    x, F, t = source_card(cycles=2.5, start=0.3)
    b = stroke_bottoms(x)
    xs = x.copy()
    xs[b[-1] - 3] = x.max()             # just before the last bottom: a glitch to the top
    assert len(stroke_bottoms(xs)) == len(b) + 1     # the glitch makes a bottom
    xc, Fc, _, k = last_full_cycle(xs, F)
    assert N_CARD - 5 <= len(xc) <= N_CARD + 5


def test_scalar_and_setting_columns_are_not_signals(tmp_path):
    x, F, t = source_card()
    n = len(x)
    f = _write_table(tmp_path / "c.csv", ["Stroke Counter", "Peak Load (lb)", "Position (in)",
                                          "Load (lb)", "Power Factor"],
                     [[str(1000 + i // 50) for i in range(n)], np.full(n, 30000.0), x / IN,
                      F / LB, np.full(n, 0.8)])
    m = read_measured(f)
    _check_card(m, x, F)
    tp, P = source_power()
    g = _write_table(tmp_path / "p.csv", ["Cycle time (s)", "Time (s)", "Power factor",
                                          "Active power (kW)"],
                     [np.full(tp.size, 7.5), tp, np.full(tp.size, 0.8), P / 1e3])
    m = read_measured(g)
    np.testing.assert_allclose(m.power_W, P, rtol=1e-6)
    np.testing.assert_allclose(m.t_s, tp, atol=1e-9)


def test_json_nested_deeper(tmp_path):
    x, F, t = source_card()
    f = tmp_path / "c.json"
    f.write_text(json.dumps({"well": {"name": "Z", "spm": 8.0},
                             "data": {"cards": {"surface": {"position_in": list(x / IN),
                                                            "load_lb": list(F / LB)}}}}))
    m = read_measured(f)
    _check_card(m, x, F)
    assert m.meta["json_key"] == "data/cards/surface" and m.meta["spm"] == 8.0


def test_columns_option_says_which_is_which(tmp_path):
    from rodpump.measured import parse_columns

    x, F, t = source_card()
    f = _write_table(tmp_path / "c.csv", ["Kanal 1", "Kanal 2", "Kanal 3"],
                     [t, F / LB, x / IN])
    with pytest.raises(ParameterError, match="--columns position=1,load=2"):
        read_measured(f)
    m = read_measured(f, columns=parse_columns("position=3,load='Kanal 2'"))
    _check_card(m, x, F)
    assert m.meta["units_guessed"] == "in, lb"
    m = read_measured(f, columns=parse_columns("x=3,F=2,t=1"))
    np.testing.assert_allclose(m.t_s, t - t[0], atol=1e-6)
    g = _write_table(tmp_path / "h.txt", None, [F / LB, x / IN, t], delim=" ")
    _check_card(read_measured(g, columns={"position": 2, "load": 1}), x, F)
    for bad, msg in (("position", "not QUANTITY=COLUMN"), ("speed=2", "not one of"),
                     ("position=0", "start at 1")):
        with pytest.raises(ParameterError, match=msg):
            parse_columns(bad)
    with pytest.raises(ParameterError, match="has 3 columns"):
        read_measured(f, columns={"position": 7, "load": 2})
    with pytest.raises(ParameterError, match="no such column"):
        read_measured(f, columns={"position": "Kanal 9", "load": 2})
