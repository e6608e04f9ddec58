import pytest

from rodpump.errors import ParameterError
from rodpump.units import dimension_of, parse_quantity, to_field


@pytest.mark.parametrize("text, dim, si", [
    ("86 in", "m", 2.1844), ("7000 ft", "m", 2133.6), ("1.5 in", "m", 0.0381),
    ("100 psi", "Pa", 689475.7293168), ("6 SPM", "Hz", 0.1),
    ("300 bbl/d", "m3/s", 300 * 0.158987294928 / 86400),
    ("10 klb", "N", 44482.216152605), ("5 cP", "Pa*s", 0.005), ("2.5", None, 2.5),
])
def test_parse_quantity(text, dim, si):
    assert parse_quantity(text, "x", dim) == pytest.approx(si, rel=1e-12)


def test_round_trip_and_errors():
    assert to_field(parse_quantity("86 in", "x", "m"), "in") == pytest.approx(86.0)
    with pytest.raises(ParameterError, match="rods.length_m.*unknown unit"):
        parse_quantity("3 furlongs", "rods.length_m", "m")
    with pytest.raises(ParameterError, match="expected a m unit"):
        parse_quantity("3 psi", "a_m", "m")
    assert dimension_of("plunger_diameter_m") == "m"
    assert dimension_of("productivity_index_m3sPa") == "m3/s/Pa"


@pytest.mark.parametrize("text, dim, si", [
    # the spellings of field data sheets and well-analysis exports (the shared field well's
    # record, vendor CSVs): each against the unit's definition
    ("150 psig", "Pa", 150 * 6894.757293168),
    ("114.696 psia", "Pa", 100 * 6894.757293168 + (14.696 * 6894.757293168 - 101325.0)),
    ("300 bbl/day", "m3/s", 300 * 0.158987294928 / 86400),
    ("300 BPD", "m3/s", 300 * 0.158987294928 / 86400),
    ("20000 lbs", "N", 20000 * 0.45359237 * 9.80665),
    ("320000 in-lbs", "Nm", 320000 * 0.0254 * 0.45359237 * 9.80665),
    ("640 M in-lb", "Nm", 640e3 * 0.0254 * 0.45359237 * 9.80665),
    ("62.4 lb/ft3", "kg/m3", 62.4 * 0.45359237 / 0.3048 ** 3),
    ("86 inches", "m", 86 * 0.0254), ('86"', "m", 86 * 0.0254),
    ("7/8 in", "m", 0.875 * 0.0254), ("1 1/2 in", "m", 1.5 * 0.0254),
    ("1-1/2 in", "m", 1.5 * 0.0254), ("100 PSI", "Pa", 100 * 6894.757293168),
    ("313 Mcf/d", "m3/s", 313 * 1000 * 0.3048 ** 3 / 86400), ("6208 feet", "m", 6208 * 0.3048),
])
def test_field_spellings(text, dim, si):
    assert parse_quantity(text, "x", dim) == pytest.approx(si, rel=1e-12)


def test_field_spelling_errors_name_the_parameter():
    with pytest.raises(ParameterError, match="pump.x_m.*unknown unit"):
        parse_quantity("3 parsecs", "pump.x_m", "m")
    with pytest.raises(ParameterError, match="zero denominator"):
        parse_quantity("7/0 in", "rods.d_m", "m")
    with pytest.raises(ParameterError, match="expected a m unit"):
        parse_quantity("150 psia", "a_m", "m")


def test_display_and_field_columns():
    import numpy as np

    from rodpump.units import columns_in, display, display_unit, field_column

    assert display_unit("torque", "field") == "kin-lb"
    assert display(112.9848290276167, "torque", "field") == pytest.approx(1.0)
    assert display(np.array([0.0254, 0.0508]), "position", "field") == pytest.approx([1, 2])
    assert field_column("polished_rod_position_m") == ("polished_rod_position_in", 0.0254)
    assert field_column("fluid_level_depth_m") == ("fluid_level_depth_ft", 0.3048)
    assert field_column("t_s") is None
    c = columns_in({"load_N": [4.4482216152605], "t_s": [1.0]}, "field")
    assert c["load_lb"] == pytest.approx([1.0]) and c["t_s"] == [1.0]
    with pytest.raises(ParameterError, match="--units"):
        columns_in({}, "imperial")


def test_any_string_is_converted_or_refused_in_one_line():
    """hypothesis: whatever the text (fractions, quotes, field spellings, garbage), a
    finite SI number or a ParameterError naming the parameter, never another exception."""
    import math

    from hypothesis import given, settings
    from hypothesis import strategies as st

    from rodpump.units import _ALIASES, _UNITS

    units = sorted(set(_UNITS) | set(_ALIASES) | {"psia", "psig", '"'})
    num = st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                    st.integers(-10**6, 10**6).map(str),
                    st.tuples(st.integers(0, 9), st.integers(0, 99), st.integers(0, 99)).map(
                        lambda t: f"{t[0]} {t[1]}/{t[2]}"))
    text = st.one_of(st.text(max_size=24),
                     st.tuples(num, st.sampled_from(units), st.sampled_from(["", " "])).map(
                         lambda t: f"{t[0]}{t[2]}{t[1]}"))

    @settings(max_examples=300, deadline=None)
    @given(text, st.sampled_from([None, "m", "Pa", "N", "Nm", "m3/s", "kg/m3"]))
    def run(s, dim):
        try:
            v = parse_quantity(s, "wellbore.x_m", dim)
        except ParameterError as e:
            assert "wellbore.x_m" in str(e) and "\n" not in str(e)
        else:
            assert isinstance(v, float)
            assert math.isfinite(v)

    run()


def test_messages_in_field_units():
    """SI quantities in library messages rewritten by the units' definitions (1 lb =
    4.4482216152605 N, 1 ft = 0.3048 m, 1 psi = 6894.757293168 Pa, 1 kin-lb = 112.98 Nm)."""
    from rodpump.units import text_in

    msg = "load 4448.2216152605 N, level 304.8 m, 6.894757293168 MPa, 11.29848 kNm, 3 m/s"
    assert text_in(msg, "si") == msg
    out = text_in(msg, "field")
    assert out == "load 1000 lb, level 1000 ft, 1000 psi, 100 kin-lb, 3 m/s"
    with pytest.raises(ParameterError, match="--units"):
        text_in(msg, "imperial")


def test_message_quantities_convert_back_by_the_definitions():
    """Any SI load / depth / pressure / torque in a message comes out in lb / ft / psi /
    kin-lb, and the printed number times the unit's definition is the SI value (4 digits)."""
    import re

    from hypothesis import given, settings
    from hypothesis import strategies as st

    from rodpump.units import text_in

    defs = {"N": ("lb", 4.4482216152605), "m": ("ft", 0.3048),
            "Pa": ("psi", 6894.757293168), "Nm": ("kin-lb", 112.9848290276167)}

    @settings(max_examples=200, deadline=None)
    @given(st.floats(1e-2, 1e8), st.sampled_from(sorted(defs)))
    def check(v, u):
        out = text_in(f"value {v:.6g} {u}, more", "field")
        fu, f = defs[u]
        m = re.fullmatch(rf"value (\S+) {re.escape(fu)}, more", out)
        assert m, out
        got = float(m.group(1)) * f
        si = float(f"{v:.6g}")
        assert got == pytest.approx(si, rel=6e-4, abs=0.51 * f)

    check()


def test_table_in_converts_only_the_named_columns_in_field_units():
    """table_in: a named column times its factor (1 lb = 4.4482216152605 N, 1 bbl =
    0.158987294928 m3 by definition), renamed; None empty; other values as text; si as is."""
    from rodpump.units import table_in

    keys = ("when", "pprl_N", "production_m3d", "fillage", "note")
    rows = [{"when": 3, "pprl_N": 44482.216152605, "production_m3d": 0.158987294928 * 250,
             "fillage": 0.5, "note": None}]
    fields = {"pprl_N": ("pprl_lb", to_field(1.0, "lb")),
              "production_m3d": ("production_bbl_d", to_field(1.0, "bbl"))}
    head, cells = table_in(keys, rows, "field", fields, ".6g")
    assert head == ["when", "pprl_lb", "production_bbl_d", "fillage", "note"]
    assert cells == [["3", "10000", "250", "0.5", ""]]
    head, cells = table_in(keys, rows, "si", fields)
    assert head == list(keys) and cells == [["3", "4.448e+04", "39.75", "0.5", ""]]
    with pytest.raises(ParameterError, match="--units = 'metric'"):
        table_in(keys, rows, "metric", fields)
