"""Training the card model on a user's labelled field cards (rodpump.diagnosis.field_cards,
`diagnose train --field-cards`, `diagnose evaluate --field-cards --cv K`).

The "field" cards are made here, without any real data: three wells (the presets
seed-default, deep-tapered, shallow-light) simulated in three states each, every one
measured several times by the field sensor models (rodpump.states.measurement: load cell,
position sensor, sampling, start point), written as card files + labels.csv and as an
sktime .ts file (positions m, loads kN)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from rodpump.errors import ParameterError

STATES = ("normal", "rod_parting", "fluid_pound")
TRAIN_WELLS = ("seed-default", "deep-tapered")
HELD_OUT_WELL = "shallow-light"
PER_WELL = 6       # field measurements of each simulated well and state


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "rodpump.cli", "diagnose", *args],
                          capture_output=True, text=True)


@pytest.fixture(scope="module")
def wells():
    from rodpump.states.extra_wells import preset_sample

    return {(p, s): preset_sample(p, s, seed=3) for p in TRAIN_WELLS + (HELD_OUT_WELL,)
            for s in STATES}


def _cards(wells, presets, seed0):
    """(name, position [m], load [N], state) of PER_WELL measurements of each well."""
    from rodpump.diagnosis import data as D

    out = []
    for (p, s), row in wells.items():
        if p not in presets:
            continue
        for k in range(PER_WELL):
            m = D.remeasure(row, seed0 + 97 * k + 7 * STATES.index(s), extra_noise=False)
            out.append((f"{p}-{s}-{k}", np.asarray(m["meas_position_m"]),
                        np.asarray(m["meas_load_N"]), s))
    return out


def _write_folder(d, cards):
    d.mkdir(parents=True, exist_ok=True)
    lines = ["file,state"]
    for name, x, F, s in cards:
        np.savetxt(d / f"{name}.csv", np.column_stack([x, F]), delimiter=",",
                   header="position_m,load_N", comments="")
        lines.append(f"{name}.csv,{s}")
    (d / "labels.csv").write_text("\n".join(lines) + "\n")
    return d


def _ts_line(x, F, label):
    return (",".join(f"{v:.6g}" for v in x) + ":" + ",".join(f"{v / 1e3:.6g}" for v in F)
            + f":{label}")


def _write_ts(path, cards, label_of=lambda s: s, extra=()):
    head = ["#synthetic field cards", "@problemName synthetic", "@dimensions 2",
            "@classLabel true " + " ".join(sorted({label_of(s) for *_, s in cards})), "@data"]
    body = [_ts_line(x, F, label_of(s)) for _, x, F, s in cards]
    path.write_text("\n".join(head + body + list(extra)) + "\n")
    return path


@pytest.fixture(scope="module")
def field(tmp_path_factory, wells):
    d = tmp_path_factory.mktemp("field")
    train = _cards(wells, TRAIN_WELLS, 11)
    held = _cards(wells, (HELD_OUT_WELL,), 5000)
    upper = {"normal": "REGULAR_WORK", "rod_parting": "ROD_BROKEN",
             "fluid_pound": "LIQUID_NOT_ENOUGH"}
    return {"dir": _write_folder(d / "cards", train),
            "held_dir": _write_folder(d / "held", held),
            "ts": _write_ts(d / "cards.ts", train),
            "ts_field_names": _write_ts(d / "named.ts", train, upper.get),
            "train": train, "held": held, "tmp": d}


@pytest.fixture(scope="module")
def simset(tmp_path_factory, wells):
    """A small simulated set: the training wells' samples, two measurements each."""
    from rodpump.diagnosis import data as D

    rows = []
    for i, ((p, s), row) in enumerate(wells.items()):
        if p not in TRAIN_WELLS:
            continue
        for k in range(2):
            r = dict(row, well_id=i, sample_id=f"{p}/{s}/{k}")
            r.update(D.remeasure(row, 300 + k, extra_noise=False))
            rows.append(r)
    f = tmp_path_factory.mktemp("sim") / "sim.parquet"
    D.write_samples(rows, f)
    return f


def test_folder_and_ts_give_the_same_cards(field):
    from rodpump.diagnosis.field_cards import read_field_cards

    a = read_field_cards(field["dir"])
    b = read_field_cards(field["ts"])
    c = read_field_cards(field["ts_field_names"], label_map="FIELD_LABELS")
    n = len(field["train"])
    assert a.n == b.n == c.n == n and not a.refused
    assert list(a.y) == list(b.y) == list(c.y)
    assert a.counts() == {s: PER_WELL * len(TRAIN_WELLS) for s in STATES}
    # the same card rows, through the file reader and through the .ts reader (6 digits)
    assert np.allclose(a.X, b.X, atol=2e-3)
    # a LABEL=state map does the same as the builtin one
    d = read_field_cards(field["ts_field_names"], label_map="REGULAR_WORK=normal,ROD_BROKEN="
                         "rod_parting,LIQUID_NOT_ENOUGH=fluid_pound")
    assert list(d.y) == list(c.y) and d.sha256 == c.sha256 != b.sha256


def test_field_only_model_diagnoses_held_out_wells_and_names_its_training_data(field):
    from rodpump.diagnosis.api import diagnose
    from rodpump.diagnosis.field_cards import _sha256
    from rodpump.diagnosis.registry import load_model

    out = field["tmp"] / "field-only.json.gz"
    r = _cli("train", "--source", "card", "--field-cards", str(field["ts"]), "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert "trained on field cards: 36 field cards" in r.stdout
    m = load_model(out)
    assert sorted(m.classes) == sorted(STATES)
    md = m.metadata
    assert md["trained_on"] == "field cards" and md["training_set"] is None
    assert md["field_cards"]["n_cards"] == 36
    assert md["field_cards"]["sha256"] == _sha256(field["ts"]) == md["training_manifest_sha256"]
    # held-out well (another preset), its own measurements: better than chance (1/3)
    held = sorted(field["held_dir"].glob("*.csv"))
    held = [f for f in held if f.name != "labels.csv"]
    truth = {f"{n}.csv": s for n, _, _, s in field["held"]}
    ok, info = 0, None
    for f in held:
        d = diagnose(f, model=m)
        ok += d.best_state == truth[f.name]
        info = d.model
    assert ok / len(held) > 0.6, ok
    # every diagnosis names its model and its training data
    assert info["trained_on"] == "field cards"
    assert info["field_cards"] == {"source": str(field["ts"]), "sha256": _sha256(field["ts"]),
                                   "n_cards": 36}
    r = _cli("predict", str(held[0]), "--model", str(out))
    assert "trained on: field cards (36 labelled field cards" in r.stdout


def test_fine_tune_on_a_simulated_set_plus_field_cards(field, simset):
    from rodpump.diagnosis import data as D
    from rodpump.diagnosis.model import manifest_hash
    from rodpump.diagnosis.training import train

    lines = []
    m = train(simset, field["tmp"] / "ft.json.gz", source="card", field_cards=field["dir"],
              log=lines.append)
    md = m.metadata
    assert md["trained_on"] == "simulation + field cards"
    assert md["training_manifest_sha256"] == manifest_hash(D.load_samples(simset))
    assert md["training_set"] == str(simset)
    assert md["field_cards"]["n_cards"] == 36 and md["field_cards"]["labels"].endswith(
        "labels.csv")
    # default weight: a state's field cards weigh as much as its simulated samples (4 / 12)
    # -> at least 1 each
    assert md["field_cards"]["weight"] == {s: 1.0 for s in STATES}
    assert any("36 field cards (weight" in s for s in lines)
    m2 = train(simset, field["tmp"] / "ft2.json.gz", source="card", field_cards=field["ts"],
               field_weight=0.5)
    assert m2.metadata["field_cards"]["weight"] == 0.5


def test_class_weights_balance_field_cards_against_the_simulated_samples(field):
    from rodpump.diagnosis.field_cards import class_weights, read_field_cards

    fc = read_field_cards(field["ts"])
    y_sim = ["normal"] * 240 + ["rod_parting"] * 60
    w = class_weights(y_sim, fc)
    by = {s: set(w[fc.y == s]) for s in STATES}
    assert by == {"normal": {20.0}, "rod_parting": {5.0}, "fluid_pound": {1.0}}
    with pytest.raises(ParameterError, match="field_weight = -1"):
        class_weights(y_sim, fc, -1)


def test_cross_validation_never_trains_on_a_card_it_scores(field, monkeypatch):
    import rodpump.diagnosis.training as T
    from rodpump.diagnosis.field_cards import read_field_cards
    from rodpump.diagnosis.training import cross_validate

    fc = read_field_cards(field["ts"])
    seen = []
    real = T.fit_inputs

    def spy(sim, sub, *a, **k):
        seen.append(list(sub.ids))
        return real(sim, sub, *a, **k)

    monkeypatch.setattr(T, "fit_inputs", spy)
    res = cross_validate(fc, 3, seed=1)
    assert len(seen) == 3 and len(res["folds"]) == 3
    tests = [f["test"] for f in res["folds"]]
    for tr, te in zip(seen, tests, strict=True):
        assert not set(tr) & set(te)
        assert sorted(tr + te) == sorted(fc.ids)       # the other folds' cards, all of them
    assert sorted(sum(tests, [])) == sorted(fc.ids)    # each card scored once
    # stratified: every fold holds every state
    for te in tests:
        assert {fc.y[fc.ids.index(i)] for i in te} == set(STATES)
    assert res["n"] == 36 and res["accuracy"] > 0.5 and 0 < res["coverage"] <= 1
    assert set(res["recall"]) == set(STATES)


def test_cli_evaluate_cv_and_sim_only_model_on_the_cards(field, simset):
    ev = field["tmp"] / "ev"
    r = _cli("evaluate", "--field-cards", str(field["dir"]), "--cv", "3", "--data", str(simset),
             "--out", str(ev))
    assert r.returncode == 0, r.stderr
    assert "cross-validated" in r.stdout and "rod_parting" in r.stdout
    res = json.loads((ev / "metrics.json").read_text())
    assert res["cv"] == 3 and res["n_simulated_records"] == 12 and res["n"] == 36
    assert res["simulated_set"] == str(simset)
    # without --cv: a (sim-only) model scored on the cards
    r = _cli("evaluate", "--field-cards", str(field["ts"]), "--model", "builtin:card",
             "--out", str(field["tmp"] / "ev2"))
    assert r.returncode == 0, r.stderr
    res = json.loads((field["tmp"] / "ev2" / "metrics.json").read_text())
    assert res["model_name"] == "builtin:card" and res["n"] == 36


def _one_line_error(r, *parts):
    assert r.returncode == 2, (r.stdout, r.stderr)
    err = r.stderr.strip().splitlines()
    assert len([ln for ln in err if ln.startswith("rodpump: error")]) == 1, r.stderr
    line = err[-1]
    for p in parts:
        assert p in line, line


def test_bad_field_cards_each_give_one_clear_line(field):
    tmp = field["tmp"]
    d = tmp / "bad"
    cards = field["train"]
    _write_folder(d, cards)
    out = str(tmp / "x.json.gz")
    # an unknown label: refused, naming the row, the label and what is allowed
    lab = d / "labels-unknown.csv"
    lab.write_text((d / "labels.csv").read_text().replace(f"{cards[3][0]}.csv,{cards[3][3]}",
                                                          f"{cards[3][0]}.csv,PUMP_BROKE"))
    r = _cli("train", "--source", "card", "--field-cards", str(d), "--labels", str(lab),
             "--out", out)
    _one_line_error(r, "--field-cards", "labels-unknown.csv row 5", "'PUMP_BROKE'",
                    "not a state", "--label-map = 'FIELD_LABELS'")
    # a missing file: left out, one line naming it, counted; the rest trains
    lab = d / "labels-missing.csv"
    lab.write_text((d / "labels.csv").read_text() + "gone.csv,normal\n")
    r = _cli("train", "--source", "card", "--field-cards", str(d), "--labels", str(lab),
             "--out", out)
    assert r.returncode == 0, r.stderr
    assert "field card gone.csv: refused: does not exist" in r.stderr
    assert "1 of 37 field cards refused and left out" in r.stderr
    # a .ts row with mismatched lengths: left out, one line naming the line
    x, F = cards[0][1], cards[0][2]
    ts = _write_ts(tmp / "bad.ts", cards, extra=[_ts_line(x, F[:-3], "normal")])
    r = _cli("train", "--source", "card", "--field-cards", str(ts), "--out", out)
    assert r.returncode == 0, r.stderr
    n_line = 5 + len(cards) + 1
    assert (f"field card bad.ts line {n_line}: refused: has {x.size} positions and "
            f"{x.size - 3} loads") in r.stderr
    # a state with one card: refused, naming the state and the minimum
    one = [c for c in cards if c[3] != "fluid_pound"] + [c for c in cards
                                                          if c[3] == "fluid_pound"][:1]
    ts1 = _write_ts(tmp / "one.ts", one)
    r = _cli("train", "--source", "card", "--field-cards", str(ts1), "--out", out)
    _one_line_error(r, "--field-cards", "'fluid_pound' has 1 card;", "at least 2")
    r = _cli("evaluate", "--field-cards", str(field["ts"]), "--cv", "13", "--out",
             str(tmp / "ev3"))
    _one_line_error(r, "--cv = 13", "has 12 field cards", "at least 13")
    # an unknown label in a .ts file, and a bad --label-map
    ts2 = _write_ts(tmp / "named2.ts", cards,
                    lambda s: "REGULAR_WORK" if s == "normal" else s)
    r = _cli("train", "--source", "card", "--field-cards", str(ts2), "--out", out)
    _one_line_error(r, "named2.ts line 6", "'REGULAR_WORK' is not a state")
    r = _cli("train", "--source", "card", "--field-cards", str(ts2), "--label-map",
             "REGULAR_WORK=nope", "--out", out)
    _one_line_error(r, "--label-map = 'REGULAR_WORK=nope'")
    r = _cli("train", "--source", "card", "--field-cards", str(tmp / "nowhere"), "--out", out)
    _one_line_error(r, "--field-cards", "does not exist")
    r = _cli("train", "--source", "power", "--field-cards", str(ts), "--out", out)
    _one_line_error(r, "--field-cards: they train card models")
    r = _cli("train", "--source", "card", "--out", out)
    _one_line_error(r, "--data: give a labelled simulated set")
