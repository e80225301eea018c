"""Campaign infrastructure: the resumable runner, progress display, provenance, tables.

* :mod:`reports.campaign.runner` -- :func:`run_campaign` (local processes or Dask), :func:`read_rows`;
* :mod:`reports.campaign.progress` -- the progress bar of long runs;
* :mod:`reports.campaign.provenance` -- the code version a row was produced by;
* :mod:`reports.campaign.tables` -- markdown tables and publishing (CSV is the source).
"""

from __future__ import annotations

from reports.campaign.runner import add_campaign_args, campaign_kwargs, read_rows, run_campaign, run_main

__all__ = ["run_campaign", "read_rows", "add_campaign_args", "campaign_kwargs", "run_main"]
