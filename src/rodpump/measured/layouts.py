"""Several records in one table: one card per row (``x1..xN``, ``y1..yN``) and cards side by
side (column pairs) -> one two-column table per card."""

from __future__ import annotations

import re

import numpy as np

from rodpump.measured.base import _Table
from rodpump.measured.columns import _DOWNHOLE, _NOT_A_SIGNAL, _quantity_of, split_column_name


def _relabel(lab, recs):
    if lab is None:
        return recs
    return [(lab if r is None else f"{lab} {r}", t) for r, t in recs]


_WIDE = re.compile(r"^(.*?)_?(\d+)$")
_WIDE_NAMES = {"position": ("d", "s", "x", "u"), "load": ("l", "f", "y", "w")}


def _column_pairs(tb: _Table):
    """Cards side by side: ``Card 1 Position (in), Card 1 Load (lb), Card 2 Position ...``
    (surface columns only; a surface/downhole pair is one card) -> one table per pair."""
    pos, load, tcol = [], [], None
    for j, h in enumerate(tb.header):
        base, _ = split_column_name(h)
        q = _quantity_of(base)
        if set(base.split("_")) & (_DOWNHOLE | _NOT_A_SIGNAL):
            continue
        if q == "position":
            pos.append(j)
        elif q == "load":
            load.append(j)
        elif q == "time" and tcol is None:
            tcol = j
    if len(pos) < 2 or len(pos) != len(load):
        return None
    if not all(p < ld for p, ld in zip(pos, load, strict=True)) \
            or any(ld > pos[i + 1] for i, ld in enumerate(load[:-1])):
        return None                  # not in position, load, position, load ... order
    out = []
    for p, ld in zip(pos, load, strict=True):
        cols = ([tcol] if tcol is not None else []) + [p, ld]
        d = tb.data[:, cols]
        keep = np.isfinite(d[:, -2]) | np.isfinite(d[:, -1])   # columns of unequal length
        meta = {k: v for k, v in tb.meta.items() if not k.startswith("_")}
        if tcol is not None and tcol in tb.meta.get("_ts_cols", set()):
            meta["_ts_cols"] = {0}
        meta["layout"] = "cards side by side (column pairs)"
        label = re.sub(r"\s*(position|pos|displacement|disp|x)\b.*$", "", tb.header[p],
                       flags=re.I).strip(" _-:") or f"columns {p + 1}-{ld + 1}"
        out.append((label, _Table([tb.header[c] for c in cols], d[keep], meta)))
    return out


def _wide_records(tb: _Table) -> list[tuple[str | None, _Table]]:
    """A table with one card per row (numbered position and load columns: ``x1..x200,
    y1..y200``, ``pos_001..``, ``Load 1..``) -> one two-column table per row; any other
    table unchanged."""
    if tb.header is None:
        return [(None, tb)]
    pairs = _column_pairs(tb)
    if pairs is not None:
        return pairs
    if tb.data.shape[1] < 32:
        return [(None, tb)]
    groups: dict[str, list[tuple[int, int]]] = {}
    unit: dict[str, str | None] = {}
    for j, h in enumerate(tb.header):
        base, u = split_column_name(h)
        m = _WIDE.match(base)
        if not m:
            continue
        pre = m.group(1).strip("_")
        q = _quantity_of(pre)
        if q is None:
            q = next((k for k, v in _WIDE_NAMES.items() if pre in v), None)
        if q in ("position", "load"):
            groups.setdefault(q, []).append((int(m.group(2)), j))
            unit.setdefault(q, u)
    if not all(len(groups.get(q, ())) >= 16 for q in ("position", "load")):
        return [(None, tb)]
    gx = [j for _, j in sorted(groups["position"])]
    gF = [j for _, j in sorted(groups["load"])]
    n = min(len(gx), len(gF))
    hx = "position" + (f" [{unit['position']}]" if unit.get("position") else "")
    hF = "load" + (f" [{unit['load']}]" if unit.get("load") else "")
    out = []
    for i in range(tb.data.shape[0]):
        d = np.column_stack([tb.data[i, gx[:n]], tb.data[i, gF[:n]]])
        meta = {k: v for k, v in tb.meta.items() if not k.startswith("_")}
        meta["layout"] = "one card per row"
        out.append((f"row {i + 1}", _Table([hx, hF], d, meta)))
    return out
