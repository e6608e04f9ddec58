"""Python API of the diagnosis: :func:`predict` a power curve or a card -> :class:`Diagnosis`."""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources

import numpy as np

from rodpump.diagnosis.data import card_matrix, power_matrix
from rodpump.diagnosis.model import UNCERTAIN
from rodpump.errors import ParameterError

SOURCES = ("power", "card")


@dataclass(frozen=True)
class Diagnosis:
    """The diagnosed working state of one cycle.

    Attributes
    ----------
    state : str
        The most probable state, or ``"uncertain"`` when its probability is below the
        model's abstention threshold.
    best_state : str
        The most probable state (also when abstaining).
    confidence : float
        Its probability [-].
    probabilities : dict
        Probability of every state the model knows [-].
    features : dict
        The features the model used (names as in the model metadata).
    source : str
        "power" or "card".
    valve_points : tuple or None
        Power curves: phases [-] of SV closing, TV opening, TV closing, SV opening.
    """

    state: str
    best_state: str
    confidence: float
    probabilities: dict
    features: dict
    source: str
    valve_points: tuple | None = None
    threshold: float = 0.0
    extra: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"state": self.state, "best_state": self.best_state,
                "confidence": self.confidence, "probabilities": self.probabilities,
                "features": self.features, "source": self.source,
                "valve_points": list(self.valve_points) if self.valve_points else None,
                "threshold": self.threshold, **self.extra}


_BUILTIN: dict = {}


def builtin_model_path(source: str):
    if source not in SOURCES:
        raise ParameterError(f"--source = {source!r} is not one of {', '.join(SOURCES)}")
    return resources.files("rodpump.diagnosis") / "models" / f"{source}.json.gz"


def builtin_model(source: str = "power"):
    """The shipped model for ``source`` (a :class:`~rodpump.diagnosis.runtime.CompactModel`),
    trained by ``scripts/train_builtin_models.py``."""
    if source not in _BUILTIN:
        from rodpump.diagnosis.runtime import CompactModel

        p = builtin_model_path(source)
        if not p.is_file():
            raise ParameterError(f"no built-in {source} model in this installation "
                                 f"({p}); train one with `rodpump diagnose train` and pass "
                                 "--model")
        with resources.as_file(p) as f:
            _BUILTIN[source] = CompactModel.load(f)
    return _BUILTIN[source]


def _model_source(model):
    return model.source


def prepare(source: str, *, t_s=None, power_W=None, crank_angle_rad=None, position_m=None,
            load_N=None) -> np.ndarray:
    """One model input row for ``source`` from raw arrays (validated, one-line errors)."""
    if source == "power":
        if t_s is None or power_W is None:
            raise ParameterError("a power-curve diagnosis needs t_s and power_W")
        return power_matrix([{"t_s": t_s, "power_W": power_W,
                              "crank_angle_rad": crank_angle_rad}])
    if position_m is None or load_N is None:
        raise ParameterError("a card diagnosis needs position_m and load_N")
    return card_matrix([{"position_m": position_m, "load_N": load_N}])


def diagnose_rows(model, X) -> list[Diagnosis]:
    """Diagnoses of prepared input rows ``X`` with a Diagnostic or Compact model."""
    from rodpump.diagnosis.features import valve_points_absolute
    from rodpump.diagnosis.runtime import features_of

    F = features_of(X, model.source, model.groups)
    if hasattr(model, "predict_proba_rows"):
        P = model.predict_proba_rows(X, F)
    else:
        P = model.predict_proba(X)
    classes = list(model.classes)
    names = list(model.feature_names)
    vp = valve_points_absolute(X) / X.shape[1] if model.source == "power" else None
    out = []
    for i in range(X.shape[0]):
        k = int(np.argmax(P[i]))
        conf = float(P[i, k])
        best = classes[k]
        state = best if conf >= model.threshold else UNCERTAIN
        out.append(Diagnosis(
            state=state, best_state=best, confidence=conf,
            probabilities={c: float(p) for c, p in zip(classes, P[i], strict=True)},
            features={n: float(v) for n, v in zip(names, F[i], strict=True)},
            source=model.source,
            valve_points=tuple(float(v) for v in vp[i]) if vp is not None else None,
            threshold=float(model.threshold)))
    return out


def predict(*, t_s=None, power_W=None, crank_angle_rad=None, position_m=None, load_N=None,
            model=None, source: str | None = None, card_kind: str = "auto") -> Diagnosis:
    """Diagnose one cycle from the motor power curve or from a dynamometer card.

    Give ``t_s`` and ``power_W`` [s, W] (optionally ``crank_angle_rad``) for a power curve,
    or ``position_m`` and ``load_N`` [m, N] for a card.  ``model`` is a model object or path;
    by default the built-in model of that source.  With the built-in models a card is
    first told apart as a surface or a pump card (``card_kind`` "auto", or forced
    "surface" / "pump": :mod:`rodpump.diagnosis.card_kind`), and a pump card is diagnosed
    by the pump-card model over the nine common states; ``extra["card_kind"]`` says which.

    Examples
    --------
    >>> import rodpump
    >>> from rodpump.diagnosis import predict
    >>> r = rodpump.simulate(rodpump.load_preset("seed-default")).last_cycle
    >>> d = predict(t_s=r.t_s, power_W=r.motor_active_power_W)       # doctest: +SKIP
    >>> d.state, d.probabilities                                       # doctest: +SKIP
    """
    if source is None:
        source = "card" if position_m is not None else "power"
    if source not in SOURCES:
        raise ParameterError(f"source = {source!r} is not one of {', '.join(SOURCES)}")
    if model is None and source == "card":
        return _diagnose_card_routed(position_m, load_N, card_kind)
    if model is None:
        model = builtin_model(source)
    elif not hasattr(model, "predict_proba"):
        from rodpump.diagnosis.model import load

        model = load(model)
    if model.source != source:
        raise ParameterError(f"the model diagnoses from {model.source}, not from {source}")
    X = prepare(source, t_s=t_s, power_W=power_W, crank_angle_rad=crank_angle_rad,
                position_m=position_m, load_N=load_N)
    return diagnose_rows(model, X)[0]


def _diagnose_card_routed(position_m, load_N, card_kind="auto") -> Diagnosis:
    """A card with the built-in model of its kind (surface or pump card, 9c's routing)."""
    from rodpump.diagnosis.card_kind import diagnose_card

    if position_m is None or load_N is None:
        raise ParameterError("a card diagnosis needs position_m and load_N")
    return diagnose_card(position_m, load_N, card_kind)[0]
