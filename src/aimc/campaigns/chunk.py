"""One chunk of a campaign: some landings of one cell flown as one batch, the work a Dask worker
does (:func:`fly_chunk`).

The landings fly through :func:`aimc.autoland.fly`'s batch path, each member with its own seed
and mean wind (:mod:`aimc.campaigns.seeds`), so a landing's numbers do not depend on the chunk
it flies in. Our engine's chunks fly the compiled loop (``compiled=True``), whose landings are
bit for bit the object path's in any process (``tests/test_compiled.py``); JSBSim's fly the
object path. A worker designs the autopilot once per aircraft and keeps it.
"""

from __future__ import annotations

import hashlib

import numpy as np
import pyarrow as pa

from .._jit import PARALLEL_BATCH, threads
from ..autoland import design_autopilot, fly
from ..autoland.landing import default_design
from ..uav.faults import parse_faults
from .seeds import landing_seeds, sampled_winds
from .spec import CampaignSpec, Cell
from .store import BOOL_COLUMNS, METRIC_COLUMNS, SCHEMA

#: The largest chunk: one batch below the size from which the object path's kernels take their
#: multi-threaded builds (:data:`aimc._jit.PARALLEL_BATCH`); a worker is single-threaded, so a
#: larger chunk gains nothing, and a retry repeats a whole chunk.
MAX_CHUNK = PARALLEL_BATCH - 1

_DESIGNS: dict[str, tuple] = {}  # per worker process: aircraft text hash → (params, design)


def _design(spec: CampaignSpec, engine: str = "aimc"):
    """(params, design, aircraft) of the cells of ``engine``: our design of the spec's aircraft,
    or, for a ``jsbsim_aircraft``, no params and that aircraft's design
    (:func:`~aimc.autoland.landing.default_design`), once per process each."""
    jsbsim_model = spec.jsbsim_aircraft if engine == "jsbsim" else None
    key = (hashlib.sha256(spec.aircraft_text.encode()).hexdigest(), jsbsim_model)
    if key not in _DESIGNS:
        if jsbsim_model is None:
            params = spec.params()
            _DESIGNS[key] = (params, design_autopilot(params), None)
        else:
            from ..jsbsim import open_model

            model = open_model(jsbsim_model)
            _DESIGNS[key] = (None, default_design(model, model.default_track()), jsbsim_model)
    return _DESIGNS[key]


def fly_chunk(spec: CampaignSpec, cell: Cell, landings) -> pa.Table:
    """Fly landings ``landings`` (indices, at most :data:`MAX_CHUNK`) of ``cell`` as one batch;
    one row per landing (:data:`aimc.campaigns.store.SCHEMA`)."""
    landings = [int(i) for i in landings]
    if not 1 <= len(landings) <= MAX_CHUNK:
        raise ValueError(f"a chunk holds 1 to {MAX_CHUNK} landings; got {len(landings)}")
    seeds = landing_seeds(spec.seed, cell, landings)
    n = len(landings)
    if cell.wind is None:
        winds = sampled_winds(spec.sample, seeds)
    else:
        winds = np.tile(np.asarray(cell.wind, dtype=float), (n, 1))
    params, design, aircraft = _design(spec, cell.engine)
    # a worker is one core: its chunk flies as one group, not one per numba thread (numba's
    # thread count is the calling thread's own, so it is set in the task's thread)
    with threads(1):
        result = fly(cell.controller, winds, cell.turbulence, seed=seeds, batch=n,
                     params=params, design=design, record=False, flare=spec.flare,
                     faults=parse_faults(cell.fault), engine=cell.engine, aircraft=aircraft,
                     compiled=True)
    columns = {"cell": [cell.label] * n, "controller": [cell.controller] * n,
               "wind": [cell.wind_text] * n, "turbulence": [cell.turbulence] * n,
               "fault": [cell.fault] * n, "engine": [cell.engine] * n,
               "landing": landings, "seed": seeds.tolist(),
               "wind_n": winds[:, 0].tolist(), "wind_e": winds[:, 1].tolist(),
               "wind_d": winds[:, 2].tolist()}
    for name in METRIC_COLUMNS:
        columns[name] = [float(m.get(name, np.nan)) for m in result.metrics]
    for name in BOOL_COLUMNS:
        columns[name] = [bool(m[name]) for m in result.metrics]
    return pa.Table.from_pydict(columns, schema=SCHEMA)
