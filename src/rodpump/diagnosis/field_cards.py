"""A user's own labelled field cards as training samples of the card model (an optional
user feature: the shipped models stay trained on simulation only).

    from rodpump.diagnosis.field_cards import read_field_cards
    from rodpump.diagnosis.training import cross_validate
    fc = read_field_cards("cards/", labels="labels.csv")             # files + file,state CSV
    fc = read_field_cards("k5.ts", label_map="FIELD_LABELS")         # sktime .ts (m, kN)
    res = cross_validate(fc, k=5, data="sets/train")                 # honest score

The cards become rows of the one card pipeline (:func:`rodpump.diagnosis.features.card_row`,
the input :func:`rodpump.diagnosis.training.train` gives :func:`~rodpump.diagnosis.model.fit_model`):

* a folder of measured card files (every file ``diagnose predict`` reads: the reader cuts the
  last complete cycle, :func:`rodpump.diagnosis.cycle.make_cycle` runs the plausibility
  checks) with a labels CSV of columns ``file,state``;
* an sktime ``.ts`` file of one card a line (positions [m], loads [kN], a label;
  :func:`rodpump.states.realism.read_ts`).

A label is a state of ``rodpump states``, or mapped onto one by ``label_map``
(``FIELD_LABELS``: the public field set's twelve names, :data:`rodpump.states.realism.FIELD_LABELS`;
or ``LABEL=state,...``).  An unknown label refuses the input (one line naming it, where it
is and what is allowed); a card that cannot be read or does not close is left out, one line
each (as ``diagnose predict`` refuses it), and counted; a state with fewer cards than
needed (2 to train, K for K-fold cross-validation) refuses the input.

Each field card is its own group (no well ids are known): cross-validation folds and the
abstention threshold never split a card.  :func:`rodpump.diagnosis.training.cross_validate`
scores a model trained on field cards on those same cards the only honest way: stratified
K-fold, every fold trained on the other folds' cards (plus the simulated set, if given) and
scored on its own.
"""

from __future__ import annotations

import csv
import hashlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rodpump.errors import ParameterError

#: named label maps of ``label_map``
LABEL_MAPS = ("FIELD_LABELS",)
#: the field cards' group ids start here (well ids of simulated sets are below it)
GROUP_BASE = 1_000_000_000


@dataclass
class FieldCards:
    """Labelled field cards read and checked: model input rows ``X`` (card_row), states
    ``y``, sample ids (``file`` or ``file:line N``), the source's SHA-256 and the cards
    left out (one line each)."""

    source: str
    X: np.ndarray
    y: np.ndarray
    ids: list
    sha256: str
    labels: str | None = None
    label_map: dict | None = None
    refused: list = field(default_factory=list)
    left_out: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return int(len(self.y))

    def counts(self) -> dict:
        s, c = np.unique(self.y, return_counts=True)
        return {str(a): int(b) for a, b in zip(s, c, strict=True)}

    def subset(self, idx) -> FieldCards:
        idx = np.asarray(idx, int)
        return FieldCards(self.source, self.X[idx], self.y[idx], [self.ids[i] for i in idx],
                          self.sha256, self.labels, self.label_map, self.refused,
                          self.left_out)

    def groups(self) -> np.ndarray:
        return GROUP_BASE + np.arange(self.n)

    def summary(self) -> dict:
        """What a model trained on these cards records in its metadata (``field_cards``)."""
        return {"source": self.source, "sha256": self.sha256, "labels": self.labels,
                "n_cards": self.n, "counts": self.counts(), "label_map": self.label_map,
                "n_refused": len(self.refused), "refused": self.refused[:20],
                "left_out_states": dict(self.left_out)}


def parse_label_map(spec) -> dict | None:
    """``label_map``: None, ``FIELD_LABELS``, a dict, or ``LABEL=state,...`` -> dict."""
    from rodpump.states import list_states

    if spec is None or isinstance(spec, dict):
        return None if spec is None else dict(spec)
    if spec == "FIELD_LABELS":
        from rodpump.states.realism import FIELD_LABELS

        return dict(FIELD_LABELS)
    known = {s.name for s in list_states()}
    out = {}
    for part in str(spec).split(","):
        a, eq, b = part.partition("=")
        a, b = a.strip(), b.strip()
        if not eq or not a or b not in known:
            raise ParameterError(f"label_map = {spec!r} is not {' or '.join(LABEL_MAPS)} nor "
                                 "LABEL=state,... with states of `rodpump states` "
                                 f"({part.strip()!r} is not)")
        out[a] = b
    return out


def _state_of(label, where, lmap, known):
    s = (lmap or {}).get(label, label)
    if s not in known:
        hint = ("" if lmap else "; give label_map = 'FIELD_LABELS' (the public field set's "
                "names) or 'LABEL=state,...'")
        raise ParameterError(f"field_cards: {where}: label {label!r} is not a state of "
                             f"`rodpump states`{' nor mapped by label_map' if lmap else ''} "
                             f"(one of {', '.join(sorted(known))}){hint}")
    return s


def _sha256(*paths) -> str:
    h = hashlib.sha256()
    for p in paths:
        with open(p, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
    return h.hexdigest()


def _label_rows(labels):
    """``(row number, file, state)`` of a ``file,state`` CSV."""
    p = Path(labels)
    if p.is_dir():
        raise ParameterError(f"labels = {str(labels)!r} is a folder; give the CSV file with "
                             "columns file,state")
    if not p.is_file():
        raise ParameterError(f"labels = {str(labels)!r} does not exist (a CSV with columns "
                             "file,state)")
    try:
        with open(p, newline="", encoding="utf-8-sig") as f:
            rd = csv.DictReader(f)
            cols = [c.strip().lower() for c in (rd.fieldnames or [])]
            if "file" not in cols or "state" not in cols:
                raise ParameterError(f"labels = {str(labels)!r} has columns {cols}; the "
                                     "columns file,state are needed")
            out = []
            for i, r in enumerate(rd, 2):
                r = {str(k).strip().lower(): (v or "").strip() for k, v in r.items()
                     if k and isinstance(v, str)}
                if r.get("file"):
                    out.append((i, r["file"], r.get("state", "")))
            return out
    except (UnicodeDecodeError, csv.Error) as e:
        raise ParameterError(f"labels = {str(labels)!r} is not a text CSV of columns "
                             f"file,state ({e})") from None
    except OSError as e:
        raise ParameterError(f"labels = {str(labels)!r} cannot be read "
                             f"({e.strerror or e})") from None


def _folder_cards(folder, labels, lmap, known, refused):
    """(sample id, x [m], F [N], state) of the labelled card files (the predict reader)."""
    from rodpump.diagnosis.cycle import make_cycle
    from rodpump.diagnosis.data import read_measurement

    base = Path(folder)
    labels = Path(labels) if labels is not None else base / "labels.csv"
    rows = _label_rows(labels)
    if not rows:
        raise ParameterError(f"labels = {str(labels)!r} names no file")
    out, used = [], []
    for i, name, label in rows:
        st = _state_of(label, f"{Path(labels).name} row {i} ({name})", lmap, known)
        p = base / name
        if not p.is_file():
            refused.append(f"{name}: refused: {'is a folder' if p.is_dir() else 'does not exist'}"
                           f" in {str(base)!r} (row {i} of {Path(labels).name})")
            continue
        try:
            rec = read_measurement(p, source="card")
            if rec["kind"] != "card":
                raise ParameterError("is a power curve, not a card (position, load)")
            cyc = make_cycle("card", position_m=rec["position_m"], load_N=rec["load_N"],
                             meta=rec["meta"], source=str(p))
            out.append((name, cyc.position_m, cyc.load_N, st))
            used.append(p)
        except ParameterError as e:
            refused.append(f"{name}: refused: {str(e).replace(repr(str(p)), '').strip(': ')}")
    from rodpump.diagnosis.data import INPUT_SUFFIXES

    listed = {Path(name).name for _, name, _ in rows} | {labels.name}
    unlisted = sorted(q.name for q in base.iterdir() if q.is_file() and q.name not in listed
                      and q.suffix.lower() in INPUT_SUFFIXES and not q.name.startswith("."))
    return out, used, unlisted


def _ts_cards(path, lmap, known, refused):
    from rodpump.states.realism import ts_records

    out = []
    name = Path(path).name
    try:
        records = list(ts_records(path))
    except ParameterError as e:  # the file itself (not one line) cannot be read
        raise ParameterError(f"field_cards = {str(path)!r}: "
                             f"{str(e).removeprefix(f'{path}: ')}") from None
    for ln, rec in records:
        if isinstance(rec, ParameterError):
            why = str(rec).removeprefix(f"{path}: line {ln} ")
            refused.append(f"{name} line {ln}: refused: {why}")
            continue
        x, F, label = rec
        out.append((f"{name}:line {ln}", x, F, _state_of(label, f"{name} line {ln}", lmap,
                                                          known)))
    return out


def read_field_cards(path, labels=None, label_map=None, states=None, min_per_state=2,
                     log=None) -> FieldCards:
    """Labelled field cards of ``path`` as card-model rows (see the module docstring).

    Parameters
    ----------
    path : path  A folder of measured card files (with ``labels``, default
        ``PATH/labels.csv``) or an sktime ``.ts`` file (positions [m], loads [kN]).
    labels : path, optional  CSV of columns ``file,state`` (file names relative to ``path``).
    label_map : str or dict, optional  ``FIELD_LABELS`` or ``LABEL=state,...``.
    states : str, optional  Comma-separated states to keep (cards of others left out, counted).
    min_per_state : int  Fewest cards a state may have [-].
    log : callable, optional  Receives one line per card left out and the counts.
    """
    from rodpump.diagnosis.features import card_row
    from rodpump.states import list_states

    log = log or (lambda s: None)
    known = {s.name for s in list_states()}
    lmap = parse_label_map(label_map)
    p = Path(path)
    refused: list = []
    if p.is_dir():
        cards, used, unlisted = _folder_cards(p, labels, lmap, known, refused)
        if unlisted:
            log(f"rodpump: {len(unlisted)} card file(s) of {str(p)!r} have no row in the "
                f"labels CSV and are not used (first: {unlisted[0]})")
        lab = Path(labels) if labels is not None else p / "labels.csv"
        sha = _sha256(lab, *sorted(used))
        labels = str(lab)
    elif p.is_file():
        if p.suffix.lower() != ".ts":
            raise ParameterError(f"field_cards = {str(path)!r} is neither a folder of card "
                                 "files (with a labels CSV) nor an sktime .ts file")
        if labels is not None:
            raise ParameterError("labels: a .ts file holds its own labels; give labels only "
                                 "with a folder of card files")
        cards = _ts_cards(p, lmap, known, refused)
        sha = _sha256(p)
    else:
        raise ParameterError(f"field_cards = {str(path)!r} does not exist (a folder of card "
                             "files with a labels CSV, or an sktime .ts file)")
    n_read = len(cards) + len(refused)
    want = None if not states else {s.strip() for s in str(states).split(",") if s.strip()}
    X, y, ids, left = [], [], [], {}
    for sid, x, F, st in cards:
        if want is not None and st not in want:
            left[st] = left.get(st, 0) + 1
            continue
        try:
            X.append(card_row(x, F))
        except ParameterError as e:
            refused.append(f"{sid}: refused: {e}")
            continue
        y.append(st)
        ids.append(sid)
    for r in refused:
        log(f"rodpump: field card {r}")
    if refused:
        log(f"rodpump: {len(refused)} of {n_read} field cards refused and left out (each "
            "with its reason above)")
    if left:
        log(f"rodpump: {sum(left.values())} field cards of states not trained left out ("
            + ", ".join(f"{k} {v}" for k, v in sorted(left.items())) + ")")
    if not y:
        raise ParameterError(f"field_cards = {str(path)!r}: no card is left to train on"
                             + (f" (first refused: {refused[0]})" if refused else ""))
    y = np.asarray(y, dtype=object).astype(str)
    fc = FieldCards(str(path), np.asarray(X), y, ids, sha, labels, lmap, refused, left)
    few = {s: n for s, n in fc.counts().items() if n < min_per_state}
    if few:
        s, n = min(few.items(), key=lambda kv: kv[1])
        raise ParameterError(f"field_cards = {str(path)!r}: state {s!r} has {n} card"
                             f"{'s' if n != 1 else ''}; at least {min_per_state} a state are "
                             "needed (add cards of it, or leave it out with states)")
    log(f"rodpump: {fc.n} field cards of {len(fc.counts())} states from {path} ("
        + ", ".join(f"{k} {v}" for k, v in fc.counts().items()) + ")")
    return fc


def class_weights(y_sim, fc: FieldCards, weight=None) -> np.ndarray:
    """Sample weight of every field card: ``weight`` when given, else per state the
    simulated samples of that state over its field cards (the field cards of a state then
    weigh as much as its simulated samples; 1 for a state the simulated set lacks, or
    without a simulated set)."""
    if weight is not None:
        w = float(weight)
        if not (np.isfinite(w) and w > 0):
            raise ParameterError(f"field_weight = {weight!r} is not a positive number")
        return np.full(fc.n, w)
    ys = np.asarray(y_sim if y_sim is not None else [], dtype=object).astype(str)
    cnt = fc.counts()
    return np.array([max(1.0, float(np.sum(ys == s)) / cnt[s]) if np.any(ys == s) else 1.0
                     for s in fc.y])
