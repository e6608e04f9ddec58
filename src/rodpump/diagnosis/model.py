"""Diagnostic models: the seed's SVM (section 2.5.2) and a gradient boosting model, as
scikit-learn Pipelines, with cross-validated hyperparameters (folds grouped by well),
calibrated probabilities, abstention, metadata and the compact numpy export.

* ``kind="svm"``: features -> StandardScaler -> ``SVC(kernel="rbf")`` (soft margin, C;
  one-vs-one, as 2.5.2), C and gamma by ``GridSearchCV`` over ``GroupKFold`` by well;
  probabilities by Platt scaling on internal cross-validation and pairwise coupling (libsvm).
* ``kind="gbm"``: features -> ``HistGradientBoostingClassifier`` (log-loss, so its
  probabilities are a proper estimate), learning rate by the same grouped CV.
* ``kind="cnn"`` (power curves only): a small 1-D CNN on the resampled cycle whose head
  also sees the standardised power features (:mod:`rodpump.diagnosis.cnn`), trained with
  PyTorch (:mod:`rodpump.diagnosis.cnn_train`, optional), run with numpy; the epoch, the
  temperature and the abstention threshold are chosen on 15 % of the training WELLS held
  out of the fit.

Abstention: a diagnosis whose highest probability is below ``threshold`` is answered
``"uncertain"``.  The threshold is chosen on out-of-fold predictions (grouped by well) as the
smallest one that brings the accuracy of the answered samples to ``target_precision``
(default 0.97), and the coverage it gives is stored.
"""

from __future__ import annotations

import hashlib
import json
import time

import numpy as np

from rodpump.diagnosis.features import CARD_GROUPS, POWER_GROUPS
from rodpump.diagnosis.runtime import (
    FEATURE_VERSION,
    FORMAT,
    FORMAT_VERSION,
    CompactModel,
    write_json,
)
from rodpump.errors import ParameterError
from rodpump.states import COMMON_STATES  # noqa: F401  (the nine common pump states)

UNCERTAIN = "uncertain"


#: ``--merge-states pump``: each other state of :func:`rodpump.states.list_states` as the
#: common state the PUMP is in (training labels of a nine-state model):
#: tubing leak, unanchored tubing and over/under-counterbalance leave the pump working
#: normally (a hole above it, a stretching barrel, a surface imbalance) -> normal; a worn
#: pump slips past the plunger on the upstroke as a leaking travelling valve does (orifice vs
#: laminar clearance flow) -> travelling_valve_leak; a gas lock is gas interference carried
#: to the end (the chamber never reaches the discharge pressure) -> gas_interference.
#: Heavy oil and a sticking plunger (friction, valves and fillage as normal) and a flowing
#: well (both valves open, no pump action) are none of the nine: their samples are left out.
PUMP_STATE_OF = {"tubing_leak": "normal", "unanchored_tubing": "normal",
                 "over_counterbalanced": "normal", "under_counterbalanced": "normal",
                 "worn_pump": "travelling_valve_leak", "gas_lock": "gas_interference",
                 "heavy_oil": None, "sticking_plunger": None, "flowing_well": None}
MERGES = {"pump": PUMP_STATE_OF}


def _pipeline(source, kind, groups, params=None):
    from sklearn.ensemble import HistGradientBoostingClassifier
    from sklearn.pipeline import Pipeline
    from sklearn.preprocessing import StandardScaler

    from rodpump.diagnosis.svm import CalibratedSVC
    from rodpump.diagnosis.transformers import CardFeatures, PowerCurveFeatures

    if source == "known_well":  # the power curve against its well's reference (9k)
        from rodpump.diagnosis.transformers import KnownWellFeatures

        ft = KnownWellFeatures(groups)
    else:
        ft = PowerCurveFeatures(groups) if source == "power" else CardFeatures(groups)
    params = params or {}
    if kind == "svm":
        clf = CalibratedSVC(C=params.get("C", 30.0), gamma=params.get("gamma", "scale"))
        return Pipeline([("features", ft), ("scale", StandardScaler()), ("clf", clf)])
    if kind == "gbm":
        clf = HistGradientBoostingClassifier(
            learning_rate=params.get("learning_rate", 0.1), max_iter=params.get("max_iter", 150),
            max_leaf_nodes=params.get("max_leaf_nodes", 15), l2_regularization=1.0,
            early_stopping=False, random_state=0)
        return Pipeline([("features", ft), ("clf", clf)])
    raise ParameterError(f"--kind = {kind!r} is not one of svm, gbm, cnn")


def labels_with_abstention(P, classes, threshold: float, abstain: bool = True):
    """The most probable class of each row of ``P``, or ``UNCERTAIN`` where its
    probability is below ``threshold`` (when ``abstain``)."""
    lab = np.asarray(classes, dtype=object)[np.argmax(P, axis=1)]
    if abstain:
        lab = np.where(P.max(axis=1) >= threshold, lab, UNCERTAIN)
    return lab


class _one_thread:
    """OpenMP/BLAS limited to one thread: on a shared machine the histogram gradient
    boosting is many times slower with oversubscribed threads than on one core.  Also
    silences scikit-learn's warning that a fold grouped by well lacks a rare class (the
    folds must keep wells apart; the warning is expected and says nothing to the user)."""

    def __enter__(self):
        import warnings

        from threadpoolctl import threadpool_limits

        self._w = warnings.catch_warnings()
        self._w.__enter__()
        warnings.filterwarnings("ignore", message="Number of classes in training fold")
        warnings.filterwarnings("ignore", message="The least populated class")
        self._t = threadpool_limits(1)
        self._t.__enter__()
        return self

    def __exit__(self, *exc):
        self._t.__exit__(*exc)
        self._w.__exit__(*exc)
        return False


def default_groups(source):
    if source == "known_well":
        from rodpump.diagnosis.features_known_well import KNOWN_WELL_GROUPS

        return KNOWN_WELL_GROUPS
    return POWER_GROUPS if source == "power" else CARD_GROUPS


def manifest_hash(samples) -> str:
    """SHA-256 over the sample ids, labels and wells of a training set (order-free)."""
    from rodpump.diagnosis import data as D

    ids = []
    for r in D._rows(samples):
        ids.append(f"{r.get('sample_id', '')}|{r.get('well_id', '')}|{r.get('state', '')}")
    h = hashlib.sha256("\n".join(sorted(ids)).encode()).hexdigest()
    return h


class DiagnosticModel:
    """A fitted diagnosis model (Pipeline + classes + abstention threshold + metadata)."""

    def __init__(self, source, kind, pipeline, threshold=0.0, metadata=None):
        self.source = source
        self.kind = kind
        self.pipeline = pipeline
        self.threshold = float(threshold)
        self.metadata = dict(metadata or {})

    @property
    def classes(self):
        return [str(c) for c in self.pipeline.classes_]

    @property
    def feature_names(self):
        return [str(n) for n in self.pipeline.named_steps["features"].get_feature_names_out()]

    @property
    def groups(self):
        return tuple(self.pipeline.named_steps["features"].groups)

    def predict_proba(self, X):
        return self.pipeline.predict_proba(X)

    def predict(self, X, abstain: bool = True):
        return labels_with_abstention(self.predict_proba(X), self.classes, self.threshold,
                                      abstain)

    # -- compact export
    def export_dict(self) -> dict:
        clf = self.pipeline.named_steps["clf"]
        nf = len(self.feature_names)
        d = {"format": FORMAT, "format_version": FORMAT_VERSION,
             "feature_version": FEATURE_VERSION, "source": self.source,
             "kind": self.kind, "classes": self.classes, "feature_names": self.feature_names,
             "feature_groups": list(self.groups), "threshold": self.threshold,
             "metadata": self.metadata}
        if self.kind == "svm":
            sc = self.pipeline.named_steps["scale"]
            d["scaler_mean"] = sc.mean_.tolist()
            d["scaler_scale"] = sc.scale_.tolist()
            svc = clf.svc_
            d["svm"] = {
                "support_vectors": np.round(svc.support_vectors_, 7).tolist(),
                "dual_coef": svc.dual_coef_.tolist(), "intercept": svc.intercept_.tolist(),
                "n_support": svc.n_support_.tolist(), "gamma": float(svc._gamma),
                "probA": clf.probA_.tolist(), "probB": clf.probB_.tolist()}
        else:
            d["scaler_mean"] = [0.0] * nf
            d["scaler_scale"] = [1.0] * nf
            base = np.asarray(clf._baseline_prediction, float).reshape(-1)
            trees = []
            for it in clf._predictors:
                for c, pred in enumerate(it):
                    nd = pred.nodes
                    trees.append({
                        "class": c, "feature": nd["feature_idx"].tolist(),
                        "threshold": nd["num_threshold"].tolist(),
                        "left": nd["left"].tolist(), "right": nd["right"].tolist(),
                        "leaf": nd["is_leaf"].astype(int).tolist(),
                        "value": np.round(nd["value"], 8).tolist(),
                        "missing_left": nd["missing_go_to_left"].astype(int).tolist(),
                        "depth": int(nd["depth"].max())})
            d["gbm"] = {"baseline": base.tolist(), "trees": trees}
        return d

    def export(self, path) -> None:
        """Write the compact JSON (``.json`` or ``.json.gz``) evaluable by
        :class:`rodpump.diagnosis.runtime.CompactModel` with numpy alone."""
        write_json(self.export_dict(), path)

    def compact(self) -> CompactModel:
        return CompactModel(json.loads(json.dumps(self.export_dict())))


class CNNModel:
    """A fitted power-curve CNN (:mod:`rodpump.diagnosis.cnn`): numpy weights, classes,
    abstention threshold, metadata; the same interface as :class:`DiagnosticModel`."""

    source = "power"
    kind = "cnn"

    def __init__(self, net, classes, groups, feature_names, threshold=0.0, metadata=None):
        self.net = net
        self.classes = list(classes)
        self.groups = tuple(groups)
        self.feature_names = list(feature_names)
        self.threshold = float(threshold)
        self.metadata = dict(metadata or {})

    def predict_proba(self, X):
        from rodpump.diagnosis.cnn import forward
        from rodpump.diagnosis.features import power_features

        X = np.asarray(X, float)
        F = power_features(X, self.groups)[0] if self.net.get("feat_mean") is not None else None
        return forward(self.net, X, F)

    def predict(self, X, abstain: bool = True):
        return labels_with_abstention(self.predict_proba(X), self.classes, self.threshold,
                                      abstain)

    def export_dict(self) -> dict:
        from rodpump.diagnosis.cnn import net_to_dict

        return {"format": FORMAT, "format_version": FORMAT_VERSION,
                "feature_version": FEATURE_VERSION, "source": "power", "kind": "cnn",
                "classes": self.classes, "feature_names": self.feature_names,
                "feature_groups": list(self.groups), "threshold": self.threshold,
                "metadata": self.metadata, "cnn": net_to_dict(self.net)}

    def export(self, path) -> None:
        write_json(self.export_dict(), path)

    def compact(self) -> CompactModel:
        return CompactModel(json.loads(json.dumps(self.export_dict())))


def _fit_cnn_model(X, y, well, groups, target_precision, min_coverage, manifest, progress,
                   cnn_options=None):
    from rodpump import __version__
    from rodpump.diagnosis.cnn_train import fit_cnn
    from rodpump.diagnosis.features import power_features

    opts = dict(cnn_options or {})
    hybrid = opts.pop("hybrid", True)
    feats = (lambda A: power_features(A, groups)[0]) if hybrid else None
    names = power_features(np.asarray(X, float)[:1], groups)[1]
    r = fit_cnn(X, y, well, features=feats, progress=progress, **opts)
    classes = np.asarray(r["classes"], dtype=object)
    thr, cov, acc = choose_threshold(r["val_proba"], r["val_y"], classes, target_precision,
                                     min_coverage)
    yv = np.asarray(r["val_y"]).astype(str)
    counts = {str(c): int(np.sum(np.asarray(y).astype(str) == c)) for c in classes}
    meta = {
        "classes": [str(c) for c in classes], "counts": counts, "n_samples": int(len(y)),
        "n_wells": int(len(np.unique(well))), "source": "power", "kind": "cnn",
        "feature_groups": list(groups), "hybrid_features": bool(hybrid),
        "hyperparameters": {k: (list(v) if isinstance(v, tuple) else v)
                            for k, v in opts.items()},
        "cv_balanced_accuracy": r["val_balanced_accuracy"],
        "validation": "15 % of the training wells held out of the fit (epoch, temperature, "
                      "abstention chosen there)",
        "validation_wells": r["val_wells"], "best_epoch": r["best_epoch"],
        "temperature": r["temperature"], "history": r["history"],
        "oof_accuracy": float(np.mean(classes[np.argmax(r["val_proba"], axis=1)] == yv)),
        "abstention": {"threshold": thr, "coverage": cov, "accuracy_answered": acc,
                       "target_precision": target_precision, "min_coverage": min_coverage},
        "package_version": __version__, "trained_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ",
                                                                     time.gmtime()),
        "fit_time_s": r["fit_time_s"],
    }
    if manifest:
        meta.update(manifest)
    m = CNNModel(r["net"], classes, groups, names, thr, meta)
    m.metadata["features"] = list(names)
    return m


def choose_threshold(P, y, classes, target_precision=0.97, min_coverage=0.0):
    """Abstention threshold on the highest probability.

    The smallest threshold whose answered samples reach ``target_precision`` accuracy,
    unless that answers fewer than ``min_coverage`` of the samples: then the threshold that
    answers exactly ``min_coverage`` (the least confident ``1 - min_coverage`` are
    "uncertain").  Returns ``(threshold, coverage, accuracy_answered)``."""
    classes = np.asarray(classes, dtype=object)
    conf = P.max(axis=1)
    ok = classes[np.argmax(P, axis=1)] == np.asarray(y, dtype=object)
    order = np.argsort(-conf)
    cum = np.cumsum(ok[order]) / np.arange(1, len(ok) + 1)
    best = (0.0, 1.0, float(ok.mean()))
    if ok.mean() >= target_precision:
        return best
    good = np.nonzero(cum >= target_precision)[0]
    k = int(good[-1]) if good.size else 0
    k_min = int(np.ceil(min_coverage * len(ok))) - 1
    if k < k_min:
        if k_min >= len(ok) - 1:
            return best
        k = k_min
        # a threshold between the answered and the first abstained confidence
        thr = float(0.5 * (conf[order][k] + conf[order][k + 1]))
        return (thr, float((k + 1) / len(ok)), float(cum[k]))
    if not good.size:
        return (float(conf.max()), 1.0 / len(ok), float(cum[0]))
    thr = float(conf[order][k])
    return (thr, float((k + 1) / len(ok)), float(cum[k]))


def fit_model(X, y, well, source="power", kind="svm", groups=None, *, cv_folds=4,
              grid=None, target_precision=0.97, min_coverage=0.0, manifest=None,
              progress=None, n_jobs=1, cnn_options=None,
              sample_weight=None) -> DiagnosticModel:
    """Fit a model with hyperparameters chosen by cross-validation grouped by well.

    Parameters
    ----------
    X : ndarray
        Model inputs (power curves ``(n, N)`` or card rows ``(n, 2N+2)``).
    y : array of str
        States.
    well : array of int
        Well of each sample: CV folds never split a well.
    source, kind : str
        "power" or "card"; "svm" or "gbm".
    grid : dict, optional
        Hyperparameter grid (``{"C": [...], "gamma": [...]}`` or ``{"learning_rate": [...]}``).
    target_precision, min_coverage : float
        Abstention (see :func:`choose_threshold`), on out-of-fold probabilities by well.
    sample_weight : array, optional
        Weight of each sample in the fits (e.g. a user's field cards beside a simulated
        set, :mod:`rodpump.diagnosis.field_cards`); the CV scores and the threshold count
        every sample once.
    """
    from sklearn.model_selection import GridSearchCV, GroupKFold, cross_val_predict

    from rodpump import __version__

    t0 = time.perf_counter()
    groups = tuple(groups or default_groups(source))
    y = np.asarray(y, dtype=object).astype(str)
    well = np.asarray(well)
    n_wells = len(np.unique(well))
    if n_wells < 2:
        raise ParameterError(f"training set has {n_wells} well; at least 2 are needed for "
                             "cross-validation by well")
    classes, counts = np.unique(y, return_counts=True)
    if len(classes) < 2:
        raise ParameterError(f"training set has {len(classes)} state; at least 2 are needed")
    fw = {} if sample_weight is None else {"clf__sample_weight": np.asarray(sample_weight,
                                                                              float)}
    if kind == "cnn":
        if source != "power":
            raise ParameterError("--kind cnn diagnoses from power curves only (--source power)")
        if fw:
            raise ParameterError("sample weights are not supported by --kind cnn")
        return _fit_cnn_model(X, y, well, groups, target_precision, min_coverage, manifest,
                              progress, cnn_options)
    folds = min(cv_folds, n_wells)
    cv = GroupKFold(n_splits=folds)
    for tr, _ in cv.split(X, y, well):  # a classifier is fitted on each training part
        if len(np.unique(y[tr])) < 2:
            raise ParameterError(
                f"training set: a fold of the {folds}-fold cross-validation by well trains "
                f"on one state only ({', '.join(f'{c} {n}' for c, n in zip(classes, counts, strict=True))} "
                "samples in all): give more wells or cards of each state")
    pipe = _pipeline(source, kind, groups)
    if grid is None:
        grid = ({"C": [3.0, 30.0, 300.0], "gamma": ["scale", 0.3, 0.03]} if kind == "svm"
                else {"learning_rate": [0.05, 0.15]})
    pgrid = {f"clf__{k}": v for k, v in grid.items()}
    n_combos = int(np.prod([len(v) for v in grid.values()])) if grid else 1
    if n_combos > 1:
        gs = GridSearchCV(pipe, pgrid, cv=cv, scoring="balanced_accuracy", n_jobs=n_jobs,
                          refit=False)
        with _one_thread():
            gs.fit(X, y, groups=well, **fw)
        best = {k.replace("clf__", ""): v for k, v in gs.best_params_.items()}
        cv_score = float(gs.best_score_)
        if progress:
            progress(f"grid search: best {best} balanced accuracy {cv_score:.3f}")
    else:
        # one combination: its CV score is that of the out-of-fold predictions below (no
        # second round of fits)
        best = {k: v[0] for k, v in grid.items()}
        cv_score = None
    final = _pipeline(source, kind, groups, best)
    # out-of-fold probabilities (grouped by well) for the abstention threshold
    from sklearn.metrics import balanced_accuracy_score

    with _one_thread():
        P = cross_val_predict(final, X, y, groups=well, cv=cv, method="predict_proba",
                              n_jobs=n_jobs, params=fw or None)
        thr, cov, acc = choose_threshold(P, y, classes, target_precision, min_coverage)
        if cv_score is None:
            cv_score = float(balanced_accuracy_score(y, classes[np.argmax(P, axis=1)]))
            if progress:
                progress(f"{best}: out-of-fold balanced accuracy by well {cv_score:.3f}")
        final.fit(X, y, **fw)
    meta = {
        "classes": [str(c) for c in classes], "counts": {str(c): int(n) for c, n in
                                                         zip(classes, counts, strict=True)},
        "n_samples": int(len(y)), "n_wells": int(n_wells), "source": source, "kind": kind,
        "feature_groups": list(groups), "hyperparameters": {k: (v if isinstance(v, str)
                                                                else float(v))
                                                            for k, v in best.items()},
        "cv_balanced_accuracy": cv_score,
        "oof_accuracy": float(np.mean(classes[np.argmax(P, axis=1)] == y)),
        "abstention": {"threshold": thr, "coverage": cov, "accuracy_answered": acc,
                       "target_precision": target_precision, "min_coverage": min_coverage},
        "package_version": __version__, "trained_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ",
                                                                     time.gmtime()),
        "fit_time_s": round(time.perf_counter() - t0, 2),
    }
    if manifest:
        meta.update(manifest)
    m = DiagnosticModel(source, kind, final, thr, meta)
    m.metadata["features"] = m.feature_names
    return m


def save(model: DiagnosticModel, path) -> None:
    """``.joblib``: the full scikit-learn model; anything else: the compact JSON export."""
    from pathlib import Path

    p = Path(path)
    if p.suffix == ".joblib":
        import os
        import tempfile

        import joblib

        p.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=p.parent, suffix=".tmp")
        os.close(fd)
        joblib.dump(model, tmp, compress=3)
        os.replace(tmp, p)
    else:
        model.export(p)


def load_trusted_pickle(path):
    """A :class:`DiagnosticModel` / :class:`CNNModel` from a ``.joblib`` file the caller
    said it trusts (:func:`rodpump.diagnosis.registry.load_model` with ``trust_pickle``)."""
    import joblib

    try:
        m = joblib.load(path)
    except Exception as e:  # noqa: BLE001 - any unpickling failure is a bad file
        raise ParameterError(f"--model = {str(path)!r} cannot be loaded ({e})") from None
    if not isinstance(m, (DiagnosticModel, CNNModel)):
        raise ParameterError(f"--model = {str(path)!r} is not a rodpump diagnosis model")
    return m
