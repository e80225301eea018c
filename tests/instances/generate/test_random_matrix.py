"""Random matrix instances: Euclidean (a metric) unless the triangle inequality is broken on purpose."""

from __future__ import annotations

import numpy as np
import pytest

from instances.generate.random_matrix import random_matrix_instance
from tests.helpers import assert_metric


@pytest.mark.parametrize("seed", range(5))
def test_random_euclidean_tensor_is_a_metric(seed):
    inst = random_matrix_instance(np.random.default_rng(seed), 9, 2)
    assert_metric(inst)
    assert inst.n_lines == 9 and inst.n_machines == 2 and (inst.line_length[1:] >= 1.0).all()


def test_break_triangle_is_detected():
    inst = random_matrix_instance(np.random.default_rng(1), 9, 2, break_triangle=True)
    assert np.allclose(inst.distance, inst.distance.transpose(1, 0, 3, 2))
    assert not inst.obeys_triangle()
    assert inst.triangle_violation() > 0
