"""On-disk layout of a generated set: Parquet shards plus ``manifest.json``.

::

    DIR/manifest.json                 counts, configuration, shard list, every failure
    DIR/shards/part-00000000.parquet  rows of consecutive samples (pyarrow, zstd)

Each shard is written to a temporary file and moved into place (``os.replace``), so a
shard either exists complete or not at all.  A shard carries, in its Parquet key-value
metadata, the indices it settled (rows *and* failures) and the configuration it was made
with; the manifest is rebuilt from the shards, so the shards are the single truth and a
generation killed at any instant resumes with nothing lost or duplicated.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import os
import tempfile
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from rodpump.dataset.sample import CURVE_COLUMNS, MEASURED_COLUMNS, MODE_COLUMN, SUMMARY_COLUMNS
from rodpump.errors import ParameterError
from rodpump.io import atomic_write_text

FORMAT = "rodpump.dataset/1"
META_KEY = b"rodpump.dataset"
SHARD_DIR = "shards"

SCHEMA = pa.schema(
    [("index", pa.int64()), ("sample_id", pa.string()), ("well_id", pa.int64()),
     ("state", pa.string()), ("states", pa.list_(pa.string())), ("labels", pa.list_(pa.string())),
     ("severity", pa.float64()),
     ("severities", pa.list_(pa.float64())), ("spec", pa.string()), ("params", pa.string()),
     ("n_cycles", pa.int32()), ("card_change", pa.float64())]
    + [(k, pa.float64()) for k in SUMMARY_COLUMNS]
    + [(k, pa.list_(pa.float32())) for k in CURVE_COLUMNS]
    + [(MODE_COLUMN, pa.list_(pa.int8()))]
    + [(k, pa.list_(pa.float32())) for k in MEASURED_COLUMNS] + [("sensors", pa.string())]
)
FAILURE_KEYS = ("index", "sample_id", "well_id", "spec", "stage", "error", "reason")


def now_utc() -> str:
    return _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


def shard_path(out: Path, first_index: int) -> Path:
    return Path(out) / SHARD_DIR / f"part-{int(first_index):08d}.parquet"


def write_shard(out: Path, results: list[dict], header: dict) -> dict:
    """Write the rows and failures of ``results`` (from ``run_sample``) as one shard.

    Returns the shard's entry for the manifest.
    """
    results = sorted(results, key=lambda r: r["index"])
    rows = [r for r in results if not r.get("failure")]
    fails = [{k: r.get(k) for k in FAILURE_KEYS} for r in results if r.get("failure")]
    cols = {}
    for f in SCHEMA:
        vals = [r[f.name] for r in rows]
        if pa.types.is_list(f.type):
            vals = [np.asarray(v).tolist() if isinstance(v, np.ndarray) else
                    (None if v is None else list(v)) for v in vals]
        cols[f.name] = pa.array(vals, type=f.type)
    meta = dict(header)
    counts, combos = {}, {}
    for r in rows:
        counts[r["state"]] = counts.get(r["state"], 0) + 1
        key = "+".join(r["states"])
        combos[key] = combos.get(key, 0) + 1
    meta.update(indices=[int(r["index"]) for r in results], failures=fails,
                counts_per_state=counts, counts_per_combination=combos,
                timing=[[int(r["index"]), round(float(r.get("_wall_s", 0.0)), 5),
                         round(float(r.get("_sim_s", 0.0)), 5), int(r.get("n_cycles", 0))]
                        for r in results])
    table = pa.Table.from_pydict(cols, schema=SCHEMA.with_metadata({META_KEY: json.dumps(meta)}))
    path = shard_path(out, results[0]["index"])
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        pq.write_table(table, tmp, compression="zstd")
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return path, meta, len(rows)


def _entry(path: Path, meta: dict, n_rows: int) -> dict:
    return {"file": f"{SHARD_DIR}/{path.name}", "first_index": min(meta["indices"]),
            "n_indices": len(meta["indices"]), "n_rows": n_rows, "n_failed": len(meta["failures"]),
            "bytes": path.stat().st_size}


def read_shard_meta(path: Path) -> tuple[dict, int] | None:
    """(metadata, row count) of a shard, or None if the file is not a readable shard."""
    try:
        md = pq.read_metadata(path)
        kv = md.metadata or {}
        meta = json.loads(kv[META_KEY])
        return meta, md.num_rows
    except Exception:  # truncated, foreign or corrupt file: treated as not written
        return None


def scan(out: Path) -> list[tuple[Path, dict, int]]:
    """The readable shards of ``out`` (path, metadata, rows); removes stale temp files."""
    d = Path(out) / SHARD_DIR
    if not d.is_dir():
        return []
    for tmp in d.glob(".part-*.tmp"):
        with contextlib.suppress(OSError):
            tmp.unlink()
    found = []
    for f in sorted(d.glob("part-*.parquet")):
        m = read_shard_meta(f)
        if m is not None:
            found.append((f, m[0], m[1]))
    return found


def build_manifest(out: Path, header: dict, n_requested: int, shards, extra: dict | None = None
                   ) -> dict:
    """Manifest content from the shards: counts per state, every failure, shard list."""
    entries, failures, counts, combos = [], [], {}, {}
    n_rows = 0
    for path, meta, rows in shards:
        entries.append(_entry(path, meta, rows))
        failures += meta["failures"]
        n_rows += rows
        for k, v in meta.get("counts_per_state", {}).items():
            counts[k] = counts.get(k, 0) + v
        for k, v in meta.get("counts_per_combination", {}).items():
            combos[k] = combos.get(k, 0) + v
    failures.sort(key=lambda f: f["index"])
    by_reason = {}
    for f in failures:
        by_reason[f["error"]] = by_reason.get(f["error"], 0) + 1
    settled = sum(e["n_indices"] for e in entries)
    man = {
        "format": FORMAT,
        **header,
        "n_requested": int(n_requested),
        "n_settled": settled,
        "n_samples": n_rows,
        "n_failed": len(failures),
        "complete": settled >= n_requested,
        "counts_per_state": dict(sorted(counts.items())),
        "counts_per_combination": dict(sorted(combos.items())),
        "failures_per_error": by_reason,
        "bytes": sum(e["bytes"] for e in entries),
        "shards": sorted(entries, key=lambda e: e["first_index"]),
        "failures": failures,
        "updated_utc": now_utc(),
    }
    if extra:
        man.update(extra)
    return man


def write_manifest(out: Path, man: dict) -> None:
    atomic_write_text(Path(out) / "manifest.json", json.dumps(man, indent=1) + "\n")


def read_manifest(out: Path, what: str = "DIR") -> dict:
    """The manifest of the generated set ``out`` (``what``: the option that named it, for
    the messages)."""
    p = Path(out) / "manifest.json"
    if not Path(out).exists():
        raise ParameterError(f"{what} = {str(out)!r} does not exist (a generated set: a folder "
                             f"written by `rodpump dataset generate`)")
    if not p.is_file():
        raise ParameterError(f"{what} = {str(out)!r} is not a generated set (no manifest.json)")
    try:
        man = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as e:
        raise ParameterError(f"{what} = {str(out)!r}: manifest.json is unreadable ({e})") from None
    if man.get("format") != FORMAT:
        raise ParameterError(f"{what} = {str(out)!r}: manifest format {man.get('format')!r} is not "
                             f"{FORMAT!r}")
    shards = man.get("shards")
    if not isinstance(shards, list):
        raise ParameterError(f"{what} = {str(out)!r}: manifest.json has no list of shards")
    for e in shards:
        manifest_shard_file(out, e, what)
    return man


def check_set_folder(out) -> None:
    """Refuse ``out`` for a generation unless it is absent, empty, a set to resume (its
    manifest.json is a rodpump dataset manifest) or the start of one (only ``.lock`` and
    ``shards/``): the output-folder policy of every rodpump command; a generation never
    writes over a manifest.json or a folder of the user's."""
    out = Path(out)
    if not out.is_dir():
        return
    names = sorted(os.listdir(out))
    if not names or set(names) <= {".lock", SHARD_DIR}:
        return
    if "manifest.json" in names:
        try:
            read_manifest(out)
            return
        except ParameterError as e:
            raise ParameterError(f"--out = {str(out)!r} holds a manifest.json that is not a "
                                 f"rodpump dataset's ({str(e).split(': ', 1)[-1]}); give a new "
                                 f"or empty folder, or a set to resume") from None
    shown = ", ".join(names[:4]) + (", ..." if len(names) > 4 else "")
    raise ParameterError(f"--out = {str(out)!r} holds files that are not a rodpump dataset "
                         f"({shown}); give a new or empty folder, or a set to resume")


def manifest_shard_file(out, entry, what: str = "DIR") -> Path:
    """The file of a manifest's shard entry, which must lie in the set's ``shards/`` folder
    (a manifest naming ``../../etc/passwd`` or an absolute path is refused)."""
    f = entry.get("file") if isinstance(entry, dict) else None
    base = (Path(out) / SHARD_DIR).resolve()
    ok = isinstance(f, str) and f and "\x00" not in f and not Path(f).is_absolute()
    if ok:
        q = (Path(out) / f).resolve()
        ok = q.parent == base and q.name.startswith("part-") and q.suffix == ".parquet"
    if not ok:
        raise ParameterError(f"{what} = {str(out)!r}: manifest.json names the shard file {f!r}, "
                             f"which is not a part-*.parquet file in the set's {SHARD_DIR}/ "
                             f"folder; refused (the manifest was edited or is not this set's)")
    return q


@contextlib.contextmanager
def exclusive(out: Path):
    """Hold ``out/.lock`` so that two generations never write one set at once (filelock:
    POSIX and Windows)."""
    from filelock import FileLock, Timeout

    Path(out).mkdir(parents=True, exist_ok=True)
    fl = FileLock(str(Path(out) / ".lock"), timeout=0, thread_local=False)
    try:
        fl.acquire(timeout=0)
    except Timeout:
        raise ParameterError(f"--out = {str(out)!r} is being written by another generation "
                             f"right now; wait for it or choose another folder") from None
    try:
        yield
    finally:
        fl.release()


def load(out, columns=None, *, with_failures: bool = False, what: str = "DIR"):
    """The samples of a generated set as a :class:`pandas.DataFrame`, sorted by index.

    Parameters
    ----------
    out : path  Folder written by :func:`rodpump.dataset.generate`.
    columns : list of str, optional  Read only these columns (``index`` is always read).
    what : str  The option that named ``out`` (``--data``), for the messages.

    Returns
    -------
    pandas.DataFrame
        One row per sample: ``sample_id``, ``well_id``, ``state``, ``states``, ``severity``,
        ``params`` (JSON), summary figures and the curves as NumPy arrays (see
        ``rodpump.dataset.sample.CURVE_COLUMNS``).  With ``with_failures=True`` a tuple
        ``(samples, failures)``, the second a DataFrame of the manifest's failures.
    """
    import pandas as pd

    man = read_manifest(out, what)
    files = [str(manifest_shard_file(out, e, what)) for e in man["shards"]]
    cols = None
    if columns is not None:
        bad = [c for c in columns if c not in SCHEMA.names]
        if bad:
            raise ParameterError(f"columns = {bad[0]!r} is not a column of the set "
                                 f"(have: {', '.join(SCHEMA.names)})")
        cols = ["index"] + [c for c in columns if c != "index"]
    if files:
        try:
            tab = pq.ParquetDataset(files).read(columns=cols)
        except (pa.ArrowException, OSError) as e:   # a truncated or overwritten shard
            why = (str(e).splitlines() or [type(e).__name__])[0]
            raise ParameterError(
                f"{what} = {str(out)!r}: a shard is unreadable ({why[:160]}); `rodpump dataset "
                f"generate` with the same --out and options rewrites it") from None
    else:
        tab = SCHEMA.empty_table() if cols is None else SCHEMA.empty_table().select(cols)
    df = tab.to_pandas().sort_values("index", kind="stable").reset_index(drop=True)
    if "sensors" in df.columns:  # no measurement: None (pandas' string dtype would give NaN)
        df["sensors"] = df["sensors"].astype(object).where(df["sensors"].notna(), None)
    if with_failures:
        return df, pd.DataFrame(man["failures"], columns=list(FAILURE_KEYS))
    return df


def curves(df, column: str) -> np.ndarray:
    """A list column of :func:`load`'s frame as a 2-D array (samples x points)."""
    if len(df) == 0:
        return np.empty((0, 0), dtype=np.float32)
    return np.stack(df[column].to_numpy())
