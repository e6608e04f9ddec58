"""The diagnosis package imports one way (features -> estimators / runtime -> model ->
loader / reference -> api -> commands), and rodpump.analysis and rodpump.diagnosis meet
only through public names.  Read from the source with ``ast`` (every import, also those
inside functions), so a new import that points the wrong way fails here."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
PKG = SRC / "rodpump"

#: layers of rodpump.diagnosis, lowest first: a module imports modules of its own layer or
#: below, never above
LAYERS = (
    # numpy-only building blocks: the measured cycle, the features, the probability coupling
    ("signals", "features", "features_known_well", "coupling", "cnn", "pickles"),
    # model inputs of labelled sets, estimators, the numpy runtime of exported models
    ("data", "transformers", "svm", "cnn_train", "runtime", "motor_card"),
    # fitting, export, evaluation
    ("model", "evaluate"),
    # the one loader of model files; the known well's simulated reference
    ("registry", "reference"),
    # the one path of a diagnosis
    ("card_kind", "cycle", "api"),   # cycle: the cycle finding of the one path
    # a user's labelled field cards as card rows (read through the one path's cycle)
    ("field_cards",),
    # what the commands run, the commands
    ("training", "known_well_training", "cli"),
)
#: imports against the layers that remain, each with its reason; this list only shrinks
KNOWN_UPWARD = {
    # the loader builds the card-kind test from its JSON document (CardKindTest lives in
    # card_kind beside the routing that uses it)
    ("registry", "card_kind"),
    # card_kind.diagnose_card (the card routing, kept for its callers) calls the api, which
    # uses card_kind's kind test: one cycle inside the api layer
    ("card_kind", "api"),
}


def _module(path: Path) -> str:
    parts = path.relative_to(SRC).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path):
    """``(module, names)`` of every rodpump import in ``path`` (absolute names)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for n in ast.walk(tree):
        if isinstance(n, ast.ImportFrom) and n.module and n.module.startswith("rodpump"):
            yield n.module, [a.name for a in n.names]
        elif isinstance(n, ast.Import):
            for a in n.names:
                if a.name.startswith("rodpump"):
                    yield a.name, []


def _targets(module, names):
    """The modules an import reaches: ``from rodpump.diagnosis import data`` is the module
    ``rodpump.diagnosis.data``."""
    out = []
    for nm in names or [None]:
        sub = f"{module}.{nm}" if nm else None
        if sub and ((SRC / sub.replace(".", "/")).with_suffix(".py").is_file()
                    or (SRC / sub.replace(".", "/") / "__init__.py").is_file()):
            out.append(sub)
        else:
            out.append(module)
    return out


def _edges(package: str):
    base = PKG / package
    for f in sorted(base.rglob("*.py")):
        src = _module(f)
        for module, names in _imports(f):
            for t in _targets(module, names):
                yield src, t, module, names


def _layer_of(short):
    for i, layer in enumerate(LAYERS):
        if short in layer:
            return i
    return None


def test_every_diagnosis_module_has_a_layer():
    mods = {f.stem for f in (PKG / "diagnosis").glob("*.py") if f.stem != "__init__"}
    missing = sorted(m for m in mods if _layer_of(m) is None)
    assert not missing, f"add these modules to LAYERS: {missing}"


def test_diagnosis_imports_one_way():
    bad = []
    for src, tgt, _, _ in _edges("diagnosis"):
        if not (src.startswith("rodpump.diagnosis.") and tgt.startswith("rodpump.diagnosis.")):
            continue
        a, b = src.rsplit(".", 1)[1], tgt.rsplit(".", 1)[1]
        la, lb = _layer_of(a), _layer_of(b)
        if la is not None and lb is not None and lb > la and (a, b) not in KNOWN_UPWARD:
            bad.append(f"{a} (layer {la}) imports {b} (layer {lb})")
    assert not bad, "\n".join(sorted(set(bad)))


def test_no_import_cycles_in_diagnosis():
    graph: dict[str, set[str]] = {}
    for src, tgt, _, _ in _edges("diagnosis"):
        a, b = src.rsplit(".", 1)[-1], tgt.rsplit(".", 1)[-1]
        if src.startswith("rodpump.diagnosis.") and tgt.startswith("rodpump.diagnosis.") \
                and a != b and (a, b) not in KNOWN_UPWARD:
            graph.setdefault(a, set()).add(b)
    seen, stack, cycles = set(), [], []

    def visit(n):
        if n in stack:
            cycles.append(stack[stack.index(n):] + [n])
            return
        if n in seen:
            return
        seen.add(n)
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            visit(m)
        stack.pop()

    for n in sorted(graph):
        visit(n)
    assert not cycles, [" -> ".join(c) for c in cycles]


#: the modules of one package another may import from (its public entry points)
PUBLIC = {
    "analysis": {"rodpump.diagnosis", "rodpump.diagnosis.api", "rodpump.diagnosis.registry"},
    "diagnosis": {"rodpump.analysis", "rodpump.analysis.pumpcard", "rodpump.analysis.diagnose"},
}


def test_analysis_and_diagnosis_meet_through_public_names():
    bad = []
    for here, there in (("analysis", "diagnosis"), ("diagnosis", "analysis")):
        for src, _, module, names in _edges(here):
            if not module.startswith(f"rodpump.{there}"):
                continue
            if module not in PUBLIC[here]:
                bad.append(f"{src} imports {module} (not a public entry of rodpump.{there})")
            bad += [f"{src} imports the private {module}.{nm}" for nm in names
                    if nm.startswith("_")]
    assert not bad, "\n".join(sorted(set(bad)))


def test_common_states_are_defined_once():
    defs = []
    for f in sorted(PKG.rglob("*.py")):
        for n in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            if isinstance(n, ast.Assign) and any(
                    isinstance(t, ast.Name) and t.id == "COMMON_STATES" for t in n.targets):
                defs.append(_module(f))
    assert defs == ["rodpump.states"], defs
