"""Diagnosis: features against hand calculations and invariances, the numpy runtime against
scikit-learn, Platt/pairwise coupling against closed forms, the motor card against the
simulator's true card, and the CLI with good and bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rodpump.diagnosis.features import (
    SEED_POWER_FEATURES,
    card_features,
    power_features,
    valve_points_absolute,
)
from rodpump.diagnosis.signals import card_cycle, card_scalars, power_cycle
from rodpump.errors import ParameterError


def synthetic_power(n=128, phase=0.0, peaks=(0.2, 0.7), valleys=(0.45, 0.95)):
    """Two Gaussian peaks and two dips on a periodic phase grid [W]."""
    x = (np.arange(n) / n + phase) % 1.0

    def bump(c, w, a):
        d = (x - c + 0.5) % 1.0 - 0.5
        return a * np.exp(-0.5 * (d / w) ** 2)

    return (10e3 + bump(peaks[0], 0.06, 8e3) + bump(peaks[1], 0.06, 6e3)
            - bump(valleys[0], 0.05, 6e3) - bump(valleys[1], 0.05, 4e3))


def test_valve_points_found_at_the_peaks_and_valleys_for_any_sampling_and_start():
    for n in (64, 128, 500):
        for phase in (0.0, 0.13, 0.61):
            p = synthetic_power(n, phase)[None, :]
            idx = valve_points_absolute(p, 6)[0] / n
            # absolute phases of SV close (global min), TV open, TV close, SV open
            got = (idx + phase) % 1.0
            want = np.array([0.45, 0.7, 0.95, 0.2])
            err = np.abs((got - want + 0.5) % 1.0 - 0.5)
            assert np.all(err < 0.03), (n, phase, got)


def test_seed_features_start_point_and_sampling_invariant_and_noise_robust():
    F0, names = power_features(synthetic_power(128)[None, :], ("seed",))
    assert names == list(SEED_POWER_FEATURES)
    for n, phase in ((128, 0.3), (300, 0.77), (90, 0.5)):
        F, _ = power_features(synthetic_power(n, phase)[None, :], ("seed",))
        assert np.allclose(F, F0, atol=0.02)
    rng = np.random.default_rng(1)
    pn = synthetic_power(128)[None, :] + rng.normal(0, 300, (1, 128))  # 2 % of range
    F, _ = power_features(pn, ("seed",))
    assert np.allclose(F, F0, atol=0.05)


def test_work_coefficients_hand_calculation():
    """w1..w4 (2.1)-(2.5) against a closed form: a power curve of three harmonics (kept whole
    by the 6-harmonic smoothing), its valve points found by the definitions of the features
    module on a fine grid of the formula, and the energies between them from the formula's
    antiderivative.  The four shares differ (0.29, 0.26, 0.21, 0.24), so a swapped or
    shifted segment fails; the error bound is one sample of the curve (p_max / N / W)."""
    c0, a, b = 2.0, {1: -0.3, 2: -1.0, 3: 0.15}, {1: 0.25, 2: 0.1, 3: 0.0}

    def p(x):
        return c0 + sum(a[k] * np.cos(2 * np.pi * k * x) + b[k] * np.sin(2 * np.pi * k * x)
                        for k in a)

    def energy(x):      # antiderivative of p
        return c0 * x + sum((a[k] * np.sin(2 * np.pi * k * x)
                             - b[k] * np.cos(2 * np.pi * k * x)) / (2 * np.pi * k) for k in a)

    xx = np.arange(400_000) / 400_000
    y = p(xx)
    x0 = xx[np.argmin(y)]                               # SV closes: the global minimum
    u = (xx - x0) % 1.0
    o = np.argsort(u)
    u, y = u[o], y[o]
    m2 = (u >= 0.25) & (u <= 0.75)
    x2 = u[m2][np.argmin(y[m2])]                        # TV closes: valley 0.25-0.75 later
    x1 = u[(u > 0) & (u < x2)][np.argmax(y[(u > 0) & (u < x2)])]    # TV opens
    x3 = u[u > x2][np.argmax(y[u > x2])]                # SV opens
    seg = np.array([0.0, x1, x2, x3, 1.0])
    e = energy(x0 + seg)
    want = np.diff(e) / (e[-1] - e[0])
    assert want == pytest.approx([0.2922, 0.2583, 0.2140, 0.2355], abs=1e-3)  # by hand
    for n, tol in ((400, 5e-3), (2000, 1e-3)):
        F, names = power_features(p(np.arange(n) / n)[None, :], ("seed",), k_smooth=6)
        assert names[3:7] == ["w1", "w2", "w3", "w4"]
        assert F[0, 3:7] == pytest.approx(want, abs=tol)


def test_power_cycle_from_several_cycles_and_crank_angle():
    T = 9.6
    t = np.arange(0, 3 * T, 0.02)
    p = np.interp((t / T) % 1.0, np.arange(128) / 128, synthetic_power(128), period=1.0)
    one = power_cycle(t, p)
    ref = synthetic_power(128)
    # the record's last period starts at t_end - T: compare up to a circular shift
    c = np.array([np.corrcoef(np.roll(one, k), ref)[0, 1] for k in range(128)])
    assert c.max() > 0.995
    ang = 2 * np.pi * t / T
    a = power_cycle(t, p, ang)
    assert np.corrcoef(a, ref)[0, 1] > 0.99 or max(
        np.corrcoef(np.roll(a, k), ref)[0, 1] for k in range(128)) > 0.995


@pytest.mark.parametrize("bad, msg", [
    (dict(t_s=[0, 1, 2], power_W=[1, 2, 3]), "at least 16"),
    (dict(t_s=np.arange(50.0), power_W=np.ones(50)), "constant"),
    (dict(t_s=np.arange(50.0), power_W=np.arange(50.0)), "does not close"),
    (dict(t_s=np.arange(50.0), power_W=np.sin(np.arange(50.0)),
          crank_angle_rad=np.linspace(0, 3, 50)), "no full cycle"),
    (dict(t_s=np.arange(50.0), power_W=np.arange(49.0)), "different lengths"),
    (dict(t_s=np.arange(50.0), power_W=np.r_[np.inf, np.ones(49)]), "infinite"),
])
def test_power_cycle_refuses_malformed_input(bad, msg):
    with pytest.raises(ParameterError, match=msg):
        power_cycle(**bad)


def synthetic_card(n=200, phase=0):
    """Normal-like card: rectangle with slanted pick-up/release, traversed clockwise in time."""
    s = (np.arange(n) / n + phase) % 1.0
    x = 0.5 - 0.5 * np.cos(2 * np.pi * s)             # position, bottom at s = 0
    up = s < 0.5
    y = np.where(up, 1.0 - np.exp(-s / 0.04), np.exp(-(s - 0.5) / 0.04))
    return 2.5 * x + 0.3, 40e3 + 30e3 * y + 800 * np.sin(2 * np.pi * 7 * s)


def test_card_features_invariant_to_translation_scale_start_direction_and_sampling():
    x, y = synthetic_card(200)
    F0, names = card_features(card_cycle(x, y)[None], card_scalars(x, y)[None],
                              ("profile", "fourier", "physics"))
    variants = [
        (x * 39.37 + 5.0, y / 4.448 - 100.0),       # other units and offsets
        synthetic_card(200, 0.37),                   # started elsewhere
        (x[::-1], y[::-1]),                          # traversed the other way
        synthetic_card(100, 0.1),                    # fewer samples
        synthetic_card(250, 0.8),
    ]
    for xv, yv in variants:
        F, _ = card_features(card_cycle(xv, yv)[None], None, ("profile", "fourier", "physics"))
        assert np.allclose(F, F0, atol=0.06), np.max(np.abs(F - F0))


def test_card_physics_features_measure_the_shape():
    # full rectangle: area close to 1 in normalised units, flat lines
    s = np.linspace(0, 1, 400, endpoint=False)
    x = np.interp(s, [0, .05, .5, .55, 1], [0, 0, 1, 1, 0])
    y = np.interp(s, [0, .05, .5, .55, 1], [0, 1, 1, 0, 0])
    F, names = card_features(card_cycle(x, y)[None], None, ("physics",))
    f = dict(zip(names, F[0], strict=True))
    assert f["area"] == pytest.approx(1.0, abs=0.03)
    assert abs(f["upper_slope"]) < 0.02 and abs(f["lower_slope"]) < 0.02
    # fluid pound: load stays high on the downstroke until 40 % of the stroke remains
    y2 = np.interp(s, [0, .05, .5, .8, .82, 1], [0, 1, 1, 1, 0, 0])
    x2 = np.interp(s, [0, .05, .5, .8, .82, 1], [0, 0, 1, .4, .4, 0])
    F, _ = card_features(card_cycle(x2, y2)[None], None, ("physics",))
    f2 = dict(zip(names, F[0], strict=True))
    assert f2["drop_position"] == pytest.approx(0.4, abs=0.07)
    assert f2["area"] == pytest.approx(0.6 + 0.4 * 0.0, abs=0.05) or f2["area"] < f["area"]


@pytest.mark.parametrize("x, y, msg", [
    (np.arange(5.0), np.arange(5.0), "at least 16"),
    (np.ones(40), np.arange(40.0), "no stroke"),
    (np.arange(40.0), np.ones(40), "no load variation"),
    (np.linspace(0, 1, 40), np.linspace(0, 1, 40), "does not close"),
])
def test_card_cycle_refuses_malformed_cards(x, y, msg):
    with pytest.raises(ParameterError, match=msg):
        card_cycle(x, y)


# ---------------------------------------------------------------------------
# probabilities and the numpy runtime
# ---------------------------------------------------------------------------

def test_platt_fit_recovers_a_known_sigmoid():
    from rodpump.diagnosis.svm import _platt

    rng = np.random.default_rng(0)
    f = rng.normal(0, 2, 20000)
    A, B = -1.5, 0.4
    p = 1 / (1 + np.exp(A * f + B))
    t = (rng.uniform(size=f.size) < p).astype(float)
    a, b = _platt(f, t)
    assert a == pytest.approx(A, rel=0.05)
    assert b == pytest.approx(B, abs=0.05)


def test_pairwise_coupling_recovers_consistent_probabilities():
    from rodpump.diagnosis.coupling import multiclass_probability

    p = np.array([[0.5, 0.3, 0.15, 0.05], [0.1, 0.2, 0.3, 0.4]])
    r = p[:, :, None] / (p[:, :, None] + p[:, None, :])
    assert np.allclose(multiclass_probability(r), p, atol=1e-9)


def _toy_set(n_per=30, seed=0):
    rng = np.random.default_rng(seed)
    X, y, g = [], [], []
    shapes = {"a": ((0.2, 0.7), (0.45, 0.95)), "b": ((0.35, 0.6), (0.5, 0.95)),
              "c": ((0.2, 0.6), (0.4, 0.85))}
    for k, (pk, vl) in shapes.items():
        for i in range(n_per):
            jit = rng.normal(0, 0.02, 2)
            X.append(synthetic_power(128, rng.uniform(), tuple(np.add(pk, jit)), vl)
                     + rng.normal(0, 200, 128))
            y.append(k)
            g.append(i % 6)
    return np.asarray(X), np.asarray(y, dtype=object), np.asarray(g)


@pytest.mark.parametrize("kind", ["svm", "gbm"])
def test_compact_export_evaluates_like_the_sklearn_pipeline(kind, tmp_path):
    from rodpump.diagnosis.model import fit_model, save
    from rodpump.diagnosis.registry import load_model as load

    X, y, g = _toy_set()
    grid = {"C": [10.0]} if kind == "svm" else {"learning_rate": [0.1]}
    m = fit_model(X, y, g, source="power", kind=kind, grid=grid, cv_folds=3)
    assert m.metadata["cv_balanced_accuracy"] > 0.6  # well above chance (1/3)
    save(m, tmp_path / "m.json.gz")
    c = load(tmp_path / "m.json.gz")
    P1 = m.predict_proba(X)
    P2 = c.predict_proba(X)
    assert np.allclose(P1, P2, atol=1e-5)
    assert c.metadata["package_version"] and c.metadata["features"] == m.feature_names
    assert np.allclose(P2.sum(axis=1), 1.0)


def test_runtime_needs_numpy_only(tmp_path):
    from rodpump.diagnosis.model import fit_model

    X, y, g = _toy_set(12)
    m = fit_model(X, y, g, source="power", kind="svm", grid={"C": [10.0]}, cv_folds=3)
    m.export(tmp_path / "m.json")
    np.save(tmp_path / "X.npy", X[:5])
    code = (
        "import sys; sys.modules['sklearn'] = None; sys.modules['scipy'] = None\n"
        "import numpy as np\n"
        "from rodpump.diagnosis.runtime import CompactModel\n"
        f"m = CompactModel.load({str(tmp_path / 'm.json')!r})\n"
        f"print(list(m.predict(np.load({str(tmp_path / 'X.npy')!r}))))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == str(list(m.predict(X[:5], abstain=False)))


def test_abstention_threshold_reaches_target_precision():
    from rodpump.diagnosis.model import choose_threshold

    rng = np.random.default_rng(3)
    n = 1000
    conf = rng.uniform(0.34, 1.0, n)
    correct = rng.uniform(size=n) < conf          # calibrated: P(correct) = confidence
    P = np.zeros((n, 3))
    P[:, 0] = conf
    P[:, 1] = 1 - conf
    y = np.where(correct, "a", "b")
    thr, cov, acc = choose_threshold(P, y, ["a", "b", "c"], 0.9)
    kept = conf >= thr
    assert np.mean(correct[kept]) >= 0.9 - 1e-9
    assert cov == pytest.approx(kept.mean(), abs=2e-3)
    assert 0.1 < cov < 0.9
    # a minimum coverage overrides the precision target: exactly that share is answered
    thr, cov, acc = choose_threshold(P, y, ["a", "b", "c"], 0.9, min_coverage=0.95)
    kept = P.max(axis=1) >= thr
    assert kept.mean() == pytest.approx(0.95, abs=2e-3) and cov == pytest.approx(0.95, abs=2e-3)
    best = np.where(P[:, 0] >= P[:, 1], "a", "b")
    assert acc == pytest.approx(np.mean((best == y)[kept]), abs=1e-9)


def test_power_features_bispectrum_and_events_invariant_to_the_record_start():
    from rodpump.diagnosis.features import BISPECTRUM_PAIRS

    p = synthetic_power(128)
    F0, names = power_features(p[None, :], ("bispectrum", "events"))
    F1, _ = power_features(np.roll(p, 37)[None, :], ("bispectrum", "events"))
    assert len(names) == 2 * len(BISPECTRUM_PAIRS) + 8
    np.testing.assert_allclose(F1, F0, atol=1e-9)
    # hand check of one bispectrum term: B(1,1) = P1^2 conj(P2) / r^3
    P = np.fft.rfft(p)
    r = np.sqrt(np.mean(np.abs(P[1:9]) ** 2))
    b = P[1] * P[1] * np.conj(P[2]) / r ** 3
    i = names.index("x_bis11_re")
    assert F0[0, i] == pytest.approx(b.real) and F0[0, i + 1] == pytest.approx(b.imag)
    # events: a curve with one sharp fall in the second half has its steepest fall there
    x = np.arange(128) / 128
    q = 1.0 + 0.3 * np.sin(2 * np.pi * x) - 0.8 / (1 + np.exp(-(x - 0.8) / 0.01))
    F, nm = power_features(q[None, :], ("events",))
    fall = F[0, nm.index("x_up_fall_slope")]
    assert fall < -5.0      # a drop of most of the range within a few % of the cycle


def test_remeasure_draws_field_records_of_the_true_curves():
    from rodpump.diagnosis import data as D

    t = np.arange(200) * 0.03
    x = 1.5 * (1 - np.cos(2 * np.pi * t / 6.0))
    F = 40e3 + 20e3 * (np.sin(2 * np.pi * t / 6.0) > 0)
    row = {"sample_id": "s", "well_id": 3, "state": "normal", "t_s": t,
           "power_W": 10e3 + 5e3 * np.sin(2 * np.pi * t / 6.0), "position_m": x, "load_N": F,
           "params": json.dumps({"motor": {"rated_power_W": 30e3}})}
    a, b = D.remeasure(row, 1), D.remeasure(row, 2)
    for m in (a, b):
        assert 100 <= len(m["meas_position_m"]) <= 250
        assert m["well_id"] == 3 and m["state"] == "normal"
        # the measured card is the true card within the sensors' errors (stroke, load levels)
        assert np.ptp(m["meas_position_m"]) == pytest.approx(3.0, rel=0.1)
        assert np.percentile(m["meas_load_N"], 90) == pytest.approx(60e3, rel=0.05)
        assert m["meas_power_t_s"][-1] <= 6.0 and np.all(np.diff(m["meas_power_t_s"]) > 0)
    assert not np.array_equal(a["meas_load_N"][:100], b["meas_load_N"][:100])
    rows = D.augmented([row], 3, seed=1)
    assert len(rows) == 3 and rows[0] is not rows[1]
    assert D.card_matrix(rows, measured=True).shape == (3, 514)   # contour, smoothed, ratios


# ---------------------------------------------------------------------------
# motor card (4.26)-(4.30)
# ---------------------------------------------------------------------------

@pytest.fixture(scope="module")
def seed_run():
    import rodpump

    p = rodpump.load_preset("seed-default")
    return p, rodpump.simulate(p).last_cycle


def test_motor_card_matches_the_simulated_card(seed_run):
    from rodpump.diagnosis.motor_card import surface_card_from_motor

    p, c = seed_run
    F = c["polished_rod_load_N"]
    x = c["polished_rod_position_m"]
    rng = np.ptp(F)
    errs = {}
    for method in ("seed", "dynamic"):
        mc = surface_card_from_motor(c["t_s"], c["motor_torque_Nm"], c["motor_speed_rad_s"], p,
                                     method=method)
        assert np.max(np.abs(mc.position_m - x)) < 0.005 * np.ptp(x)
        errs[method] = np.sqrt(np.mean((mc.load_N - F)[mc.valid] ** 2)) / rng
    # (4.29) neglects inertia: a few % of the load range; with the inertia terms the
    # torque balance is the simulator's own, so only integration/TF errors remain
    assert errs["seed"] < 0.05
    assert errs["dynamic"] < 0.015
    assert errs["dynamic"] < errs["seed"]


def test_motor_card_refuses_bad_records(seed_run):
    from rodpump.diagnosis.motor_card import surface_card_from_motor

    p, c = seed_run
    with pytest.raises(ParameterError, match="positive"):
        surface_card_from_motor(c["t_s"], c["motor_torque_Nm"], -c["motor_speed_rad_s"], p)
    with pytest.raises(ParameterError, match="method"):
        surface_card_from_motor(c["t_s"], c["motor_torque_Nm"], c["motor_speed_rad_s"], p,
                                method="magic")


# ---------------------------------------------------------------------------
# CLI
# ---------------------------------------------------------------------------

def _cli(*args):
    return subprocess.run([sys.executable, "-m", "rodpump.cli", "diagnose", *args],
                          capture_output=True, text=True)


def _refused(capsys, *args):
    """``rodpump diagnose ARGS`` through the command line's own function in this process (a
    refusal needs no interpreter of its own; the answers are run as processes): an object
    with the ``returncode`` and ``stderr`` of the run."""
    from types import SimpleNamespace

    from rodpump.cli import main

    capsys.readouterr()
    try:
        rc = main(["diagnose", *args])
    except SystemExit as e:
        rc = e.code
    return SimpleNamespace(returncode=rc, stderr=capsys.readouterr().err)


@pytest.fixture(scope="module")
def inputs(tmp_path_factory, seed_run):
    d = tmp_path_factory.mktemp("diag")
    _, c = seed_run
    t = c["t_s"] - c["t_s"][0]
    np.savetxt(d / "power.csv", np.column_stack([t, c["motor_active_power_W"]]), delimiter=",",
               header="t_s,power_W", comments="")
    np.savetxt(d / "card.csv", np.column_stack([c["polished_rod_position_m"],
                                                c["polished_rod_load_N"]]),
               delimiter=",", header="position_m,load_N", comments="")
    np.savetxt(d / "card_in_lb.csv", np.column_stack([c["polished_rod_position_m"] / 0.0254,
                                                      c["polished_rod_load_N"] / 4.4482216152605]),
               delimiter=",")
    (d / "bad.csv").write_text("t_s,power_W\n0,1\n1,abc\n")
    (d / "empty.csv").write_text("")
    (d / "cols.csv").write_text("a,b\n1,2\n3,4\n")
    (d / "few.csv").write_text("t_s,power_W\n0,1\n1,2\n2,3\n")
    (d / "header.csv").write_text("t_s,power_W\n")
    (d / "ragged.csv").write_text("t_s,power_W\n0,1\n1\n2,3\n")
    tt = np.linspace(0.0, 5.0, 60)
    np.savetxt(d / "inf.csv", np.column_stack([tt, np.where(tt > 2, np.inf, 1e4)]),
               delimiter=",", header="t_s,power_W", comments="")
    np.savetxt(d / "flat.csv", np.column_stack([tt, np.full(tt.size, 5e3)]), delimiter=",",
               header="t_s,power_W", comments="")
    np.savetxt(d / "open_card.csv", np.column_stack([tt, 1e4 * tt]), delimiter=",",
               header="position_m,load_N", comments="")
    (d / "binary.csv").write_bytes(bytes(range(256)))
    return d


def test_cli_predict_with_builtin_models(inputs):
    r = _cli("predict", "--json", str(inputs / "power.csv"), str(inputs / "card.csv"))
    assert r.returncode == 0, r.stderr
    lines = [json.loads(s) for s in r.stdout.splitlines()]
    assert [o["file"] for o in lines] == [str(inputs / "power.csv"), str(inputs / "card.csv")]
    for o in lines:
        assert o["state"] in list(o["probabilities"]) + ["uncertain"]
        assert sum(o["probabilities"].values()) == pytest.approx(1.0, abs=1e-6)
    assert set(SEED_POWER_FEATURES) <= set(lines[0]["features"])
    # the same card in inches and pounds gives the same answer
    r2 = _cli("predict", "--json", "--source", "card", "--units", "field",
              str(inputs / "card_in_lb.csv"))
    assert r2.returncode == 0, r2.stderr
    o2 = json.loads(r2.stdout)
    assert o2["best_state"] == lines[1]["best_state"]
    assert o2["probabilities"][o2["best_state"]] == pytest.approx(
        lines[1]["probabilities"][o2["best_state"]], abs=0.02)


@pytest.mark.parametrize("name, msg", [
    ("bad.csv", "is not a number"), ("empty.csv", "is empty"), ("cols.csv", "cannot find the"),
    ("few.csv", "at least 16"), ("missing.csv", "does not exist"),
    ("header.csv", "no rows of numbers"), ("ragged.csv", "line 3"), ("inf.csv", "infinite values"),
    ("flat.csv", "constant"), ("open_card.csv", "does not close"),
    ("binary.csv", "not a text")])
def test_cli_predict_malformed_input_one_line(inputs, capsys, name, msg):
    r = _refused(capsys, "predict", str(inputs / name))
    assert r.returncode == 2
    assert msg in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert "Traceback" not in r.stderr
    assert name in r.stderr      # the line names the file


def test_cli_predict_plot(inputs, tmp_path):
    r = _cli("predict", "--plot", str(tmp_path), str(inputs / "power.csv"))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "power-diagnosis.png").stat().st_size > 1000


def test_cli_train_and_evaluate(tmp_path, capsys):
    from rodpump.diagnosis.data import write_samples

    X, y, g = _toy_set(10)
    samples = [{"sample_id": i, "well_id": int(g[i]), "state": str(y[i]),
                "t_s": np.arange(128) * 0.05, "power_W": X[i]} for i in range(len(y))]
    write_samples(samples, tmp_path / "set.parquet")
    r = _cli("train", "--data", str(tmp_path / "set.parquet"), "--out", str(tmp_path / "m.json.gz"))
    assert r.returncode == 0, r.stderr
    r = _cli("evaluate", "--model", str(tmp_path / "m.json.gz"), "--data",
             str(tmp_path / "set.parquet"), "--out", str(tmp_path / "ev"))
    assert r.returncode == 0, r.stderr
    m = json.loads((tmp_path / "ev" / "metrics.json").read_text())
    assert {"accuracy", "macro_recall", "recall", "confusion"} <= set(m)
    assert m["accuracy"] > 0.8
    assert (tmp_path / "ev" / "confusion.png").stat().st_size > 1000
    r = _refused(capsys, "evaluate", "--model", str(tmp_path / "nope.json"), "--data",
                 str(tmp_path / "set.parquet"))
    assert r.returncode == 2 and "does not exist" in r.stderr
    # one record the input checks refuse (a flat power curve) is left out and listed; the
    # others are still scored (it used to abort the whole evaluation)
    samples[3] = dict(samples[3], power_W=np.full(128, 5000.0))
    write_samples(samples, tmp_path / "bad.parquet")
    r = _cli("evaluate", "--model", str(tmp_path / "m.json.gz"), "--data",
             str(tmp_path / "bad.parquet"), "--out", str(tmp_path / "ev2"))
    assert r.returncode == 0, r.stderr
    m2 = json.loads((tmp_path / "ev2" / "metrics.json").read_text())
    assert m2["n_refused_by_input_checks"] == 1 and m2["n"] == len(samples) - 1
    assert "refused by the input checks" in r.stderr


def test_model_of_another_feature_version_is_refused(tmp_path):
    import gzip

    from rodpump.diagnosis.api import builtin_model_path
    from rodpump.diagnosis.runtime import CompactModel

    d = json.loads(gzip.decompress(builtin_model_path("power").read_bytes()))
    d["feature_version"] = -1
    with pytest.raises(ParameterError, match="retrain"):
        CompactModel(d)
    (tmp_path / "junk.json").write_text("{not json")
    with pytest.raises(ParameterError, match="not a rodpump diagnosis model"):
        CompactModel.load(tmp_path / "junk.json")


@pytest.mark.slow
def test_cli_train_end_to_end_on_a_generated_set(tmp_path, capsys):
    """`rodpump dataset generate` -> `rodpump diagnose train --data DIR` -> evaluate, on
    the measured (sensor-model) records, with augmentation and a state filter."""
    d = tmp_path / "set"
    r = subprocess.run([sys.executable, "-m", "rodpump.cli", "dataset", "generate", "--n", "24",
                        "--out", str(d), "--seed", "5", "--per-well", "3", "--workers", "1",
                        "--states", "normal,rod_parting,hitting_top", "--quiet"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    r = _cli("train", "--data", str(d), "--out", str(tmp_path / "c.json.gz"), "--source", "card",
             "--augment", "2", "--states", "normal,rod_parting")
    assert r.returncode == 0, r.stderr
    from rodpump.diagnosis.registry import load_model as load

    m = load(tmp_path / "c.json.gz")
    assert m.classes == ["normal", "rod_parting"]
    assert m.metadata["training_options"]["augment"] == 2
    assert m.metadata["training_set_config"]["seed"] == 5
    r = _cli("evaluate", "--model", str(tmp_path / "c.json.gz"), "--data", str(d), "--out",
             str(tmp_path / "ev"))
    assert r.returncode == 0, r.stderr
    ev = json.loads((tmp_path / "ev" / "metrics.json").read_text())
    # hitting_top is not a class of the model: left out and counted
    assert ev["n_left_out_unknown_states"] > 0 and set(ev["recall"]) == {"normal", "rod_parting"}
    # a parted string is unmistakable on a card (a thin band at the weight of the rods above)
    assert ev["recall"]["rod_parting"] == 1.0
    for bad, msg in ((["--augment", "0"], "--augment = 0 is outside the allowed range [1, 20]"),
                     (["--kind", "mlp"], "--kind = 'mlp'"),
                     (["--states", "nope"], "--states = 'nope'"),
                     (["--kind", "cnn", "--source", "card"], "power curves only")):
        r = _refused(capsys, "train", "--data", str(d), "--out", str(tmp_path / "x.json.gz"),
                     *bad)
        assert r.returncode == 2 and msg in r.stderr and len(r.stderr.strip().splitlines()) == 1
    # the power CNN end to end (training needs PyTorch; the trained model runs with numpy)
    try:
        import torch  # noqa: F401
    except ImportError:
        return
    r = _cli("train", "--data", str(d), "--out", str(tmp_path / "p.json.gz"), "--kind", "cnn",
             "--epochs", "3", "--augment", "2")
    assert r.returncode == 0, r.stderr
    pm = load(tmp_path / "p.json.gz")
    assert pm.kind == "cnn" and pm.classes == ["hitting_top", "normal", "rod_parting"]
    assert pm.metadata["training_set_config"]["seed"] == 5
    r = _cli("evaluate", "--model", str(tmp_path / "p.json.gz"), "--data", str(d), "--out",
             str(tmp_path / "evp"))
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "evp" / "metrics.json").read_text())["n"] > 0


PRESET_CASES = [(p, s) for p in ("seed-default", "shallow-light", "deep-tapered",
                                  "seed-overbalanced")
                for s in ("normal", "fluid_pound", "travelling_valve_leak", "rod_parting")]


@pytest.fixture(scope="module")
def preset_rows():
    from rodpump.states.extra_wells import preset_sample

    return {(p, s): preset_sample(p, s, seed=7) for p, s in PRESET_CASES}


def _heldout_recall(name, model):
    """Per-state recall of a shipped model on the held-out wells (docs/diagnosis/heldout-*,
    written by scripts/train_builtin_models.py with the model; abstentions count as
    errors)."""
    m = json.loads((Path(__file__).resolve().parents[1] / "docs" / "diagnosis" / name
                    / "metrics.json").read_text())
    assert sorted(m["model"]["classes"]) == sorted(model.classes), "stale held-out report"
    return m["recall"]


def _error_budget(p_wrong, q=0.999) -> int:
    """The ``q``-quantile of the number of wrong answers when case ``i`` is wrong with
    probability ``p_wrong[i]`` independently (Poisson-binomial distribution)."""
    dist = np.array([1.0])
    for p in p_wrong:
        dist = np.convolve(dist, [1.0 - p, p])
    return int(np.searchsorted(np.cumsum(dist), q))


@pytest.mark.slow
def test_builtin_models_diagnose_the_presets(preset_rows):
    """What a new user tries first: each preset, normal and faulty, simulated, measured by
    field sensors and diagnosed by the built-in models.  The presets are not in the
    training set (that is the random population only), so this checks that the models read
    these designed wells about as well as they read held-out population wells: the number
    wrong must stay within the 99.9 % quantile of what the models' held-out recall of each
    state predicts."""
    from rodpump.diagnosis import data as D
    from rodpump.diagnosis.api import builtin_model, diagnose_rows

    card, power = builtin_model("card"), builtin_model("power")
    rc, rp = _heldout_recall("heldout-card", card), _heldout_recall("heldout-power", power)
    wrong_card, wrong_power = [], []
    for (p, s), row in preset_rows.items():
        dc = diagnose_rows(card, D.card_matrix([row], measured=True))[0]
        dp = diagnose_rows(power, D.power_matrix([row], measured=True))[0]
        if dc.state != s:
            wrong_card.append(f"{p}/{s}: card {dc.state} ({dc.best_state} {dc.confidence:.2f})")
        if dp.state != s:
            wrong_power.append(f"{p}/{s}: power {dp.state} ({dp.best_state} "
                               f"{dp.confidence:.2f})")
    states = [s for _, s in preset_rows]
    budget_card = _error_budget([1.0 - rc[s] for s in states])
    budget_power = _error_budget([1.0 - rp[s] for s in states])
    assert len(wrong_card) <= budget_card, (budget_card, wrong_card)
    assert len(wrong_power) <= budget_power, (budget_power, wrong_power)
    # the new user's first try: seed-default as shipped is most probably normal on its card
    # (it may abstain: the presets are not in the training population)
    row = preset_rows[("seed-default", "normal")]
    assert diagnose_rows(card, D.card_matrix([row], measured=True))[0].best_state == "normal"
    # ... and answered so (not "uncertain") by the shipped card model
    assert not any(w.startswith("seed-default/normal") for w in wrong_card), wrong_card
