"""What the reader returns and what it passes between its parts.

:class:`Measured` is the result of :func:`rodpump.measured.read_measured` (a card or a power
curve, SI); :class:`_Table` is a container's table before interpretation (header, numbers,
metadata); ``ACCEPTED`` ends every refusal that is about the file's format.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rodpump.errors import ParameterError

MAX_BYTES = 50_000_000

ACCEPTED = ("accepted: CSV/TSV/text tables, JSON, .xlsx, .mat, .npy/.npz or Parquet with "
            "position and load columns (a card) or time and power columns (a power curve); "
            "see docs/diagnosis.md, 'Input files'")


@dataclass(frozen=True)
class Measured:
    """A measured card or power curve, SI.

    Attributes
    ----------
    kind : {"card", "power"}
    position_m, load_N : ndarray or None  Card samples [m], [N] (``meta["position_normalised"]``:
        position as a fraction of an unknown stroke [-]).
    t_s : ndarray or None  Time of each sample [s] (cards may have one too).
    power_W : ndarray or None  Motor active power [W] (negative: regeneration).
    crank_angle_rad : ndarray or None  [rad].
    meta : dict  Format, columns, units found or guessed (``units``, ``units_guessed``,
        ``notes``), metadata lines (``spm``, ``stroke_m``, ``sample_rate_Hz`` ...).
    """
    kind: str
    position_m: np.ndarray | None = None
    load_N: np.ndarray | None = None
    t_s: np.ndarray | None = None
    power_W: np.ndarray | None = None
    crank_angle_rad: np.ndarray | None = None
    meta: dict = field(default_factory=dict)

    @property
    def units_note(self) -> str | None:
        """``"units guessed: in, lb"`` when a unit was guessed, else None."""
        g = self.meta.get("units_guessed")
        return f"units guessed: {g}" if g else None


@dataclass
class _Table:
    header: list[str] | None
    data: np.ndarray
    meta: dict
    first_line: int = 1       # file line of the first data row (messages)


def as_card(m: Measured, name: str = "input") -> tuple[np.ndarray, np.ndarray]:
    """Position and load of a card [m], [N]; refuses a power curve in one line."""
    if m.kind != "card":
        raise ParameterError(f"{name} holds a power curve (time, power), not a card "
                             f"(position, load)")
    return m.position_m, m.load_N
