"""Monte Carlo fault campaigns: many seeded runs of a scenario with one injected fault.

- :mod:`~analysis.campaign.faults`: the fault registry (what, magnitude, needed keys);
- :mod:`~analysis.campaign.criteria`: success and recovery time of a run;
- :mod:`~analysis.campaign.sweep`: ``--levels`` / ``--sweep`` values;
- :mod:`~analysis.campaign.runner`: one run, the campaign's tasks;
- :mod:`~analysis.campaign.executors`: local processes or Dask;
- :mod:`~analysis.campaign.io` and :mod:`~analysis.campaign.plot`: the files it writes;
- :mod:`~analysis.campaign.resume`: each run's result on disk as it arrives, ``--resume``;
- :mod:`~analysis.campaign.costs` and :mod:`~analysis.campaign.endurance`: what runs cost
  (CPU per fault, the full report's projection) and what a long run holds (memory).
"""

from analysis.campaign.criteria import Outcome, formation_errors, judge
from analysis.campaign.faults import FAULTS, Fault, check_supported, get_fault, strip_events
from analysis.campaign.io import results_csv, summarize, write_outputs
from analysis.campaign.runner import (
    DEFAULT_DURATION,
    DEFAULT_HOLD,
    Task,
    campaign_base,
    one_run,
    plan,
    run_campaign,
)

__all__ = ["FAULTS", "Fault", "Outcome", "Task", "DEFAULT_DURATION", "DEFAULT_HOLD",
           "campaign_base", "check_supported", "formation_errors", "get_fault", "judge",
           "one_run", "plan", "results_csv", "run_campaign", "strip_events", "summarize",
           "write_outputs"]
