"""heuristics.fasteval: the GA's population evaluator is the batch evaluator to 1e-12 (the four
implementations against the scalar evaluator: tests/instances/test_evaluate.py)."""

from __future__ import annotations

import numpy as np

from heuristics.chromosome import random_population
from heuristics.fasteval import population_objective, population_values
from instances.evaluate import batch_evaluate
from instances.generate.random_matrix import random_matrix_instance


def test_fast_evaluator_agrees_with_the_batch_evaluator():
    rng = np.random.default_rng(9)
    for _ in range(60):
        L, M = int(rng.integers(1, 15)), int(rng.integers(1, 8))
        inst = random_matrix_instance(rng, L, M, break_triangle=bool(rng.integers(2)))
        li, en, cu = random_population(rng, 40, L, M)
        ref = batch_evaluate(inst, li, en, cu)
        assert np.allclose(population_values(inst, li, en, cu), ref, rtol=1e-12, atol=1e-9)
        assert np.allclose(population_objective(inst, li, en, cu, "t"), ref[:, 1], rtol=1e-12)
