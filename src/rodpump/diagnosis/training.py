"""Training and combining diagnosis models (what ``rodpump diagnose train | combine`` run).

    from rodpump.diagnosis.training import train, combine
    m = train("TRAIN_DIR", "power.json.gz", source="power", kind="cnn", augment=3)
    doc = combine("a.json.gz,builtin:power-all", "ens.json.gz", merge_states="pump")

Every refusal is a :class:`~rodpump.errors.ParameterError` of one line that names the
parameter of these functions (``kind = 'mlp' is not one of ...``); the CLI reports the same
line with its flags (``--kind = 'mlp' ...``).  scripts/train_builtin_models.py rebuilds the
shipped models through the CLI, i.e. through these functions.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from rodpump.errors import ParameterError

__all__ = ["GRIDS", "train", "combine", "inputs", "inputs_checked", "select_states",
           "merge_map", "check_source", "sim_inputs", "fit_inputs", "cross_validate"]

#: hyperparameter grids of ``grid`` (``--grid``)
GRIDS = {
    "quick": {"svm": {"C": [30.0], "gamma": ["scale"]},
              "gbm": {"learning_rate": [0.1]}},
    "full": {"svm": {"C": [3.0, 30.0, 300.0], "gamma": ["scale", 0.3, 0.03]},
             "gbm": {"learning_rate": [0.05, 0.15], "max_leaf_nodes": [15, 31]}},
}


def _as_param(e: ParameterError, flag: str, name: str) -> ParameterError:
    """A message of a helper that names a CLI flag (``--data = ...``), naming the parameter."""
    return ParameterError(str(e).replace(f"{flag} =", f"{name} =", 1))


def _load(path, name="data", trust_pickle=False):
    from rodpump.diagnosis import data as D

    try:
        return D.load_samples(path, trust_pickle=trust_pickle)
    except ParameterError as e:
        raise _as_param(e, "--data", name) from None


def check_source(source: str) -> str:
    """``source`` checked: ``power`` or ``card``."""
    if source not in ("power", "card"):
        raise ParameterError(f"source = {source!r} is not one of power, card")
    return source


def inputs(samples, source, measured=True):
    """``(X, y, wells)`` of a labelled set: feature rows of ``source``, states, well ids."""
    from rodpump.diagnosis import data as D

    X = (D.power_matrix(samples, measured=measured) if source == "power"
         else D.card_matrix(samples, measured=measured))
    return X, D.labels(samples), D.groups(samples)


def inputs_checked(samples, source, measured=True):
    """Like :func:`inputs`, leaving out (and listing) the records the input checks refuse
    (a training set may hold a few records no device would send, e.g. a card that does
    not close after an extreme sensor lag).  Returns ``(X, y, wells, refused)``."""
    from rodpump.diagnosis import data as D

    rows = [r.to_dict() if hasattr(r, "to_dict") else r for r in D._rows(samples)]
    X, keep, refused = [], [], []
    f = ((lambda r: D.power_matrix([r], measured=measured)[0]) if source == "power"
         else (lambda r: D.card_matrix([r], measured=measured)[0]))
    for i, r in enumerate(rows):
        try:
            X.append(f(r))
            keep.append(i)
        except ParameterError as e:
            refused.append(f"{r.get('sample_id', i)}: {e}")
    kept = [rows[i] for i in keep]
    if not kept:
        raise ParameterError(f"no record of the set passes the input checks (first: "
                             f"{refused[0] if refused else '-'})")
    return np.asarray(X), D.labels(kept), D.groups(kept), refused


def select_states(samples, states, what="states"):
    """Rows of ``samples`` whose state is in the comma-separated ``states`` (all if None);
    ``what`` names the parameter in the error."""
    from rodpump.diagnosis import data as D

    if not states:
        return samples
    want = [s.strip() for s in str(states).split(",") if s.strip()]
    y = D.labels(samples)
    have = set(map(str, y))
    bad = [s for s in want if s not in have]
    if bad:
        raise ParameterError(f"{what} = {bad[0]!r} has no sample in the set (states there: "
                             f"{', '.join(sorted(have))})")
    keep = np.isin(y.astype(str), want)
    if hasattr(samples, "iloc"):
        return samples.iloc[np.nonzero(keep)[0]].reset_index(drop=True)
    return [r for r, k in zip(samples, keep, strict=True) if k]


def merge_map(merge):
    """``merge_states``: None, a named mapping of :data:`model.MERGES` (``pump``), or
    ``FROM=TO,...`` (TO empty: left out), as a dict FROM -> TO (None: left out)."""
    from rodpump.diagnosis.model import MERGES
    from rodpump.states import list_states

    if merge is None:
        return None
    if merge in MERGES:
        return dict(MERGES[merge])
    known = {s.name for s in list_states()}
    out = {}
    for part in str(merge).split(","):
        a, eq, b = part.partition("=")
        a, b = a.strip(), b.strip()
        if not eq or a not in known or (b and b not in known):
            raise ParameterError(f"merge_states = {merge!r} is not {' or '.join(MERGES)} nor "
                                 "FROM=TO,... with states of `rodpump states` (TO empty: "
                                 "that state is not trained on)")
        out[a] = b or None
    return out


def _extra_samples(extra_data, states, trust_pickle=False):
    """``extra_data``: the samples of a further labelled set (of ``states``), or None."""
    from rodpump.diagnosis import data as D

    if extra_data is None:
        return None
    ex = select_states(_load(extra_data, "extra_data", trust_pickle), states,
                       "states (in extra_data)")
    ex = D.augmented(ex, 1)
    if not ex:
        raise ParameterError(f"extra_data = {str(extra_data)!r} has no sample of the "
                             "states trained")
    return ex


def _check_int(name, v, lo, hi):
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise ParameterError(f"{name} = {v!r} is outside the allowed range [{lo}, {hi}]")
    return v


def train(data, out, source="power", kind="svm", states=None, augment=1, signals="measured",
          grid="quick", min_coverage=0.9, seed=0, log=None, epochs=40, merge_states=None,
          extra_data=None, trust_pickle=False, field_cards=None, labels=None,
          label_map=None, field_weight=None):
    """Train a diagnosis model on the labelled set ``data`` and write it to ``out``.

    Parameters
    ----------
    data : path or None
        A dataset folder of ``rodpump dataset generate`` or a Parquet file of samples
        (:func:`rodpump.diagnosis.data.write_samples`); None: ``field_cards`` only.
    out : path
        Model file: ``.json.gz`` (compact, numpy-only) or ``.joblib`` (full; the compact
        file is written beside it).
    source : {"power", "card"}
        What the model diagnoses from: the motor power curve or the surface card.
    kind : {"svm", "gbm", "best", "cnn"}
        SVM (the dissertation's), gradient boosting, ``best`` (both; the higher
        cross-validated balanced accuracy by well is kept) or a 1-D CNN (power only; needs
        PyTorch to train).
    states : str, optional
        Comma-separated states to train on (default: all in the set).
    augment : int in [1, 20]
        Field measurements per sample: the set's own plus ``augment - 1`` more sensor
        realisations (needs ``signals="measured"`` when above 1).
    signals : {"measured", "true"}
        The sensor-model records of the set, or the simulator's curves.
    grid : {"quick", "full"}
        Hyperparameter grid (:data:`GRIDS`).
    min_coverage : float in [0, 1]
        The abstention threshold answers at least this share of the out-of-fold samples.
    seed : int
        Seed of the augmentation.
    log : callable, optional
        Receives progress lines.
    epochs : int in [2, 500]
        ``kind="cnn"``: training epochs.
    merge_states : str, optional
        Train on other labels: each sample of a state FROM is labelled TO (or left out),
        e.g. ``"pump"`` (:data:`model.PUMP_STATE_OF`): all states' samples as the nine
        common states the pump is in; or ``"FROM=TO,..."``.
    extra_data : path, optional
        A further labelled set (a dataset folder or a Parquet file of samples, e.g. the
        near-resonant wells of :func:`rodpump.states.extra_wells.fast_wells`) whose samples
        (of ``states``) join the training samples, augmented alike; its wells stay whole in
        the CV folds.
    trust_pickle : bool
        Also read ``data`` / ``extra_data`` that are pickles (refused otherwise: reading a
        pickle runs any code it holds).
    field_cards : path, optional
        ``source="card"``: a user's labelled field cards (a folder of card files with
        ``labels``, or an sktime ``.ts`` file; :func:`rodpump.diagnosis.field_cards.read_field_cards`),
        alone (``data`` None) or beside the simulated set ("fine-tune").  Each card is its
        own group in the CV folds; the metadata's ``field_cards`` names the source, its
        SHA-256 and the cards' count.
    labels, label_map : optional
        The labels CSV (``file,state``) of a folder; the label mapping (``FIELD_LABELS`` or
        ``LABEL=state,...``).
    field_weight : float, optional
        Sample weight of every field card (default: per state, that state's simulated
        samples over its field cards, so the field cards of a state weigh as much as its
        simulated samples; 1 without ``data``).

    Returns the fitted :class:`~rodpump.diagnosis.model.DiagnosticModel` (written to
    ``out``); with ``kind="best"`` the CV scores of the candidates are in its metadata."""
    from rodpump.diagnosis.model import save

    log = log or (lambda s: None)
    src = check_source(source)
    check_options(src, kind, augment, signals, grid, min_coverage, epochs)
    if data is None and field_cards is None:
        raise ParameterError("data: give a labelled simulated set, field_cards, or both")
    if field_cards is not None and src != "card":
        raise ParameterError(f"field_cards: they train card models (source = 'card'), "
                             f"not source = {src!r}")
    fc = None
    if field_cards is not None:
        from rodpump.diagnosis.field_cards import read_field_cards

        fc = read_field_cards(field_cards, labels, label_map, states, log=log)
    sim = (sim_inputs(data, src, states, augment, signals, seed, log, trust_pickle,
                      merge_states, extra_data) if data is not None else None)
    if sim is None:
        man = {"training_set": None, "training_options": {
            "states": states, "grid": grid, "seed": seed, "min_coverage": min_coverage}}
    else:
        man = sim[3]
    m = fit_inputs(sim, fc, src, kind, grid, min_coverage, field_weight, man, log,
                   epochs=epochs, seed=seed)
    out = Path(out)
    try:
        save(m, out)
        if out.suffix == ".joblib":
            save(m, out.with_suffix(".json.gz"))
    except OSError as e:
        raise ParameterError(f"out = {str(out)!r}: cannot write there ({e.strerror or e})") \
            from None
    return m


def check_options(src, kind, augment, signals, grid, min_coverage, epochs=40):
    """The options of :func:`train` checked (one line naming the parameter)."""
    if kind not in ("svm", "gbm", "best", "cnn"):
        raise ParameterError(f"kind = {kind!r} is not one of svm, gbm, best, cnn")
    if kind == "cnn":
        if src != "power":
            raise ParameterError(f"kind = 'cnn' diagnoses from power curves only, not "
                                 f"source = {src!r}")
        _check_int("epochs", epochs, 2, 500)
        from rodpump.diagnosis.cnn_train import _torch

        _torch()  # refuse before the (long) augmentation when PyTorch is missing
    _check_int("augment", augment, 1, 20)
    if signals not in ("measured", "true"):
        raise ParameterError(f"signals = {signals!r} is not one of measured, true")
    if grid not in GRIDS:
        raise ParameterError(f"grid = {grid!r} is not one of {', '.join(GRIDS)}")
    if not 0.0 <= min_coverage <= 1.0:
        raise ParameterError(f"min_coverage = {min_coverage} is outside the allowed range "
                             "[0, 1]")


def sim_inputs(data, src, states=None, augment=1, signals="measured", seed=0, log=None,
               trust_pickle=False, merge_states=None, extra_data=None):
    """``(X, y, wells, manifest)`` of the labelled simulated set ``data`` as :func:`train`
    trains on it (states selected, merged, augmented, ``extra_data`` added, records the
    input checks refuse left out); ``manifest``: the metadata naming the set."""
    from rodpump.diagnosis import data as D
    from rodpump.diagnosis.model import manifest_hash

    log = log or (lambda s: None)
    merge = merge_map(merge_states)
    samples = select_states(_load(data, "data", trust_pickle), states)
    if merge:
        y0 = D.labels(samples).astype(str)
        keep = np.array([merge.get(s, s) is not None for s in y0])
        if hasattr(samples, "iloc"):
            samples = samples.iloc[np.nonzero(keep)[0]].reset_index(drop=True)
            samples["state"] = [merge.get(s, s) for s in y0[keep]]
        else:
            samples = [dict(r, state=merge.get(str(r["state"]), str(r["state"])))
                       for r, k in zip(samples, keep, strict=True) if k]
        log(f"rodpump: merge_states: {len(samples)} samples kept as "
            f"{len(set(merge.get(s, s) for s in y0[keep]))} states, {int((~keep).sum())} "
            "left out")
    n_set = len(samples)
    extra = _extra_samples(extra_data, states, trust_pickle)
    if n_set < 10:
        raise ParameterError(f"data = {str(data)!r} has {n_set} samples; at least 10 are "
                             "needed to train")
    mh = manifest_hash(samples)
    measured = signals == "measured"
    if augment > 1:
        if not measured:
            raise ParameterError("augment > 1 adds sensor realisations: it needs "
                                 "signals = 'measured'")
        log(f"rodpump: {augment - 1} further field measurement(s) of each of {n_set} samples")
        samples = D.augmented(samples, augment, seed=seed, progress=log)
    if extra is not None:
        log(f"rodpump: {len(extra)} samples of extra_data {extra_data} added to the "
            "training samples")
        samples = (D.augmented(samples, 1) if augment <= 1 else samples) + \
            D.augmented(extra, augment, seed=seed + 1, progress=log)
    X, y, g, refused = inputs_checked(samples, src, measured)
    if refused:
        log(f"rodpump: {len(refused)} of {len(samples)} records refused by the input checks "
            f"and left out (first: {refused[0]})")
    man = {"training_set": str(data), "training_manifest_sha256": mh,
           "n_records": int(len(y)), "n_refused": len(refused), "refused": refused[:20],
           "n_set_samples": n_set,
           "training_options": {"states": states, "augment": augment, "signals": signals,
                                "seed": seed, "merge_states": merge,
                                "extra_data": None if extra is None else str(extra_data)}}
    if extra is not None:
        man["extra_data_manifest_sha256"] = manifest_hash(extra)
        man["extra_data_samples"] = len(extra)
    try:
        from rodpump.dataset import read_manifest

        dm = read_manifest(data)
        man["training_set_config"] = dm.get("config")
        man["training_set_physics_hash"] = dm.get("physics_hash")
    except (ParameterError, ImportError, OSError):
        pass
    return X, y, g, man


def fit_inputs(sim, fc, src, kind, grid, min_coverage, field_weight=None, man=None,
               log=None, epochs=40, seed=0):
    """The model :func:`train` fits on the simulated inputs ``sim`` (:func:`sim_inputs`, or
    None) and the field cards ``fc`` (:class:`~rodpump.diagnosis.field_cards.FieldCards`,
    or None), with the metadata ``man`` (plus ``field_cards`` and ``trained_on``)."""
    from rodpump.diagnosis.model import fit_model

    log = log or (lambda s: None)
    man = dict(man or {})
    opts = dict(man.get("training_options") or {})
    opts.update(grid=grid, min_coverage=min_coverage)
    w = None
    if fc is None:
        X, y, g = sim[0], sim[1], sim[2]
    else:
        from rodpump.diagnosis.field_cards import class_weights

        wf = class_weights(None if sim is None else sim[1], fc, field_weight)
        if sim is None:
            if len(fc.counts()) < 2:
                raise ParameterError(
                    f"field_cards = {fc.source!r}: the cards are all of one state "
                    f"({next(iter(fc.counts()))}, {fc.n} cards); a model needs cards of 2 states "
                    "or more (add cards of another state, or train beside a simulated set: "
                    "data)")
            X, y, g = fc.X, fc.y, fc.groups()
            w = None if field_weight is None else wf
            man["training_manifest_sha256"] = fc.sha256
        else:
            X = np.concatenate([sim[0], fc.X])
            y = np.concatenate([np.asarray(sim[1]).astype(str), fc.y])
            g = np.concatenate([np.asarray(sim[2]).astype(np.int64), fc.groups()])
            w = np.concatenate([np.ones(len(sim[1])), wf])
        fsum = fc.summary()
        fsum["weight"] = (float(field_weight) if field_weight is not None else
                          {s: float(wf[fc.y == s][0]) for s in fc.counts()})
        man["field_cards"] = fsum
        opts.update(field_cards=fc.source, field_weight=field_weight)
        log(f"rodpump: {fc.n} field cards (weight "
            + (f"{float(field_weight):g}" if field_weight is not None else
               ", ".join(f"{s} {v:.3g}" for s, v in fsum["weight"].items()))
            + ")" + ("" if sim is None else f" beside {len(sim[1])} simulated records"))
    man["training_options"] = opts
    man["trained_on"] = ("field cards" if sim is None else
                         "simulation + field cards" if fc is not None else "simulation")
    if sim is None:
        man["n_records"] = int(len(y))
    kinds = ("svm", "gbm") if kind == "best" else (kind,)
    log(f"rodpump: training {kind} {src} model(s) on {len(y)} records, "
        f"{len(np.unique(g))} wells/cards, {len(np.unique(y))} states")
    fitted = {}
    for k in kinds:
        fitted[k] = fit_model(X, y, g, source=src, kind=k, manifest=man, progress=log,
                              grid=GRIDS[grid].get(k), min_coverage=min_coverage,
                              cnn_options={"epochs": epochs, "seed": seed}, sample_weight=w)
        log(f"rodpump: {src} {k}: CV balanced accuracy by well "
            f"{fitted[k].metadata['cv_balanced_accuracy']:.3f}")
    win = max(fitted, key=lambda k: fitted[k].metadata["cv_balanced_accuracy"])
    m = fitted[win]
    if kind == "best":
        m.metadata["candidates"] = {k: {"cv_balanced_accuracy": v.metadata["cv_balanced_accuracy"],
                                        "hyperparameters": v.metadata["hyperparameters"],
                                        "fit_time_s": v.metadata["fit_time_s"]}
                                    for k, v in fitted.items()}
    return m


def cross_validate(fc, k: int = 5, data=None, states=None, field_weight=None,
                   kind="svm", grid="quick", min_coverage=0.9, seed=0, signals="measured",
                   augment=1, log=None, trust_pickle=False, sim=None) -> dict:
    """Stratified ``k``-fold cross-validation on the field cards ``fc``
    (:func:`rodpump.diagnosis.field_cards.read_field_cards`): each fold a model
    trained (as :func:`rodpump.diagnosis.training.train`) on the other folds' cards plus
    the simulated set ``data`` (if given), scored on the fold's cards.  Returns the
    :func:`rodpump.diagnosis.evaluate.metrics` of the pooled out-of-fold answers (accuracy,
    per-state recall, confusion, coverage) with ``folds`` (each fold's card ids, accuracy).
    ``sim``: the simulated inputs already built (:func:`~rodpump.diagnosis.training.sim_inputs`)
    instead of ``data``."""
    from sklearn.model_selection import StratifiedKFold

    from rodpump.diagnosis.evaluate import metrics
    from rodpump.diagnosis.model import UNCERTAIN

    log = log or (lambda s: None)
    _check_int("cv", k, 2, 50)
    few = {s: n for s, n in fc.counts().items() if n < k}
    if few:
        s, n = min(few.items(), key=lambda kv: kv[1])
        raise ParameterError(f"cv = {k}: state {s!r} has {n} field card"
                             f"{'s' if n != 1 else ''}; {k}-fold cross-validation needs at "
                             f"least {k} a state (lower cv, add cards, or leave it out with "
                             "states)")
    if sim is None and data is not None:
        sim = sim_inputs(data, "card", states, augment, signals, seed, log, trust_pickle)
    skf = StratifiedKFold(n_splits=k, shuffle=True, random_state=seed)
    P_all, pred_all, y_all, folds, classes_all = [], [], [], [], set()
    for i, (tr, te) in enumerate(skf.split(fc.X, fc.y)):
        assert not set(tr) & set(te)
        part = fc.subset(tr)
        try:
            m = fit_inputs(sim, part, "card", kind, grid, min_coverage, field_weight,
                           man={}, log=lambda s: None)
        except ParameterError as e:
            if not str(e).startswith("training set:"):
                raise
            raise ParameterError(
                f"cv = {k}: too few field cards a state for {k}-fold cross-validation: fold "
                f"{i + 1} trains on {', '.join(f'{s} {n}' for s, n in part.counts().items())}"
                ", too few for its model's own cross-validation by card (add cards, lower "
                "cv, or leave a state out with states)") from None
        P = m.predict_proba(fc.X[te])
        cls = list(m.classes)
        best = np.asarray(cls, dtype=object)[np.argmax(P, axis=1)].astype(str)
        pred = np.where(P.max(axis=1) >= m.threshold, best, UNCERTAIN)
        acc = float(np.mean(best == fc.y[te]))
        folds.append({"fold": i, "test": [fc.ids[j] for j in te], "n_train": int(len(tr)),
                      "n_test": int(len(te)), "accuracy": acc,
                      "threshold": float(m.threshold)})
        log(f"rodpump: fold {i + 1}/{k}: trained on {len(tr)} field cards"
            f"{'' if sim is None else f' + {len(sim[1])} simulated records'}, accuracy "
            f"{acc:.3f} on its {len(te)} held-out cards")
        classes_all |= set(cls)
        P_all.append((te, P, cls))
        pred_all.append(pred)
        y_all.append(fc.y[te])
    labels = sorted(set(fc.y) | classes_all)
    # probabilities on the union of the folds' classes (a fold may lack a simulated-only one)
    n = fc.n
    P = np.zeros((n, len(labels)))
    pred = np.empty(n, dtype=object)
    for (te, Pf, cls), pf in zip(P_all, pred_all, strict=True):
        for j, c in enumerate(cls):
            P[te, labels.index(c)] = Pf[:, j]
        pred[te] = pf
    res = metrics(fc.y, pred, labels, P, labels)
    res.update(cv=k, folds=folds, field_cards=fc.summary(), seed=seed,
               simulated_set=None if sim is None else str(sim[3].get("training_set")),
               n_simulated_records=None if sim is None else int(len(sim[1])),
               field_weight=("per state: simulated samples of the state / its field cards"
                             if field_weight is None and sim is not None else
                             (1.0 if field_weight is None else float(field_weight))))
    return res


def combine(models, out, merge_states=None, weights=None):
    """One model file (an ensemble) whose probabilities are the weighted mean of
    ``models``' (comma-separated model files or ``builtin:NAME``), each member's classes
    mapped by ``merge_states`` (as in :func:`train`) onto the first member's classes; the
    first member's features and abstention threshold.  ``weights``: comma-separated
    positive numbers, one a member (default: equal).  Returns the written document."""
    import time

    from rodpump import __version__
    from rodpump.diagnosis.api import resolve_model
    from rodpump.diagnosis.runtime import ensemble_dict, write_json

    specs = [m.strip() for m in str(models).split(",") if m.strip()]
    if len(specs) < 2:
        raise ParameterError(f"models = {models!r}: give at least two comma-separated "
                             "model files")
    if weights is None:
        w = [1.0] * len(specs)
    else:
        try:
            w = [float(v) for v in str(weights).split(",")]
        except ValueError:
            w = []
        if len(w) != len(specs) or not all(math.isfinite(v) and v > 0 for v in w):
            raise ParameterError(f"weights = {weights!r} is not {len(specs)} positive "
                                 "comma-separated numbers")
    merge = merge_map(merge_states) or {}
    docs, info = [], []
    for spec in specs:
        try:
            m = resolve_model(spec)
        except ParameterError as e:
            raise ParameterError(str(e).replace("--model = ", "models: ", 1)) from None
        d = m.d if hasattr(m, "d") else m.export_dict()
        if d.get("kind") == "ensemble":
            raise ParameterError(f"models: {spec!r} is itself an ensemble")
        docs.append(d)
        md = d.get("metadata", {})
        info.append({"model": str(spec), "kind": d["kind"], "classes": list(d["classes"]),
                     **{k: md.get(k) for k in ("cv_balanced_accuracy", "abstention",
                                               "training_manifest_sha256", "training_set",
                                               "training_options", "n_records", "n_wells",
                                               "validation_wells", "trained_utc")}})
    classes = list(docs[0]["classes"])
    for d, spec in zip(docs[1:], specs[1:], strict=True):
        bad = [c for c in d["classes"] if merge.get(c, c) is not None
               and merge.get(c, c) not in classes]
        if bad:
            raise ParameterError(f"models: {spec!r} knows {bad[0]!r}, which is not one of "
                                 f"the first model's states; map it with merge_states")
        if d["source"] != docs[0]["source"]:
            raise ParameterError(f"models: {spec!r} diagnoses from {d['source']}, the first "
                                 f"from {docs[0]['source']}")
    meta = {"members": info, "merge_states": merge, "weights": w,
            "threshold_from": specs[0], "package_version": __version__,
            "combined_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    doc = ensemble_dict([(d, wt, merge) for d, wt in zip(docs, w, strict=True)], classes,
                        metadata=meta)
    try:
        write_json(doc, out)
    except OSError as e:
        raise ParameterError(f"out = {str(out)!r}: cannot write there ({e.strerror or e})") \
            from None
    return doc
