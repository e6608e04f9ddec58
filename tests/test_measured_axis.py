"""An upside-down position axis (position falling on the upstroke: a sensor mounted the other
way, depth counted downwards) is told from a card with a time base and flipped, always with a
note; without a time base (the sample order may be reversed) the card is read as written."""

from __future__ import annotations

import numpy as np
import pytest

import test_measured_corpus as C  # noqa: E402  (the corpus writers)
from rodpump.measured import read_measured
from rodpump.measured.axis import FLIP_BELOW, upside_down, work_ratio

IN, LB = C.IN, C.LB


def test_work_ratio_closed_forms():
    # a rectangle card run clockwise in time: W = (F_hi - F_lo) * S exactly, the box's area
    n = 50
    top = np.linspace(0.0, 3.0, n)
    x = np.r_[top, top[::-1]]
    F = np.r_[np.full(n, 60e3), np.full(n, 40e3)]
    assert work_ratio(x, F) == pytest.approx(1.0, rel=1e-12)
    assert work_ratio(x[::-1], F[::-1]) == pytest.approx(-1.0, rel=1e-12)
    # an ellipse: area pi a b in a box 2a x 2b -> pi / 4, its sign the sense of traversal
    th = np.linspace(0, 2 * np.pi, 4000, endpoint=False)
    assert work_ratio(1 - np.cos(th), 5e4 + 1e4 * np.sin(th)) == pytest.approx(np.pi / 4,
                                                                             rel=1e-5)
    assert work_ratio(1 - np.cos(th), 5e4 - 1e4 * np.sin(th)) == pytest.approx(-np.pi / 4,
                                                                             rel=1e-5)
    assert np.isnan(work_ratio([1, 1, 1, 1], [2, 3, 4, 5]))       # no stroke


def test_upside_down_needs_a_time_order():
    x, F, t = C.source_card()
    down = x.max() - x
    assert upside_down(down, F, t)[0]
    assert not upside_down(x, F, t)[0]
    assert not upside_down(down, F, None)[0]                       # no time: no decision
    # the samples in reverse time order with their (decreasing) times: the card is right
    assert not upside_down(x[::-1], F[::-1], t[::-1])[0]
    assert upside_down(down[::-1], F[::-1], t[::-1])[0]


def test_upside_down_card_with_a_time_column_is_flipped_and_reported(tmp_path):
    x, F, t = C.source_card()
    f = C._write_table(tmp_path / "c.csv", ["Time (s)", "Depth (in)", "Load (lb)"],
                       [t, (x.max() - x) / IN, F / LB])
    m = read_measured(f, columns={"position": 2})
    C._check_card(m, x, F)
    assert m.meta["position_axis"].startswith("upside down")
    assert any("upside down" in s and "flipped" in s for s in m.meta["notes"])


def test_upside_down_record_of_several_strokes_gives_the_true_bottom_to_bottom_cycle(tmp_path):
    x, F, t = C.source_card(cycles=2.6, start=0.3)
    f = C._write_table(tmp_path / "c.csv", ["t_s", "position_m", "load_N"], [t, 3.0 - x, F])
    m = read_measured(f)
    assert m.meta["cycles_in_file"] >= 2 and "position_axis" in m.meta
    # flipped over the file's range [3 - max, 3 - min]: the card itself, shifted
    xs = x + (3.0 - x.max() - x.min())
    C._check_card(m, xs, F)
    assert m.position_m[0] == pytest.approx(xs.min(), abs=0.01)     # starts at a bottom
    assert C.N_CARD - 2 <= len(m.position_m) <= C.N_CARD + 2


def test_headerless_time_position_load_and_sample_numbers_count_as_a_time_base(tmp_path):
    x, F, t = C.source_card()
    f = C._write_table(tmp_path / "c.txt", None, [t, (x.max() - x) / IN, F / LB], delim="\t")
    m = read_measured(f)
    assert "position_axis" in m.meta and "in" in m.meta["units_guessed"]
    C._check_card(m, x, F)
    g = C._write_table(tmp_path / "s.csv", ["Sample", "Position (in)", "Load (lb)"],
                       [np.arange(len(x)).astype(float), (x.max() - x) / IN, F / LB],
                       pre=["Sample rate: 26.7 Hz"])
    m = read_measured(g)
    assert "position_axis" in m.meta
    C._check_card(m, x, F)


def test_without_a_time_base_the_card_is_read_as_written(tmp_path):
    x, F, _ = C.source_card()
    f = C._write_table(tmp_path / "c.csv", ["Position (in)", "Load (lb)"],
                       [(x.max() - x) / IN, F / LB])
    m = read_measured(f)
    C._check_card(m, x.max() - x, F)
    assert "position_axis" not in m.meta
    assert not any("upside down" in s for s in m.meta.get("notes", []))


def test_a_right_way_up_card_with_time_is_not_touched(tmp_path):
    x, F, t = C.source_card()
    f = C._write_table(tmp_path / "c.csv", ["Time (s)", "Position (in)", "Load (lb)"],
                       [t, x / IN, F / LB])
    m = read_measured(f)
    C._check_card(m, x, F)
    assert "position_axis" not in m.meta and "notes" not in m.meta


def test_a_thin_loop_slightly_anticlockwise_is_reported_but_not_flipped(tmp_path):
    # load nearly in phase with position (a near-zero-work card, e.g. a gas-locked pump),
    # lagging it a little (a delayed load channel, say): too little to call the axis upside down
    n = 200
    th = 2 * np.pi * np.arange(n) / n
    x = 1.3 * (1 - np.cos(th))
    F = 40e3 + 5e3 * (1 - np.cos(th - 0.06))
    t = np.arange(n) * 7.5 / n
    r = work_ratio(x, F)
    assert -FLIP_BELOW < r < 0
    f = C._write_table(tmp_path / "c.csv", ["t_s", "position_m", "load_N"], [t, x, F])
    m = read_measured(f)
    C._check_card(m, x, F)
    assert "position_axis" not in m.meta
    assert any(s.startswith("warning: in time order the card goes round anticlockwise")
               for s in m.meta["notes"])
