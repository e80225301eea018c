"""models.mip.params: MipParams, validated once, naming the field."""

from __future__ import annotations

import pytest

from instances.errors import EdvrpError
from models.mip.params import MODEL_OPTIONS, SUBTOUR_MODES, MipParams


def test_defaults():
    p = MipParams()
    assert (p.mip_gap, p.threads, p.subtour, p.verbose, p.record_progress) == (1e-6, 1, "auto", False, False)
    assert p.highs_options == () and p.model_options == ()
    assert SUBTOUR_MODES == ("auto", "flow", "cuts", "tour") and "vehicle_flow" in MODEL_OPTIONS


@pytest.mark.parametrize("field, value", [("mip_gap", -0.1), ("mip_gap", float("nan")), ("mip_gap", True),
                                          ("mip_gap", "0"), ("threads", 0), ("threads", 1.5), ("threads", True),
                                          ("subtour", "mtz"), ("model_options", {"colour": True})])
def test_bad_values_name_the_field(field, value):
    with pytest.raises(EdvrpError, match=field):
        MipParams(**{field: value})


def test_options_are_normalised_and_frozen():
    p = MipParams(mip_gap=None, highs_options={"presolve": "off"}, model_options=[("leave_cuts", False)])
    assert p.mip_gap is None and p.highs_options == (("presolve", "off"),)
    assert p.model_options == (("leave_cuts", False),)
    hash(p)  # hashable: usable as a cache key
    with pytest.raises(AttributeError):
        p.threads = 2  # type: ignore[misc]
    assert p.replace(threads=2).threads == 2 and p.threads == 1
