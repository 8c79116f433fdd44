"""Campaigns: many runs of one scenario over sea states, headings, masses, controllers and
gains (grids, random designs, repetitions over seas), stored so that they survive faults,
run locally or on Dask, and summarized as statistics, paired comparisons and operational
limit diagrams. ``docs/campaigns.md`` is the guide.

>>> from offshore_crane import campaign
>>> c = campaign.load_campaign("my_campaign.toml")          # doctest: +SKIP
>>> done = campaign.run_campaign(c, "out")                  # doctest: +SKIP
>>> table = done.results()                                  # one row per run  # doctest: +SKIP
"""

from . import limits, report, statistics
from .design import METRICS, SHIPPED_DIR, Axis, Campaign, CampaignError, campaign_from_document, load_campaign
from .execute import CampaignRun, run_campaign, run_chunk
from .store import read_results

__all__ = [
    "statistics",
    "limits",
    "report",
    "Campaign",
    "CampaignError",
    "CampaignRun",
    "Axis",
    "METRICS",
    "SHIPPED_DIR",
    "load_campaign",
    "campaign_from_document",
    "run_campaign",
    "run_chunk",
    "read_results",
]
