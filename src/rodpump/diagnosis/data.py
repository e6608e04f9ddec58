"""Turning labelled samples (a :func:`rodpump.dataset.load` DataFrame, a list of sample
dicts, or files) into the fixed-size model inputs, and reading measured files.

Column names accepted (the first present wins), so that sets of :mod:`rodpump.dataset`,
of :mod:`rodpump.states.extra_wells` and the simulator's own curve names all work:

* power: ``power_W`` | ``motor_active_power_W`` | ``motor_power_W``; time ``t_s``; crank
  angle ``crank_angle_rad`` (optional);
* card: ``position_m`` | ``polished_rod_position_m`` | ``card_position_m`` and ``load_N`` |
  ``polished_rod_load_N`` | ``card_load_N``;
* label ``state``; group ``well_id``.

Sets of :mod:`rodpump.dataset` also hold what field sensors record (``meas_power_t_s,
meas_power_W``: the wattmeter; ``meas_position_m, meas_load_N``: the dynamometer, 100-250
samples, see :mod:`rodpump.states.measurement`).  With ``measured=True`` those are used
(falling back to the true curves for a row without them): that is what the shipped models
are trained on, since it is what a user gives them.  :func:`remeasure` draws further
sensor realisations of the true curves (training-time augmentation).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rodpump.diagnosis.features import card_row
from rodpump.diagnosis.signals import N_POWER, power_cycle
from rodpump.errors import ParameterError

POWER_COLS = ("power_W", "motor_active_power_W", "motor_power_W", "power_w")
TIME_COLS = ("t_s", "time_s")
ANGLE_COLS = ("crank_angle_rad",)
POS_COLS = ("position_m", "polished_rod_position_m", "card_position_m", "surface_position_m")
#: file name endings taken from a folder given to ``predict``
INPUT_SUFFIXES = (".csv", ".tsv", ".txt", ".dat", ".prn", ".asc", ".json", ".xlsx", ".xlsm",
                  ".dyn", ".npy", ".npz", ".mat", ".parquet")
LOAD_COLS = ("load_N", "polished_rod_load_N", "card_load_N", "surface_load_N")


def _get(row, names, what=None):
    for n in names:
        try:
            v = row[n]
        except (KeyError, IndexError, TypeError):
            continue
        if v is None:
            continue
        return v
    if what is not None:
        raise ParameterError(f"sample has no {what} column (looked for {', '.join(names)})")
    return None


def _rows(samples):
    """Iterate rows as mappings (DataFrame rows or dicts)."""
    if hasattr(samples, "iterrows"):
        for _, r in samples.iterrows():
            yield r
    else:
        yield from samples


MEAS_POWER = ("meas_power_t_s", "meas_power_W")
MEAS_CARD = ("meas_position_m", "meas_load_N")


def _measured(r, keys):
    """The measured columns ``keys`` of row ``r`` if all present and non-empty, else None."""
    out = []
    for k in keys:
        try:
            v = r[k]
        except (KeyError, IndexError, TypeError):
            return None
        if v is None or (hasattr(v, "__len__") and len(v) == 0):
            return None
        out.append(v)
    return out


def power_matrix(samples, n: int = N_POWER, use_angle: bool = True,
                 measured: bool = False) -> np.ndarray:
    """``(n_samples, n)`` power curves of one cycle on a uniform phase grid.

    ``measured=True``: the wattmeter record (``meas_power_t_s, meas_power_W``) where a row
    has one (no crank angle: a wattmeter does not record it)."""
    out = []
    for r in _rows(samples):
        m = _measured(r, MEAS_POWER) if measured else None
        if m is not None:
            out.append(power_cycle(m[0], m[1], None, n))
            continue
        t = _get(r, TIME_COLS, "time")
        p = _get(r, POWER_COLS, "power")
        a = _get(r, ANGLE_COLS) if use_angle else None
        out.append(power_cycle(t, p, a, n))
    return np.asarray(out).reshape(-1, n)


def card_matrix(samples, measured: bool = False) -> np.ndarray:
    """``(n_samples, 2 N + 2)`` card rows (see :class:`~rodpump.diagnosis.transformers.CardFeatures`).

    ``measured=True``: the dynamometer record (``meas_position_m, meas_load_N``) where a row
    has one."""
    out = []
    for r in _rows(samples):
        m = _measured(r, MEAS_CARD) if measured else None
        if m is None:
            m = (_get(r, POS_COLS, "card position"), _get(r, LOAD_COLS, "card load"))
        out.append(card_row(m[0], m[1]))
    return np.asarray(out)


def _upsample_periodic(t, y, m):
    """One periodic cycle sampled at ``t`` (uniform) on ``m`` points (Fourier interpolation)."""
    y = np.asarray(y, float)
    n = y.size
    Y = np.fft.rfft(y)
    out = np.fft.irfft(Y, n=m) * (m / n)
    T = (t[-1] - t[0]) * n / (n - 1)
    return t[0] + T * np.arange(m) / m, out, T


def remeasure(row, seed: int, extra_noise: bool = True) -> dict:
    """Another field measurement of a sample's true curves (training-time augmentation).

    The true cycle (``t_s, power_W, current_A, position_m, load_N``, uniform in time) is
    measured again by :func:`rodpump.states.measurement.measure_card` and
    :func:`~rodpump.states.measurement.measure_power` with sensor settings drawn from
    ``seed`` (load cell gain/offset/noise/bits/bandwidth, 100-250 samples, ideal,
    inclinometer or crank-switch position; wattmeter rate, averaging filter, gain, noise,
    bits), both records started at a random point of the cycle.  With ``extra_noise`` one
    copy in three also gets white noise beyond the sensor model (0.5-3 % of the range on
    load and power, 0.2-1 % of the stroke on position), so that the models stay usable on
    noisier field records.  Returns a dict with the row's label columns and the measured
    ``meas_*`` columns.
    """
    import json as _json

    from rodpump.states.measurement import PowerSensor, measure_card, measure_power

    rng = np.random.default_rng([int(seed) & 0xFFFFFFFF, 0xA06])
    t = np.asarray(_get(row, TIME_COLS, "time"), float)
    P = np.asarray(_get(row, POWER_COLS, "power"), float)
    x = np.asarray(_get(row, POS_COLS, "card position"), float)
    F = np.asarray(_get(row, LOAD_COLS, "card load"), float)
    cur = _get(row, ("current_A",))
    # a finer time grid (Fourier interpolation of the periodic cycle) so that a wattmeter of
    # up to 100 Hz and the sensors' filters see a continuous signal; start anywhere
    m = max(1000, t.size)
    tg, Pg, T = _upsample_periodic(t, P, m)
    k = int(rng.integers(m))
    Pg = np.roll(Pg, -k)
    Ig = np.roll(_upsample_periodic(t, cur, m)[1], -k) if cur is not None else None
    rated = None
    try:
        rated = float(_json.loads(row["params"])["motor"]["rated_power_W"])
    except (KeyError, TypeError, ValueError, IndexError):
        rated = None
    sd = int(rng.integers(2**31))
    try:
        mp = measure_power(tg, Pg, Ig, seed=sd, rated_power_W=rated)
    except ParameterError:
        mp = measure_power(tg, Pg, Ig, seed=sd, rated_power_W=rated,
                           sensor=PowerSensor(rate_Hz=min(50.0, 0.99 * m / T)))
    mc = measure_card(x, F, t, seed=sd)
    xm, Fm = mc.position_m, mc.load_N
    Pm = mp.power_W
    if extra_noise and rng.uniform() < 1.0 / 3.0:
        # beyond the sensor model (augmentation): vibration, a worn load cell, a noisy
        # clamp-on wattmeter; white noise of 0.5-3 % of the range on load and power and
        # 0.2-1 % of the stroke on position
        Fm = Fm + rng.normal(0.0, rng.uniform(0.005, 0.03) * np.ptp(Fm), Fm.size)
        xm = xm + rng.normal(0.0, rng.uniform(0.002, 0.01) * np.ptp(xm), xm.size)
        Pm = Pm + rng.normal(0.0, rng.uniform(0.005, 0.03) * np.ptp(Pm), Pm.size)
    j = int(rng.integers(xm.size))
    out = {k2: _get(row, (k2,)) for k2 in ("sample_id", "well_id", "state", "states",
                                              "severity", "spec", "params")}
    out.update(meas_power_t_s=mp.t_s - mp.t_s[0], meas_power_W=Pm,
               meas_position_m=np.roll(xm, -j), meas_load_N=np.roll(Fm, -j))
    return out


def augmented(samples, k: int, seed: int = 0, progress=None) -> list:
    """The samples (their own measurement first) plus ``k - 1`` further measurements of each
    (:func:`remeasure`); ``k = 1`` returns the rows unchanged."""
    rows = [r.to_dict() if hasattr(r, "to_dict") else dict(r) for r in _rows(samples)]
    if k <= 1:
        return rows
    out = []
    for i, r in enumerate(rows):
        out.append(r)
        for j in range(1, k):
            out.append(remeasure(r, seed * 1_000_003 + i * 64 + j))
        if progress and (i + 1) % 1000 == 0:
            progress(f"augmented {i + 1}/{len(rows)} samples")
    return out


def labels(samples) -> np.ndarray:
    return np.asarray([str(_get(r, ("state",), "state")) for r in _rows(samples)], dtype=object)


def groups(samples) -> np.ndarray:
    return np.asarray([int(_get(r, ("well_id",), "well_id")) for r in _rows(samples)])


def load_samples(path, what: str = "--data", trust_pickle: bool = False):
    """Labelled samples from a dataset folder written by :mod:`rodpump.dataset` or a
    Parquet file of sample rows (:func:`write_samples`), as a pandas DataFrame.

    A pickle (a ``.pkl`` file, or a folder of ``well-*.pkl`` files, one a well) runs any
    code it holds while it
    is read: it is refused unless ``trust_pickle`` (``--trust-pickle``) says the caller made
    it (:func:`rodpump.diagnosis.pickles.refuse_pickle`)."""
    from rodpump.diagnosis.pickles import is_pickle, refuse_pickle

    p = Path(path)
    if not p.exists():
        raise ParameterError(f"{what} = {str(path)!r} does not exist")
    if p.is_dir() and any(p.glob("well-*.pkl")):
        if not trust_pickle:
            refuse_pickle(path, what)
        import pickle

        out = []
        for f in sorted(p.glob("well-*.pkl")):
            with open(f, "rb") as fh:
                out += pickle.load(fh)[0]
        return out
    if p.is_dir():
        try:
            from rodpump.dataset import load
        except ImportError:
            raise ParameterError(f"{what} = {str(path)!r} is a directory but rodpump.dataset "
                                 "is not installed to read it") from None
        return load(p, what=what)
    if p.suffix.lower() == ".parquet":
        return read_samples_parquet(p, what)
    if is_pickle(p):
        if not trust_pickle:
            refuse_pickle(path, what)
        import pickle

        with open(p, "rb") as f:
            obj = pickle.load(f)
        return obj[0] if isinstance(obj, tuple) else obj
    raise ParameterError(f"{what} = {str(path)!r}: expected a dataset folder (rodpump "
                         "dataset generate) or a .parquet file of samples")


def write_samples(rows, path) -> None:
    """Labelled sample rows (dicts: scalars, strings, arrays, lists of strings) as one
    Parquet file (atomically), which :func:`load_samples` (``--data``, ``--extra-data``)
    reads; a format that holds data only (no code runs when it is read)."""
    import os
    import tempfile

    import pyarrow as pa
    import pyarrow.parquet as pq

    def plain(v):
        if isinstance(v, np.ndarray):
            return v.tolist()
        if isinstance(v, np.generic):
            return v.item()
        if isinstance(v, dict):
            import json

            return json.dumps(v, sort_keys=True, default=str)
        return v

    table = pa.Table.from_pylist([{k: plain(v) for k, v in r.items()} for r in rows])
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=p.name + ".", suffix=".tmp")
    os.close(fd)
    try:
        pq.write_table(table, tmp, compression="zstd")
        os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def read_samples_parquet(path, what: str = "--data"):
    """The rows of a Parquet file of samples (:func:`write_samples`) as a DataFrame whose
    list columns are numpy arrays; one-line refusal of a file that is not Parquet."""
    import pyarrow.parquet as pq

    try:
        df = pq.read_table(str(path)).to_pandas()
    except (OSError, ValueError, TypeError) as e:
        raise ParameterError(f"{what} = {str(path)!r} is not a readable Parquet file of "
                             f"samples ({str(e).splitlines()[0][:80] if str(e) else e})") \
            from None
    except Exception as e:  # noqa: BLE001 - pyarrow raises its own ArrowException kinds
        raise ParameterError(f"{what} = {str(path)!r} is not a readable Parquet file of "
                             f"samples ({type(e).__name__})") from None
    for c in df.columns:
        if df[c].dtype == object and len(df) and isinstance(df[c].iloc[0], np.ndarray) \
                and df[c].iloc[0].dtype != object:
            df[c] = [np.asarray(v, dtype=float) if v is not None else None for v in df[c]]
    return df


# ---------------------------------------------------------------------------
# measured files: CSV (header or not) of a power curve or a card
# ---------------------------------------------------------------------------



def read_measurement(path, units: str | None = None, source: str | None = None,
                     **options) -> dict:
    """Read a measured power curve (``t_s, power_W``) or card (``position_m, load_N``).

    The reading itself is :func:`rodpump.measured.read_measured` (the one reader of measured
    files: headers with units such as ``Position (in)``, ``Load, lbs``, ``Power (kW)``,
    headerless files, decimal commas, metadata lines).  With ``units="field"`` columns
    without a unit are in inches and pounds; ``units="si"`` m and N; power curves are in s
    and W unless the header says otherwise.  Empty cells and ``nan`` are missing samples.

    ``options`` go to :func:`~rodpump.measured.read_measured` (``position_unit``,
    ``load_unit``, ``time_unit``, ``power_unit``, ``sample_rate_Hz``, ``stroke_m``).

    Returns a dict with ``kind`` ("power" or "card"), the arrays (SI) and ``meta`` (how the
    file was read: ``units``, ``units_guessed``, ``notes``, ...).  Malformed files raise
    :class:`ParameterError` with one line naming the file and the problem.
    """
    from rodpump.measured import read_measured

    m = read_measured(path, source=source, units=units, what="input", **options)
    if m.kind == "card":
        return {"kind": "card", "position_m": m.position_m, "load_N": m.load_N,
                "meta": m.meta}
    return {"kind": "power", "t_s": m.t_s, "power_W": m.power_W,
            "crank_angle_rad": m.crank_angle_rad, "meta": m.meta}


def read_measurements(path, units: str | None = None, source: str | None = None,
                      **options) -> list[dict]:
    """Every record of a measured file (:func:`rodpump.measured.read_measured_all`: a file
    of one card per row or a JSON list of cards gives several), as :func:`read_measurement`
    dicts; ``meta["record"]`` names each record of a file of several (a file with a card
    and the motor power gives both, unless ``source`` says which).  A record that is
    refused is its :class:`ParameterError` in the list (its ``record`` attribute names it),
    so that one bad card of a file does not hide the others."""
    from rodpump.measured import read_measured_all

    out: list = []
    for m in read_measured_all(path, source=source, units=units, what="input",
                               errors="keep", both=True, **options):
        if isinstance(m, ParameterError):
            out.append(m)
        elif m.kind == "card":
            out.append({"kind": "card", "position_m": m.position_m, "load_N": m.load_N,
                        "meta": m.meta})
        else:
            out.append({"kind": "power", "t_s": m.t_s, "power_W": m.power_W,
                        "crank_angle_rad": m.crank_angle_rad, "meta": m.meta})
    return out
