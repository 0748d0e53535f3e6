"""Campaigns: walks as populations, over patients, protocols, noise seeds
and settings, run on this machine's cores or on a Ray cluster.

- :mod:`.spec`: the TOML file of factors and its rows (one walk each, with
  an id that is a digest of its arguments);
- :mod:`.runners`: local worker processes or Ray tasks, a timeout per walk;
- :mod:`.store`: one Parquet file per finished walk, so a run resumes;
- :mod:`.engine`: :func:`run`, with a progress bar;
- :mod:`.report`: per cell the probability of standing with its 95 % Wilson
  interval, tables and the Fig. 6 heat maps.

>>> from rehab import campaign
>>> spec = '''
... [walk]
... plant = "lip"
... steps = 2
... [factors]
... strategy = ["op", "tr"]
... '''
>>> [r.walk["strategy"] for r in campaign.parse(spec).rows]
['op', 'tr']
"""

from .engine import RunSummary, run
from .report import Cell, cells, report, wilson
from .spec import Campaign, Row, SpecError, load, parse
from .store import StoreError, load_table

__all__ = [
    "Campaign",
    "Cell",
    "Row",
    "RunSummary",
    "SpecError",
    "StoreError",
    "cells",
    "load",
    "load_table",
    "parse",
    "report",
    "run",
    "wilson",
]
