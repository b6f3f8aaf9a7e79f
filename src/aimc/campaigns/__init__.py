"""Landing campaigns: a grid of cells (controller × mean wind × turbulence × fault × engine)
flown thousands to millions of times on Dask, the results kept as Parquet, and their report.

:mod:`~aimc.campaigns.spec` (the TOML spec, checked), :mod:`~aimc.campaigns.seeds` (common random
numbers: each landing's seed and drawn wind), :mod:`~aimc.campaigns.chunk` (a batch of landings,
a worker's task), :mod:`~aimc.campaigns.store` (the campaign directory: Parquet chunks written
atomically, failures), :mod:`~aimc.campaigns.runner` (Dask: a LocalCluster or a running
scheduler, resume, retries, progress), :mod:`~aimc.campaigns.statistics` (Wilson intervals) and
:mod:`~aimc.campaigns.campaign_report` (the per-cell statistics, tables and figures).
"""

from .campaign_report import load_results, summarise, write_report
from .runner import RunSummary, run_campaign
from .spec import CampaignSpec, Cell, load_spec, parse_spec
from .statistics import wilson_interval

__all__ = ["CampaignSpec", "Cell", "RunSummary", "load_results", "load_spec", "parse_spec",
           "run_campaign", "summarise", "wilson_interval", "write_report"]
