"""The sampling plan: which well and which working state(s) sample ``index`` gets.

Everything here is a pure function of ``(config, index)``: sample ids, wells, states and
severities are derived from ``(seed, index)`` alone (NumPy ``SeedSequence``), so any worker
can compute any sample, in any order, and a resumed generation produces exactly the rows an
uninterrupted one would.

Wells come from :func:`rodpump.states.population.sample_well` (``per_well`` consecutive
samples share one well), states from :func:`rodpump.states.list_states` and are applied
with :func:`rodpump.states.apply_states`.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

import numpy as np

from rodpump.errors import ParameterError
from rodpump.simulator.well import WellParams

#: salt of the per-sample random stream (keeps it apart from other users of the seed)
_SALT = 0x8D47A5


def states_source() -> str:
    """Where wells and states come from (recorded in the manifest)."""
    return "rodpump.states"


def available_states() -> list:
    """State objects (``name``, ``description``, ``severity_min``, ``severity_max``)."""
    from rodpump.states import list_states

    return list(list_states())


@dataclass(frozen=True)
class DatasetConfig:
    """What defines the content of a generated set (everything but ``n`` and the executor).

    Parameters
    ----------
    seed : int  Seed of the whole set [-].
    states : tuple of str
        Entries to draw the working state from, uniformly; an entry may combine states
        with ``+`` (``"gas_interference+travelling_valve_leak"``).  Empty: every state.
    n_points : int  Points per resampled cycle (uniform in time over the last cycle) [-].
    per_well : int  Consecutive samples that share one well (drawn in different states) [-].
    n_elements : int or None  Rod elements (``None``: the population's choice) [-].
    measurement : bool  Also store what field sensors would record (seeded sensor models of
        :mod:`rodpump.states.measurement`: noise, quantization, 100-250 card samples,
        inclinometer or crank-switch position, sampled and filtered wattmeter).
    max_cycles : int  Cycles after which a sample without a periodic state is recorded as a
        failure (the simulator's own limit is 40; in generated sets 9 of 10 samples settle
        in <= 12 cycles, and the few that oscillate would cost a third of the run) [-].
    """

    seed: int = 0
    states: tuple = ()
    n_points: int = 200
    per_well: int = 4
    n_elements: int | None = None
    measurement: bool = True
    max_cycles: int = 25

    def __post_init__(self):
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) \
                or not 0 <= int(self.seed) < 2**63:
            raise ParameterError(f"--seed = {self.seed!r} is not an integer in [0, 2^63)")
        object.__setattr__(self, "seed", int(self.seed))
        if not 16 <= self.n_points <= 4096:
            raise ParameterError(f"--points = {self.n_points} is outside the allowed range [16, 4096]")
        if not 1 <= self.per_well <= 1000:
            raise ParameterError(f"--per-well = {self.per_well} is outside the allowed range [1, 1000]")
        if not 3 <= self.max_cycles <= 1000:
            raise ParameterError(
                f"--max-cycles = {self.max_cycles} is outside the allowed range [3, 1000]")
        if self.n_elements is not None and not 3 <= self.n_elements <= 500:
            raise ParameterError(
                f"--elements = {self.n_elements} is outside the allowed range [3, 500]")
        states = tuple(self.states) if self.states else tuple(s.name for s in available_states())
        from rodpump.states import parse_state_spec

        for entry in states:
            try:
                parse_state_spec(entry)
            except ParameterError as e:
                raise ParameterError(f"--states entry {entry!r}: {e}") from None
        object.__setattr__(self, "states", tuple(s.strip() for s in states))

    def to_dict(self) -> dict:
        return dataclasses.asdict(self) | {"states": list(self.states)}

    @classmethod
    def from_dict(cls, d: dict) -> DatasetConfig:
        d = dict(d)
        d["states"] = tuple(d.get("states", ()))
        return cls(**d)


@dataclass(frozen=True)
class SamplePlan:
    """One planned sample: its labels and the parameter set to simulate."""

    index: int
    sample_id: str
    well_id: int           #: well k of the population of this seed (sample_well(seed, k))
    state: str             #: primary (first) state
    states: tuple          #: all states of the sample
    severities: tuple      #: severity of each state, same order (in each state's unit)
    labels: tuple          #: multi-label record: union of the states' labels (() normal)
    spec: str              #: ``"name:sev+name:sev"`` as given to ``apply_states``
    params: WellParams


def sample_id(seed: int, index: int) -> str:
    """Stable id of sample ``index`` of the set with ``seed`` (same after any resume)."""
    return f"{int(seed)}-{int(index):08d}"


def _rng(seed: int, index: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(index), _SALT]))


@lru_cache(maxsize=64)
def _well(seed: int, k: int, n_elements: int | None) -> WellParams:
    """Well ``k`` of the population (cached: consecutive samples of a task share it)."""
    from rodpump.states.population import sample_well

    return sample_well(seed, k, n_elements=n_elements)


def plan_sample(cfg: DatasetConfig, index: int) -> SamplePlan:
    """The well, states and severities of sample ``index`` (pure function of cfg, index).

    Raises ParameterError / SimulationError if the well or state cannot be built (the
    generator records that as a failure of this sample).
    """
    index = int(index)
    rng = _rng(cfg.seed, index)
    entry = cfg.states[int(rng.integers(len(cfg.states)))]
    well_k = index // cfg.per_well
    by_name = {s.name: s for s in available_states()}
    names, sevs = [], []
    for part in entry.split("+"):
        nm, _, fixed = part.partition(":")
        nm = nm.strip()
        st = by_name[nm]
        lo, hi = (float(v) for v in st.drawn_range)
        u = float(rng.uniform())  # always drawn: the stream does not depend on `fixed`
        sev = float(fixed) if fixed else lo + (hi - lo) * u
        names.append(nm)
        sevs.append(float(f"{sev:.4g}"))  # what the spec string says, exactly
    spec = "+".join(f"{n}:{s:.4g}" for n, s in zip(names, sevs, strict=True))
    from rodpump.states import apply_states, parse_state_spec

    well = _well(cfg.seed, well_k, cfg.n_elements)
    p = apply_states(well, spec)
    sim = p.simulation
    if sim.max_cycles > cfg.max_cycles:
        p = p.replace(simulation=dataclasses.replace(
            sim, max_cycles=cfg.max_cycles, min_cycles=min(sim.min_cycles, cfg.max_cycles)))
    labels = parse_state_spec(spec).labels
    return SamplePlan(index=index, sample_id=sample_id(cfg.seed, index),
                      well_id=well_k, state=names[0], states=tuple(names),
                      severities=tuple(sevs), labels=tuple(labels), spec=spec, params=p)


#: sources whose change changes the samples (the "physics version" of a set)
_PHYSICS_PARTS = ("simulator", "states", "drive", "presets", "config.py", "units.py",
                  "dataset/plan.py", "dataset/sample.py")


def physics_hash() -> str:
    """Hash of the sources that determine sample content (simulator, states, presets, ...).

    A set is only resumed or extended by the same physics; a changed hash means the set
    must be regenerated (into a new folder).
    """
    root = resources.files("rodpump")
    h = hashlib.sha1()
    files = []
    for part in _PHYSICS_PARTS:
        node = root.joinpath(part)
        if node.is_file():
            files.append((part, node))
        elif node.is_dir():
            files += _walk(node, part)
    for rel, node in sorted(files, key=lambda x: x[0]):
        h.update(rel.encode())
        h.update(node.read_bytes())
    return h.hexdigest()[:16]


def _walk(node, rel):
    out = []
    for c in node.iterdir():
        r = f"{rel}/{c.name}"
        if c.is_dir():
            if c.name != "__pycache__":
                out += _walk(c, r)
        elif c.name.endswith((".py", ".toml", ".json")):
            out.append((r, c))
    return out


def config_json(cfg: DatasetConfig) -> str:
    return json.dumps(cfg.to_dict(), sort_keys=True)
