"""Binary containers of named arrays: NumPy ``.npy`` / ``.npz``, MATLAB ``.mat`` (v5-v7,
scipy.io) and Parquet (pandas) -> tables."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rodpump.errors import ParameterError
from rodpump.measured.base import ACCEPTED, _Table
from rodpump.measured.cells import _num
from rodpump.measured.columns import _quantity_of, split_column_name
from rodpump.measured.jsonfile import _json_table
from rodpump.measured.layouts import _WIDE_NAMES
from rodpump.measured.meta import _keep_meta


def _binary_tables(p: Path, raw: bytes, name: str) -> list:
    """NumPy ``.npy`` / ``.npz``, MATLAB ``.mat`` (v5-v7; v7.3 is HDF5: refused) and
    Parquet files: named arrays -> tables (see :func:`_arrays_tables`)."""
    import io

    arrays: dict = {}
    fmt = None
    try:
        if raw[:6] == b"\x93NUMPY":
            fmt = "npy"
            arrays = {"": np.load(io.BytesIO(raw), allow_pickle=False)}
        elif raw[:4] == b"PK\x03\x04":
            fmt = "npz"
            with np.load(io.BytesIO(raw), allow_pickle=False) as z:
                arrays = {k: z[k] for k in z.files}
        elif raw[:10] == b"MATLAB 5.0":
            fmt = "mat"
            if b"HDF" in raw[:200] or raw[124:128] == b"\x00\x02IM":
                raise ParameterError(f"{name} is a MATLAB v7.3 (HDF5) file: save it with "
                                     f"save(..., '-v7') or as CSV")
            import scipy.io

            arrays = {k: v for k, v in scipy.io.loadmat(io.BytesIO(raw), squeeze_me=True).items()
                      if not k.startswith("__")}
        else:
            fmt = "parquet"
            import pandas as pd

            df = pd.read_parquet(io.BytesIO(raw))
            arrays = {str(c): df[c].to_numpy() for c in df.columns}
    except ParameterError:
        raise
    except Exception as e:  # noqa: BLE001 - a damaged binary file: one line
        raise ParameterError(f"{name} is not a readable {fmt} file ({type(e).__name__}); "
                             f"{ACCEPTED}") from None
    try:
        return _arrays_tables(arrays, name, fmt)
    except ParameterError:
        raise
    except (TypeError, ValueError, IndexError) as e:
        raise ParameterError(f"{name}: the arrays of the {fmt} file are no card or power "
                             f"curve ({type(e).__name__}); {ACCEPTED}") from None


def _arrays_tables(arrays: dict, name: str, fmt: str) -> list:
    """Named arrays -> [(label, table)]: equal-length 1-D numeric arrays are the columns of
    one table; a lone 2-D array with 2-4 columns (or rows) a headerless table; 2-D arrays
    named as position and load (``k x n``) or object columns holding arrays (a rodpump
    dataset shard, a DataFrame of cards) give one card per row; scalars are metadata."""
    meta: dict = {"format": fmt}
    cols: dict = {}
    mats: dict = {}
    objs: dict = {}
    for k, v in arrays.items():
        a = np.asarray(v)
        if a.dtype == object and a.ndim == 1 and a.size and all(
                isinstance(x, (list, np.ndarray)) for x in a[:5]):
            objs[k] = a
        elif a.ndim == 0:
            _keep_meta(meta, str(k), str(a.item()))
        elif a.ndim == 1 and a.dtype.kind in "fiub":
            cols[k] = a.astype(float)
        elif a.ndim == 2 and a.dtype.kind in "fiub":
            mats[k] = a.astype(float)
        elif a.ndim == 1 and a.dtype.kind in "OUS" and a.size:
            try:
                cols[k] = np.array([_num(x, False) if _num(x, False) is not None else np.nan
                                    for x in a], dtype=float)
                if np.isnan(cols[k]).all():
                    del cols[k]
            except (TypeError, ValueError):
                pass
    if objs:
        names = list(objs)
        n = len(objs[names[0]])
        out = []
        for i in range(n):
            d = {}
            for k in names:
                try:
                    d[k] = list(np.asarray(objs[k][i], dtype=float))
                except (TypeError, ValueError):
                    continue          # an array of labels, not of numbers
            d.update({k: cols[k][i] for k in cols})
            try:
                tb = _json_table(d, f"{name} row {i + 1}")
                tb.meta["format"] = fmt
                out.append((f"row {i + 1}", tb))
            except ParameterError as e:
                out.append((f"row {i + 1}", e))
        return out if len(out) > 1 else [(None, out[0][1])]
    if cols:
        nmax = max(len(v) for v in cols.values())
        cols = {k: v for k, v in cols.items() if len(v) == nmax}
        if nmax >= 2:
            header = list(cols)
            return [(None, _Table(header, np.column_stack([cols[h] for h in header]), meta))]
    if len(mats) == 1:
        (k, a), = mats.items()
        if a.shape[1] > 4 and a.shape[0] <= 4:
            a = a.T
        if a.shape[1] <= 4:
            return [(None, _Table(None, a, {**meta, "array": k or "(unnamed)"}))]
    if mats:
        qs = {k: _quantity_of(split_column_name(k)[0]) or next(
            (q for q, v in _WIDE_NAMES.items() if k.lower() in v), None) for k in mats}
        pk = [k for k, q in qs.items() if q == "position"]
        lk = [k for k, q in qs.items() if q == "load"]
        if pk and lk and mats[pk[0]].shape == mats[lk[0]].shape:
            X, Y = mats[pk[0]], mats[lk[0]]
            if X.shape[0] > X.shape[1]:
                X, Y = X.T, Y.T
            return [(f"row {i + 1}", _Table([pk[0], lk[0]], np.column_stack([X[i], Y[i]]),
                                            dict(meta))) for i in range(X.shape[0])]
    raise ParameterError(f"{name}: no card or power-curve arrays found in the {fmt} file "
                         f"(arrays: {', '.join(f'{k} {np.shape(v)}' for k, v in arrays.items())[:200]};"
                         f" expected e.g. position and load vectors of equal length)")
