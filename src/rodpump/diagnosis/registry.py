"""The one model registry and the one model loader of the diagnosis.

Every shipped model has a name (:data:`BUILTIN_MODELS`) that ``--model builtin:NAME``, the
Python API (``model="builtin:NAME"``) and the answers use; every model file, built in or
the user's, is read by :func:`load_model` from a format that cannot run code:

* ``rodpump-diagnosis-model`` JSON (optionally gzip): the numpy export of
  :meth:`rodpump.diagnosis.model.DiagnosticModel.export` (SVM, gradient boosting, CNN,
  ensembles), evaluated by :class:`rodpump.diagnosis.runtime.CompactModel`;
* ``rodpump-card-kind`` JSON: the logistic surface/pump card test
  (:class:`rodpump.diagnosis.card_kind.CardKindTest`).

A pickle (``.joblib``, ``.pkl``, or any file starting with a pickle opcode) can execute
any code while it is read, so it is refused unless the caller passes
``trust_pickle=True`` (``--trust-pickle``): a file the user made and trusts.

:func:`model_info` is what every answer carries about the model that gave it: name, kind,
source, classes, features, the training set's manifest hash and the package version.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from rodpump.diagnosis.pickles import PICKLE_SUFFIXES, is_pickle, refuse_pickle  # noqa: F401
from rodpump.errors import ParameterError

#: prefix naming a built-in model where a model file is expected (``--model builtin:card``)
BUILTIN_PREFIX = "builtin:"


@dataclass(frozen=True)
class Builtin:
    """A shipped model: where its file is, what it reads and what it answers."""

    package: str     # the package whose ``models/`` folder holds the file
    file: str
    source: str      # "power", "card", "pump_card", "card_kind" or "known_well"
    answers: str

    def path(self):
        return resources.files(self.package) / "models" / self.file


#: the shipped models.  With no model given, a power curve is diagnosed by ``power``, a
#: surface card by ``card``, a pump (downhole) card by ``pump-card`` (the card kind decided
#: by ``card-kind``); ``known-well`` diagnoses a power curve against the simulated normal
#: cycle of a given well (``--well``).  ``power`` is the mean of two CNNs (one trained on the
#: nine common pump states, and ``power-all``'s 18 states summed into them).
BUILTIN_MODELS = {
    "power": Builtin("rodpump.diagnosis", "power.json.gz", "power",
                     "power CNNs, the nine common pump states"),
    "power-all": Builtin("rodpump.diagnosis", "power-all.json.gz", "power",
                         "power CNN, all 18 states"),
    "card": Builtin("rodpump.diagnosis", "card.json.gz", "card",
                    "surface-card SVM, the nine common pump states"),
    "card-12": Builtin("rodpump.diagnosis", "card-12.json.gz", "card",
                       "surface-card SVM, 12 states: the nine, tubing leak, heavy oil, "
                       "flowing well"),
    "pump-card": Builtin("rodpump.analysis", "pump_card.json.gz", "pump_card",
                         "pump-card SVM, the pump states of a downhole card"),
    "card-kind": Builtin("rodpump.diagnosis", "card_kind.json.gz", "card_kind",
                         "surface or pump card (logistic test)"),
    "known-well": Builtin("rodpump.diagnosis", "known_well.json.gz", "known_well",
                          "power curve against the well's simulated normal cycle"),
}
#: the model a source is diagnosed with when none is given
DEFAULT_MODEL = {"power": "power", "card": "card", "pump_card": "pump-card",
                 "known_well": "known-well"}

_CACHE: dict = {}


def builtin_name(spec, what: str = "--model") -> str:
    """The registry name of ``spec`` (``"card"`` or ``"builtin:card"``); refuses others."""
    s = str(spec)
    name = s[len(BUILTIN_PREFIX):] if s.startswith(BUILTIN_PREFIX) else s
    if name not in BUILTIN_MODELS:
        allowed = ", ".join(f"{BUILTIN_PREFIX}{k} ({v.answers})" for k, v in BUILTIN_MODELS.items())
        raise ParameterError(f"{what} = {spec!r} is not a built-in model (built-in: {allowed})")
    return name


def _from_document(d: dict, where: str):
    from rodpump.diagnosis.runtime import FORMAT, CompactModel

    fmt = d.get("format") if isinstance(d, dict) else None
    if fmt == FORMAT:
        return CompactModel(d)
    if fmt == "rodpump-card-kind":
        from rodpump.diagnosis.card_kind import CardKindTest

        return CardKindTest(d)
    raise ParameterError(f"--model = {where!r} is not a rodpump diagnosis model (format is "
                         f"not {FORMAT!r})")


def _read_document(path) -> dict:
    """The JSON document of a model file (gzip or plain); one-line refusals."""
    from rodpump.diagnosis.runtime import read_document

    return read_document(path)


def _load_file(path, trust_pickle: bool = False):
    p = Path(path)
    if p.is_file() and is_pickle(p):
        if not trust_pickle:
            refuse_pickle(path, "--model")
        from rodpump.diagnosis.model import load_trusted_pickle

        return load_trusted_pickle(p)
    if p.suffix.lower() in PICKLE_SUFFIXES and not p.exists():
        raise ParameterError(f"--model = {str(path)!r} does not exist")
    d = _read_document(p)
    try:
        return _from_document(d, str(path))
    except ParameterError:
        raise
    except (KeyError, TypeError, ValueError, IndexError, AttributeError) as e:
        raise ParameterError(f"--model = {str(path)!r} is not a valid rodpump diagnosis "
                             f"model ({type(e).__name__}: {str(e)[:80]})") from None


def builtin_model(name):
    """The shipped model ``name`` (a key of :data:`BUILTIN_MODELS`, with or without the
    ``builtin:`` prefix), loaded once; its ``label`` is ``builtin:NAME``."""
    name = builtin_name(name)
    if name not in _CACHE:
        b = BUILTIN_MODELS[name]
        p = b.path()
        if not p.is_file():
            raise ParameterError(f"no built-in {name} model in this installation ({p}); "
                                 "rebuild it (scripts/train_builtin_models.py) or pass --model")
        with resources.as_file(p) as f:
            m = _from_document(_read_document(f), str(p))
        m.label = BUILTIN_PREFIX + name
        m.registry_source = b.source
        _CACHE[name] = m
    return _CACHE[name]


def load_model(spec=None, source: str | None = None, *, trust_pickle: bool = False):
    """THE model loader: ``spec`` None (the default model of ``source``, :data:`DEFAULT_MODEL`),
    ``"builtin:NAME"`` / a registry name, a model file path, or a model object (returned as
    it is).  A file's model is labelled with its path."""
    if spec is None:
        src = source or "power"
        if src not in DEFAULT_MODEL:
            raise ParameterError(f"source = {src!r} is not one of {', '.join(DEFAULT_MODEL)}")
        return builtin_model(DEFAULT_MODEL[src])
    if hasattr(spec, "predict_proba") or hasattr(spec, "p_pump"):
        return spec
    s = str(spec)
    if s.startswith(BUILTIN_PREFIX):
        return builtin_model(s)
    m = _load_file(s, trust_pickle=trust_pickle)
    try:
        m.label = s
    except AttributeError:
        pass
    return m


def model_info(model) -> dict:
    """What an answer says about its model: ``name`` (``builtin:card``, a file path, or the
    kind), ``kind``, ``source``, ``n_states``, ``classes``, ``features``,
    ``training_manifest_sha256`` (of the training set; an ensemble: its members', comma
    separated; None for a model trained before it was recorded), ``training_physics_hash``
    (the simulator physics of the training set), ``package_version`` (that trained it),
    ``trained_utc``, ``trained_on`` (``simulation``, ``field cards`` or ``simulation + field
    cards``) and ``field_cards`` (a model trained on a user's labelled cards: their source,
    SHA-256 and count; None otherwise)."""
    md = dict(getattr(model, "metadata", None) or {})
    sha = md.get("training_manifest_sha256")
    if sha is None and md.get("members"):
        shas = [str(m.get("training_manifest_sha256")) for m in md["members"]
                if isinstance(m, dict) and m.get("training_manifest_sha256")]
        sha = ",".join(dict.fromkeys(shas)) or None
    ts = md.get("training_set") if isinstance(md.get("training_set"), dict) else {}
    if sha is None:
        sha = ts.get("manifest_sha256")
    phys = (md.get("training_set_physics_hash") or md.get("training_physics_hash")
            or ts.get("physics_hash"))
    if phys is None and md.get("members"):
        phys = next((m.get("training_set_physics_hash") for m in md["members"]
                     if isinstance(m, dict) and m.get("training_set_physics_hash")), None)
    classes = [str(c) for c in getattr(model, "classes", []) or []]
    return {"name": getattr(model, "label", None) or str(getattr(model, "kind", "model")),
            "kind": str(getattr(model, "kind", "")), "source": getattr(model, "source", None),
            "n_states": len(classes), "classes": classes,
            "features": [str(f) for f in getattr(model, "feature_names", []) or []],
            "training_manifest_sha256": sha, "training_physics_hash": phys,
            "package_version": md.get("package_version"),
            "trained_utc": md.get("trained_utc") or md.get("combined_utc"),
            "trained_on": md.get("trained_on") or ("simulation" if sha or phys else None),
            "field_cards": ({k: md["field_cards"].get(k) for k in ("source", "sha256",
                                                                   "n_cards")}
                            if isinstance(md.get("field_cards"), dict) else None)}
