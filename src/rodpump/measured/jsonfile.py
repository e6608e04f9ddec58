"""JSON files: objects of equal-length arrays (nested up to 4 levels), lists of records,
pandas' ``split`` layout, lists of pairs, and lists of card objects (one record each)."""

from __future__ import annotations

import json
import math

import numpy as np

from rodpump.errors import ParameterError
from rodpump.measured.base import ACCEPTED, _Table
from rodpump.measured.cells import _is_timestamp, _num
from rodpump.measured.columns import split_column_name
from rodpump.measured.meta import _keep_meta


def _json_records(text: str, name: str) -> list[tuple[str | None, _Table]]:
    """The tables of a JSON file: one, or one per card of a list of card objects
    (``[{"position": [...], "load": [...]}, ...]`` or ``{"cards": [...]}``)."""
    try:
        obj = json.loads(text)
    except (ValueError, RecursionError) as e:
        raise ParameterError(f"{name} is not valid JSON ({str(e).splitlines()[0][:80]})") \
            from None

    def is_card_list(v):
        return isinstance(v, list) and v and all(
            isinstance(r, dict) and any(isinstance(x, list) and len(x) >= 2 for x in r.values())
            for r in v)

    lst, top = None, {}
    if is_card_list(obj):
        lst = obj
    elif isinstance(obj, dict):
        keys = [k for k, v in obj.items() if is_card_list(v)]
        if len(keys) == 1 and not any(isinstance(v, list) and v and not isinstance(v[0], dict)
                                      for v in obj.values()):
            lst = obj[keys[0]]
            top = {k: v for k, v in obj.items() if k != keys[0]}
    if lst is None:
        return [(None, _json_table(obj, name))]
    out = []
    for i, rec in enumerate(lst):
        d = {**{k: v for k, v in top.items() if not isinstance(v, (list, dict))
                or k.lower() in ("units", "unit")}, **rec}
        label = f"record {i + 1}"
        for key in ("id", "card_id", "name", "date", "timestamp", "well"):
            if isinstance(rec.get(key), (str, int)) and not isinstance(rec.get(key), bool):
                label += f" ({key} {rec[key]})"
                break
        try:
            out.append((label, _json_table(d, f"{name} {label}")))
        except ParameterError as e:      # one bad card of the list: its own refusal
            out.append((label, e))
    return out


def _json_table(obj, name: str) -> _Table:
    meta: dict = {"format": "json"}
    units: dict = {}

    def scalars(d):
        for k, v in d.items():
            if isinstance(v, (int, float, str)) and not isinstance(v, bool):
                _keep_meta(meta, str(k), str(v))
            elif k.lower() in ("units", "unit") and isinstance(v, dict):
                units.update({str(a).lower(): str(b) for a, b in v.items()})

    def columns_of(d):
        cols = {k: v for k, v in d.items() if isinstance(v, list) and v
                and all(isinstance(x, (int, float, str)) or x is None for x in v[:50])}
        if len(cols) >= 1:
            n = max(len(v) for v in cols.values())
            cols = {k: v for k, v in cols.items() if len(v) == n}
            if n >= 2:
                return cols
        return None

    header, rows = None, None
    if isinstance(obj, dict):
        scalars(obj)
        if isinstance(obj.get("columns"), list) and isinstance(obj.get("data"), list):
            header = [str(c) for c in obj["columns"]]
            rows = obj["data"]
        else:
            cols = columns_of(obj)
            obj2 = None
            if cols is None:
                # deeper: {"card": {...}}, {"data": {"surface": {...}}} (breadth first, 4 levels)
                queue = [(str(k), v) for k, v in obj.items()]
                for _ in range(400):
                    if not queue:
                        break
                    k, v = queue.pop(0)
                    if isinstance(v, dict):
                        scalars(v)
                        cols = columns_of(v)
                        if cols is not None:
                            meta["json_key"] = k
                            break
                        if k.count("/") < 3:
                            queue += [(f"{k}/{a}", b) for a, b in v.items()]
                    elif isinstance(v, list) and v and isinstance(v[0], (list, dict)):
                        obj2 = v
                        meta["json_key"] = k
                        break
                if cols is None and obj2 is None:
                    raise ParameterError(f"{name}: no arrays of numbers found in the JSON "
                                         f"(expected e.g. {{\"position_in\": [...], "
                                         f"\"load_lb\": [...]}}; {ACCEPTED})")
                if cols is None:
                    obj = obj2
            if cols is not None:
                header = list(cols)
                n = len(next(iter(cols.values())))
                rows = [[cols[h][i] for h in header] for i in range(n)]
    if rows is None:
        if not isinstance(obj, list) or not obj:
            raise ParameterError(f"{name}: no arrays of numbers found in the JSON; {ACCEPTED}")
        if all(isinstance(r, dict) for r in obj):
            header = []
            for r in obj:
                for k in r:
                    if k not in header:
                        header.append(k)
            rows = [[r.get(h) for h in header] for r in obj]
        elif all(isinstance(r, list) for r in obj):
            rows = obj
        else:
            raise ParameterError(f"{name}: the JSON list mixes records and values; {ACCEPTED}")
    if units and header:
        header = [f"{h} [{units[h.lower()]}]" if h.lower() in units
                  and split_column_name(h)[1] is None else h for h in header]
    width = len(header) if header else max(len(r) for r in rows if isinstance(r, list))
    data = np.full((len(rows), width), np.nan)
    for i, r in enumerate(rows):
        if not isinstance(r, list) or len(r) < width:
            raise ParameterError(f"{name}: record {i + 1} has "
                                 f"{len(r) if isinstance(r, list) else 'no'} values, "
                                 f"expected {width}")
        for j in range(width):
            v = r[j]
            x = None if isinstance(v, (bool, dict, list)) else (
                math.nan if v is None else _num(v, False))
            if x is None:
                col = header[j] if header else j + 1
                raise ParameterError(f"{name}: record {i + 1}, column {col!r}: {v!r} is not "
                                     f"a number")
            data[i, j] = x
    meta["_ts_cols"] = {j for j in range(width) if rows and _is_timestamp(rows[0][j])}
    return _Table(header, data, meta)
