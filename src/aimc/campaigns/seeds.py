"""Common random numbers: each landing's seed and drawn wind come from what it is, not from
where or when it flies.

Landing i of a cell takes the seed of its turbulence and sensor noise from (the campaign seed,
the cell's values other than the controller, i) through BLAKE2b: every controller of a cell
flies the same gusts and noise, adding a value to the grid changes no existing seed, and the
numbers do not depend on chunks, workers or the order landings finish in. A drawn mean wind
(``[sample]``) comes from the landing's seed too, so the controllers share it as well.
"""

from __future__ import annotations

import hashlib
import math

import numpy as np

from .. import _checks
from .spec import Cell, WindSample

#: A second stream of a landing's seed, for its drawn wind.
_WIND_STREAM = 0x77696E64


def landing_seeds(campaign_seed: int, cell: Cell, landings) -> np.ndarray:
    """The seeds (int64, in [0, 2⁶³ − 1]) of the landings ``landings`` (indices) of ``cell``:
    the first 8 bytes of BLAKE2b("aimc campaign|seed|conditions|i"), the top bit cleared."""
    campaign_seed = _checks.integer("campaign_seed", campaign_seed, minimum=0)
    if campaign_seed >= 2**63:
        raise ValueError(f"campaign_seed must be an integer in [0, 2**63 - 1]; got "
                         f"{campaign_seed}")
    if isinstance(landings, str | bytes) or np.ndim(landings) != 1:
        raise TypeError(f"landings must be a sequence of landing indices; got {landings!r}")
    landings = [_checks.integer("landings", i, minimum=0) for i in landings]
    out = np.empty(len(landings), dtype=np.int64)
    prefix = f"aimc campaign|{campaign_seed}|{cell.conditions}|".encode()
    for k, i in enumerate(landings):
        digest = hashlib.blake2b(prefix + str(i).encode(), digest_size=8).digest()
        out[k] = int.from_bytes(digest, "little") & (2**63 - 1)
    return out


def sampled_winds(sample: WindSample, seeds) -> np.ndarray:
    """The mean winds (N, 3) NED m/s drawn for landings of ``seeds``: a Weibull speed of
    ``sample.scale`` and ``sample.shape``, redrawn while above ``sample.maximum`` (the spec
    keeps at least 1 % of speeds, so this ends), and a uniform direction; level."""
    out = np.zeros((len(seeds), 3))
    for k, seed in enumerate(seeds):
        rng = np.random.default_rng([int(seed), _WIND_STREAM])
        speed = sample.scale * rng.weibull(sample.shape)
        while speed > sample.maximum:
            speed = sample.scale * rng.weibull(sample.shape)
        direction = rng.uniform(0.0, 2.0 * math.pi)
        out[k, :2] = speed * math.cos(direction), speed * math.sin(direction)
    return out
