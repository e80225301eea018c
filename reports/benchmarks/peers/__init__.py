r"""Peer benchmark (issue 13): OR-Tools routing, PyVRP 0.14, OGA, the new heuristic and the MIP bound.

In one run, on the same 16 farms -- the 15 paper-size farms of
:func:`reports.benchmarks.bench_mip.farms` (``generate_instance(fields=F,
machines=M, seed=10 F + M)``, F in 1, 2, 3, 4, 6, M in 3, 5, 7) plus the
default farm ``instances/data/default_farm.json`` -- and for each objective:

* ``routing``: ``edvrp.solve(instance, objective, "routing", time_limit=T)``;
* ``pyvrp``: PyVRP 0.14's iterated local search
  (:func:`reports.benchmarks.peers.pyvrp_model.solve_pyvrp`), wall budget T, seed 0;
* ``memetic``: ``edvrp.solve(instance, objective, "memetic", time_limit=T, seed=0,
  params=MemeticParams(iterations=None))``: the wall budget alone stops it;
* ``oga``: ``edvrp.solve(instance, objective, "oga", seed=0)``, the paper's
  configuration (200 x 200), its own iteration budget: the paper's reference;
* ``mip``: ``edvrp.solve(..., "mip", time_limit=60, warm_start=best)`` from the best
  plan of the run, for its lower bound ``Result.bound`` (cached in the CSV).

for T in 1 s and 10 s. Every plan is re-scored by the one evaluator (``edvrp.solve``
checks it, and every row is re-scored once more).

Modules
-------
* :mod:`.pyvrp_model`: the PyVRP model of the EDVRP (entrances as client groups, the
  makespan by bisection on the shift duration) and :func:`~.pyvrp_model.solve_pyvrp`;
* :mod:`.runner`: the farms, the solves, the CSV rows (resumable);
* :mod:`.report`: the statistics and the markdown;
* :mod:`.scaling`: the scaling table (time to a first plan and value after 1, 10, 60 s at
  50-500 lines), instances from a callable;
* ``__main__``: the command line.

Outputs and commands
--------------------
``reports/bench_peers.csv`` (one row per farm x objective x method x
budget, the source; the run resumes from it, skipping rows already there)
and ``reports/bench_peers.md`` generated from it::

    nice .venv/bin/python -m reports.benchmarks.peers            # the full run
    .venv/bin/python -m reports.benchmarks.peers --report-only   # the markdown from the CSV
    nice .venv/bin/python -m reports.benchmarks.peers --methods memetic   # add or redo one method

``--farms f1-m3,default``, ``--budgets 1,10``, ``--methods routing,pyvrp,...``
run subsets; ``--scaling reports.benchmarks.large_farms:large_farm`` runs the scaling table
(instances from ``f(lines, seed)``) into ``reports/bench_peers_scaling.csv``.
"""
