"""Monte Carlo campaigns: many seeded runs of a scenario on Dask, one Parquet row per run.

``spec`` reads and checks a campaign (scenario, runs, seed, distributions over the
scenario's parameters) and samples its runs; ``runs`` executes one run on a worker;
``engine`` schedules them on ``dask.distributed``; ``store`` streams rows to the campaign
folder and finishes it atomically; ``report`` computes the success rate and what goes with
failure. Needs the ``campaign`` extra (``pip install 'tosscatch[campaign]'``).
"""

from tosscatch.campaigns.engine import (
    CONNECT_TIMEOUT_S,
    CampaignProgress,
    CampaignResult,
    available_cores,
    run_campaign,
)
from tosscatch.campaigns.report import association, success_by_bin, summarise, wilson_interval
from tosscatch.campaigns.runs import METRICS, SCHEMA_VERSION, TIMING_COLUMNS, execute, warm_up
from tosscatch.campaigns.spec import (
    CampaignSpec,
    Choice,
    Fixed,
    Normal,
    Parameter,
    RunTask,
    Uniform,
    load_spec,
    parse_spec,
    run_tasks,
    scenario_config,
    to_toml,
)
from tosscatch.campaigns.store import KIND, TABLE, CampaignFolder

__all__ = [
    "CONNECT_TIMEOUT_S",
    "KIND",
    "METRICS",
    "SCHEMA_VERSION",
    "TABLE",
    "TIMING_COLUMNS",
    "CampaignFolder",
    "CampaignProgress",
    "CampaignResult",
    "CampaignSpec",
    "Choice",
    "Fixed",
    "Normal",
    "Parameter",
    "RunTask",
    "Uniform",
    "association",
    "available_cores",
    "execute",
    "load_spec",
    "parse_spec",
    "run_campaign",
    "run_tasks",
    "scenario_config",
    "success_by_bin",
    "summarise",
    "to_toml",
    "warm_up",
    "wilson_interval",
]
