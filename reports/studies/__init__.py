"""Studies: each a campaign whose CSV is the source of a committed report.

``gaps`` (certified gaps), ``warm_start`` (warm-started exact solving),
``external`` (public arc-routing benchmarks), ``paper_tables`` (the paper's
tables), ``node_counts`` (farm sizes), ``build_oracle`` and ``oracle_tolerance``
(the regression oracle), ``demo`` (the main job of ``make demo``).
"""
