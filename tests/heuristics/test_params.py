"""heuristics.params: OGAParams (the paper's defaults, validation naming the field, variants), RandParams."""

from __future__ import annotations

import pytest

from heuristics.params import OGAParams, RandParams
from instances.errors import EdvrpError


def test_paper_defaults():
    p = OGAParams()
    assert (p.population, p.generations) == (200, 200)
    assert (p.crossover, p.local_inversion, p.exchange, p.transfer, p.entrance_inversion,
            p.sorting, p.greedy) == (0.6, 0.5, 0.5, 0.6, 0.5, 0.8, 0.8)
    assert p.use_sorting and p.use_greedy and p.name == "oga"


@pytest.mark.parametrize("field, value", [
    ("population", 1), ("population", 2.5), ("population", True), ("generations", -1),
    ("crossover", 1.5), ("local_inversion", -0.1), ("exchange", "0.5"), ("transfer", float("nan")),
    ("entrance_inversion", 2), ("sorting", None), ("greedy", 1.01), ("use_sorting", 1),
    ("use_greedy", "yes"),
])
def test_bad_values_name_the_field(field, value):
    with pytest.raises(EdvrpError, match=field):
        OGAParams(**{field: value})


def test_frozen_and_replace_validates():
    p = OGAParams()
    with pytest.raises(AttributeError):
        p.population = 3  # type: ignore[misc]
    assert p.replace(generations=5).generations == 5
    with pytest.raises(EdvrpError, match="crossover"):
        p.replace(crossover=2.0)
    with pytest.raises(EdvrpError, match="mutation_rate"):
        p.replace(mutation_rate=0.1)
    # a time limit is no OGA parameter: it goes through the Deadline (edvrp.solve(..., time_limit=t))
    with pytest.raises(EdvrpError, match="time_limit: not an OGA parameter"):
        p.replace(time_limit=1.0)


def test_variants():
    assert (OGAParams.variant("ga-no-order").use_sorting, OGAParams.variant("ga-no-order").use_greedy) == (False, False)
    assert (OGAParams.variant("oga-greedy").use_sorting, OGAParams.variant("oga-greedy").use_greedy) == (False, True)
    assert (OGAParams.variant("oga-sort").use_sorting, OGAParams.variant("oga-sort").use_greedy) == (True, False)
    assert OGAParams.variant("oga-sort", population=10).population == 10
    for name in ("oga", "ga-no-order", "oga-greedy", "oga-sort"):
        assert OGAParams.variant(name).name == name
    with pytest.raises(EdvrpError, match="variant"):
        OGAParams.variant("oga-fast")


def test_rand_params():
    assert RandParams().plans == 40_200 == OGAParams().population * (OGAParams().generations + 1)
    assert RandParams(plans=None).plans is None and RandParams(plans=7).plans == 7
    for bad in (0, -3, 2.5, True, "10"):
        with pytest.raises(EdvrpError, match="plans"):
            RandParams(plans=bad)
    with pytest.raises(AttributeError):
        RandParams().plans = 3  # type: ignore[misc]
