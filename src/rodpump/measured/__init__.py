"""Measured files at the edge: dynamometer cards and motor power curves as fields write them.

One reader for every command that takes a measured card or power curve (``rodpump diagnose
predict``, ``rodpump analyze``, the GUI's upload), so that they accept the same files and
refuse the same files with the same one-line messages.  The format is found from the
content, not the file name.

What a field file may look like (all of these are read):

* delimited text: comma, semicolon, tab or whitespace; a decimal comma with ``;``, tab or
  whitespace delimiters (``1,25;4567,8``) or in quoted cells; thousands separators in
  quoted cells (``"12,345.6"``); a trailing delimiter; UTF-8 (with or without BOM) or
  Latin-1/Windows-1252 text;
* JSON: an object of equal-length arrays (``{"position_in": [...], "load_lb": [...]}``,
  nested one level, e.g. ``{"well": "A", "card": {...}}``), a list of records
  (``[{"t_s": 0, "power_kW": 11.2}, ...]``), pandas' ``split`` layout (``columns`` +
  ``data``) or a list of ``[position, load]`` pairs; top-level scalars are metadata and a
  ``units`` object gives column units (``{"position": "in", "load": "lb"}``);
* Excel ``.xlsx`` (every sheet holding a table; read with openpyxl); NumPy ``.npy`` /
  ``.npz``, MATLAB ``.mat`` (scipy.io) and Parquet (pandas) files of named arrays;
* comment lines starting with ``#``, ``//`` or ``!``; ``key: value`` / ``key = value`` /
  ``key,value`` metadata lines before the table (``SPM``, ``Stroke: 86 in``, ``Period``,
  ``Sample rate: 100 Hz`` / ``Sampling interval: 10 ms``, ``Units: field``,
  ``Load unit: klb`` ... are used; all are kept in :attr:`Measured.meta`);
* a header row naming the columns, with or without units: ``position_m``,
  ``Position (in)``, ``POS_IN``, ``Polished Rod Position [ft]``, ``Displacement [m]``,
  ``x``, ``Load, lbs``, ``LOAD_KLB``, ``Force [kN]``, ``F``, ``PRL``, ``Time (s)``,
  ``t_ms``, ``Timestamp``, ``Power (kW)``, ``Crank angle [deg]``, ``Sample`` ...; surface
  (polished rod) columns are preferred to downhole/pump ones;
* or no header: two numeric columns (position and load for a card, time and power for a
  power curve: a strictly increasing first column is a time base), or three (time,
  position, load), a first column of sample numbers is skipped; one column of power with a
  sampling rate;
* the card written row-wise (``Position (in),0,1.2,...`` then ``Load (lb),...``);
* time as numbers or as date-times / times of day (``2024-03-01T12:00:00.125``,
  ``01.03.2024 12:00:00,125``, ``12:00:00.125``, ``00:07.5``); or a sample number with the
  sampling rate in a metadata line (or ``sample_rate_Hz=``);
* loads in N, kN, daN, lb, klb, kgf, tf; positions in m, cm, mm, in, ft or as a fraction /
  percent of the stroke (scaled by a ``Stroke`` line when there is one); power in W, kW,
  hp (negative power: regeneration, kept); time in s, ms, min;
* empty cells and ``nan`` / ``NA`` / ``null`` are missing samples (kept as NaN: the consumer
  decides what to do with them);
* a card record with more than one stroke (or a stroke and a bit): the last complete cycle,
  bottom to bottom, is the card (``meta["cycles_in_file"]``: the record's length in
  cycles).
* a card with a time base whose position axis is upside down (the load higher while the
  position falls: negative net work in time order, a sensor mounted the other way or depth
  counted downwards) is flipped, with a note (:mod:`~rodpump.measured.axis`); without a time
  base a card is read as written.

Units: an override (``position_unit=`` ...) wins, then a unit in the column name, then a
metadata line, then ``units="field"`` (in, lb) / ``"si"`` (m, N); with no unit anywhere the
unit is guessed from physically possible values (a polished-rod stroke of 0.23-9 m, a
peak load of a few kN to a few MN; ranges up to 9 are m, 9-400 in, 400-12000
mm), a motor drawing more than 500 W, a sampling interval
below 0.5 s) and the guess is recorded: ``meta["units_guessed"]`` (e.g. ``"in, lb"``)
and a sentence in ``meta["notes"]``.  Everything returned is SI; every conversion goes
through :func:`rodpump.units.parse_quantity`.

The package, one module a step (all names below are importable from ``rodpump.measured``):

* :mod:`~rodpump.measured.reader`: :func:`read_measured` / :func:`read_measured_all`, the
  entry points; the container found from the content;
* containers -> tables: :mod:`~rodpump.measured.text` (delimited text; cells and sniffing in
  :mod:`~rodpump.measured.cells`, metadata lines in :mod:`~rodpump.measured.meta`),
  :mod:`~rodpump.measured.jsonfile`, :mod:`~rodpump.measured.xlsx`,
  :mod:`~rodpump.measured.binary` (npy/npz, mat, Parquet);
* :mod:`~rodpump.measured.layouts`: several records in one table (one card a row, column pairs);
* :mod:`~rodpump.measured.columns` (which column is which quantity, ``--columns``) and
  :mod:`~rodpump.measured.units` (unit spellings -> :mod:`rodpump.units`);
* :mod:`~rodpump.measured.interpret`: a table -> :class:`Measured` in SI, units given or
  guessed; :mod:`~rodpump.measured.headerless`: columns told from their values;
* :mod:`~rodpump.measured.cycles`: stroke bottoms, the last complete cycle;
  :mod:`~rodpump.measured.axis`: an upside-down position axis;
* :mod:`~rodpump.measured.base`: :class:`Measured`, the table type, ``ACCEPTED``.
"""

from __future__ import annotations

# the names other modules import from rodpump.measured (MAX_BYTES, _KNOWN: semi-public)
from rodpump.measured.base import ACCEPTED, MAX_BYTES, Measured, as_card  # noqa: F401
from rodpump.measured.columns import parse_columns, split_column_name
from rodpump.measured.cycles import last_full_cycle, stroke_bottoms
from rodpump.measured.reader import read_measured, read_measured_all
from rodpump.measured.units import _KNOWN, canonical_unit  # noqa: F401

__all__ = ["ACCEPTED", "Measured", "as_card", "canonical_unit", "last_full_cycle",
           "parse_columns", "read_measured", "read_measured_all", "split_column_name",
           "stroke_bottoms"]
