"""The built-in models and how a user chooses them: the default power model answers the nine
common pump states (as the card model), the 18-state CNN is ``--model builtin:power-all``,
bad choices get one line, the answer says which model gave it, ``--merge-states`` trains on
the common states the pump is in, and a wattmeter that clips reverse power is answered."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rodpump.diagnosis.api import BUILTIN_MODELS, builtin_model, predict, prepare, resolve_model
from rodpump.diagnosis.model import COMMON_STATES, PUMP_STATE_OF
from rodpump.errors import ParameterError
from rodpump.states import list_states


def _cli(*args, stdin=None):
    return subprocess.run([sys.executable, "-m", "rodpump.cli", "diagnose", *args],
                          capture_output=True, text=True, input=stdin)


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
def seed_power(tmp_path_factory):
    """seed-default's normal power curve (what `rodpump simulate` writes), as t_s, power_W."""
    import rodpump

    c = rodpump.simulate(rodpump.load_preset("seed-default")).last_cycle
    return c["t_s"] - c["t_s"][0], np.asarray(c["motor_active_power_W"], float)


def test_builtin_power_model_knows_the_nine_common_states_and_power_all_knows_all():
    m9, m18, card = builtin_model("power"), builtin_model(name="power-all"), builtin_model("card")
    assert set(m9.classes) == set(COMMON_STATES) == set(card.classes)
    assert set(m18.classes) == {s.name for s in list_states()}
    # the default: the mean of a nine-state CNN and the 18-state CNN summed into nine
    assert m9.kind == "ensemble" and m18.kind == "cnn"
    assert [cm.kind for cm, _, _ in m9.members] == ["cnn", "cnn"]
    assert set(m9.members[1][0].classes) == set(m18.classes)
    assert resolve_model("builtin:power-all") is m18 and resolve_model(None, "power") is m9
    for name, b in BUILTIN_MODELS.items():     # every shipped model resolves by its name
        m = resolve_model("builtin:" + name)
        assert m is builtin_model(name=name) and m.label == "builtin:" + name
        assert m.registry_source == b.source and b.file.endswith(".json.gz")
    # the nine-state CNN was trained on the pump states of all 18 (--merge-states pump):
    # every state is common, mapped to a common state, or left out
    merge = m9.metadata["members"][0]["training_options"]["merge_states"]
    assert merge == PUMP_STATE_OF == m9.metadata["merge_states"]
    assert all(v is None or v in COMMON_STATES for v in merge.values())
    # both CNNs were trained on the same set (the same manifest)
    h = [mm["training_manifest_sha256"] for mm in m9.metadata["members"]]
    assert h[1] == m18.metadata["training_manifest_sha256"]


def test_predict_says_which_model_answered(seed_power):
    t, p = seed_power
    d = predict(t_s=t, power_W=p)
    m = builtin_model("power")
    assert {k: d.model[k] for k in ("name", "kind", "n_states", "source")} == {
        "name": "builtin:power", "kind": "ensemble", "n_states": 9, "source": "power"}
    # the metadata every answer carries: classes, features, training set, package version
    assert d.model["classes"] == list(m.classes) and d.model["features"] == list(m.feature_names)
    members = [mm["training_manifest_sha256"] for mm in m.metadata["members"]]
    assert d.model["training_manifest_sha256"].split(",") == list(dict.fromkeys(members))
    assert d.model["package_version"] == m.metadata["package_version"]
    assert set(d.probabilities) == set(COMMON_STATES)
    d18 = predict(t_s=t, power_W=p, model="builtin:power-all")
    assert d18.model["name"] == "builtin:power-all" and len(d18.probabilities) == 18
    assert sum(d18.probabilities.values()) == pytest.approx(1.0, abs=1e-9)


def test_cli_predict_default_and_power_all(seed_power, tmp_path, capsys):
    t, p = seed_power
    f = tmp_path / "power.csv"
    np.savetxt(f, np.column_stack([t, p]), delimiter=",", header="t_s,power_W", comments="")
    r = _cli("predict", "--json", str(f))
    assert r.returncode == 0, r.stderr
    o = json.loads(r.stdout)
    assert o["file"] == str(f) and o["state"] in list(COMMON_STATES) + ["uncertain"]
    assert set(o["probabilities"]) == set(COMMON_STATES)
    assert o["model"]["name"] == "builtin:power" and o["model"]["n_states"] == 9
    r = _cli("predict", "--model", "builtin:power-all", str(f))
    assert r.returncode == 0, r.stderr
    assert "model: builtin:power-all (cnn, 18 states)" in r.stdout
    # a card record with a power model: one line
    card = tmp_path / "card.csv"
    x = np.linspace(0, 2 * np.pi, 120, endpoint=False)
    np.savetxt(card, np.column_stack([1 - np.cos(x), 3e4 + 2e4 * np.sin(x)]), delimiter=",",
               header="position_m,load_N", comments="")
    r = _refused(capsys, "predict", "--model", "builtin:power-all", str(card))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert "power" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.parametrize("bad", ["builtin:power-18", "builtin:"])
def test_cli_bad_builtin_model_is_one_line(bad, seed_power, tmp_path, capsys):
    t, p = seed_power
    f = tmp_path / "power.csv"
    np.savetxt(f, np.column_stack([t, p]), delimiter=",", header="t_s,power_W", comments="")
    for cmd in (("predict", str(f)), ("evaluate", "--data", str(tmp_path))):
        r = _refused(capsys, *cmd[:1], "--model", bad, *cmd[1:])
        assert r.returncode == 2, r.stderr
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in r.stderr
        assert f"--model = {bad!r} is not a built-in model" in lines[0]
        assert "builtin:power-all" in lines[0]


@settings(max_examples=60, deadline=None)
@given(st.text(min_size=0, max_size=20))
def test_any_unknown_builtin_name_is_refused_with_its_name(name):
    if name in BUILTIN_MODELS:
        return
    with pytest.raises(ParameterError) as e:
        resolve_model("builtin:" + name)
    msg = str(e.value)
    assert "\n" not in msg and repr("builtin:" + name) in msg and "builtin:power" in msg


def _toy_set_file(path):
    """Three states with distinct synthetic power curves, real state names."""
    rng = np.random.default_rng(0)
    x = np.arange(128) / 128
    shapes = {"normal": (0.2, 0.7), "tubing_leak": (0.22, 0.68), "rod_parting": (0.4, 0.55)}
    rows = []
    for k, (a, b) in shapes.items():
        for i in range(24):
            s = rng.uniform()
            p = (1e4 + 8e3 * np.exp(-0.5 * (((x + s - a) % 1 - 0.5) / 0.06) ** 2)
                 + 6e3 * np.exp(-0.5 * (((x + s - b) % 1 - 0.5) / 0.06) ** 2)
                 + rng.normal(0, 150, 128))
            rows.append({"sample_id": f"{k}{i}", "well_id": i % 8, "state": k,
                         "t_s": x * 8.0, "power_W": p})
    from rodpump.diagnosis.data import write_samples

    write_samples(rows, path)


def test_train_merge_states_pump_relabels_and_bad_values_are_one_line(tmp_path, capsys):
    from rodpump.diagnosis.registry import load_model as load

    _toy_set_file(tmp_path / "set.parquet")
    r = _cli("train", "--data", str(tmp_path / "set.parquet"), "--out", str(tmp_path / "m.json.gz"),
             "--merge-states", "pump")
    assert r.returncode == 0, r.stderr
    m = load(tmp_path / "m.json.gz")
    assert sorted(m.classes) == ["normal", "rod_parting"]      # tubing leak -> normal
    assert m.metadata["counts"]["normal"] == 48
    r = _cli("train", "--data", str(tmp_path / "set.parquet"), "--out", str(tmp_path / "m2.json.gz"),
             "--merge-states", "tubing_leak=")                 # left out
    assert r.returncode == 0, r.stderr
    assert load(tmp_path / "m2.json.gz").metadata["counts"] == {"normal": 24, "rod_parting": 24}
    for bad in ("pumps", "tubing_leak=normall", "foo=normal", "normal"):
        r = _refused(capsys, "train", "--data", str(tmp_path / "set.parquet"), "--out",
                     str(tmp_path / "x.json.gz"), "--merge-states", bad)
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert f"--merge-states = {bad!r}" in r.stderr and "Traceback" not in r.stderr
    r = _refused(capsys, "train", "--data", str(tmp_path / "set.parquet"), "--out",
                 str(tmp_path / "x.json.gz"), "--states", "normal,gas_lock")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert "--states = 'gas_lock' has no sample in the set" in r.stderr


@pytest.mark.parametrize("meter", ["clipped", "abs", "kW"])
def test_a_wattmeter_that_clips_or_rectifies_reverse_power_is_accepted_and_answered(
        meter, seed_power, tmp_path):
    """Many field meters do not register reverse power (the regenerating part of the cycle
    reads 0) or log |P|, or log kW: the curve is read, diagnosed, and answered with a state
    of the model (not refused, no NaN)."""
    t, p = seed_power
    assert p.min() < 0                          # seed-default regenerates near the dead centres
    q = {"clipped": np.maximum(p, 0.0), "abs": np.abs(p), "kW": p / 1e3}[meter]
    f = tmp_path / f"{meter}.csv"
    head = "t_s,power_kW" if meter == "kW" else "t_s,power_W"
    np.savetxt(f, np.column_stack([t, q]), delimiter=",", header=head, comments="")
    r = _cli("predict", "--json", str(f))
    assert r.returncode == 0, r.stderr
    o = json.loads(r.stdout)
    assert o["best_state"] in COMMON_STATES and np.isfinite(o["confidence"])
    assert sum(o["probabilities"].values()) == pytest.approx(1.0, abs=1e-6)
    if meter == "kW":     # the unit is read from the header: the same answer as in W
        ref = predict(t_s=t, power_W=p)
        assert o["probabilities"] == pytest.approx(ref.probabilities, abs=1e-6)


def test_cli_combine_makes_an_ensemble_and_refuses_bad_members(tmp_path, seed_power, capsys):
    """`diagnose combine`: the 18-state CNN with itself is the same model; summed into the
    nine pump states by the pump map it sums the probabilities; bad members are one line."""
    from rodpump.diagnosis.runtime import CompactModel

    out = tmp_path / "e.json.gz"
    r = _cli("combine", "--models", "builtin:power-all,builtin:power-all", "--out", str(out))
    assert r.returncode == 0, r.stderr
    t, p = seed_power
    X = prepare("power", t_s=t, power_W=p)
    m18, e = builtin_model(name="power-all"), CompactModel.load(out)
    assert np.allclose(e.predict_proba_rows(X), m18.predict_proba_rows(X), atol=1e-12)
    # the nine-state default's first member with the 18-state CNN summed into nine
    nine = builtin_model("power").members[0][0]
    p9 = tmp_path / "nine.json.gz"
    from rodpump.diagnosis.runtime import write_json

    write_json(nine.d, p9)
    r = _cli("combine", "--models", f"{p9},builtin:power-all", "--merge-states", "pump",
             "--weights", "1,3", "--out", str(out))
    assert r.returncode == 0, r.stderr
    e = CompactModel.load(out)
    P18 = dict(zip(m18.classes, m18.predict_proba_rows(X)[0], strict=True))
    keep = {c: v for c, v in P18.items() if PUMP_STATE_OF.get(c, c) is not None}
    s = sum(keep.values())
    summed = {c: sum(v for k, v in keep.items() if PUMP_STATE_OF.get(k, k) == c) / s
              for c in nine.classes}
    P9 = dict(zip(nine.classes, nine.predict_proba_rows(X)[0], strict=True))
    want = np.array([0.25 * P9[c] + 0.75 * summed[c] for c in e.classes])
    assert np.allclose(e.predict_proba_rows(X)[0], want, atol=1e-9)
    for models, extra, msg in (
            ("builtin:power-all", [], "give at least two"),
            (f"{tmp_path / 'none.json'},builtin:power-all", [], "--models: "),
            ("builtin:power,builtin:power-all", [], "is itself an ensemble"),
            (f"{p9},builtin:power-all", [], "map it with --merge-states"),
            ("builtin:power-all,builtin:card", ["--merge-states", "pump"], "diagnoses from card"),
            (f"{p9},builtin:power-all", ["--merge-states", "pump", "--weights", "1,-1"],
             "--weights = '1,-1'")):
        r = _refused(capsys, "combine", "--models", models, *extra, "--out",
                     str(tmp_path / "x.json.gz"))
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert msg in r.stderr and "Traceback" not in r.stderr
