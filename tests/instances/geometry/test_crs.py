"""The farm CRS: UTM zone choice, point and angle round trips."""

from __future__ import annotations

import math

import numpy as np
import pytest

from instances.errors import EdvrpError
from instances.geometry.crs import FarmCRS, utm_epsg


def test_utm_zone_choice():
    assert utm_epsg(11.62, 48.21) == 32632
    assert utm_epsg(147.35, -35.12) == 32755
    assert utm_epsg(-93.61, 42.03) == 32615
    assert utm_epsg(5.3, 60.4) == 32632  # Norway exception (the formula alone gives 31)
    assert utm_epsg(15.0, 78.0) == 32633  # Svalbard
    with pytest.raises(EdvrpError, match="outside the UTM range"):
        utm_epsg(0.0, 86.0)


def test_crs_round_trip_points_and_angles():
    crs = FarmCRS(32632, (694000.0, 5342000.0))
    xy = np.array([[100.0, 200.0], [950.5, 1170.25]])
    np.testing.assert_allclose(crs.forward(crs.inverse(xy)), xy, atol=1e-6)
    for deg in (0.0, 30.0, 90.0, -45.0, 200.0):
        g = crs.grid_angle(deg, (900.0, 1000.0))
        assert crs.true_angle_deg(g, (900.0, 1000.0)) == pytest.approx((deg + 180) % 360 - 180, abs=1e-6)
    # meridian convergence at lon 11.6 (zone 32, central meridian 9): true north is ~1.95 deg off grid north
    assert math.degrees(crs.grid_angle(90.0, (900.0, 1000.0))) == pytest.approx(91.95, abs=0.05)
