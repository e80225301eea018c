"""The local metric frame of a farm drawn in a GIS, and the way back to lon/lat.

A farm is built in metres. GeoJSON (RFC 7946) gives WGS84 longitude and
latitude, so an imported farm is projected to the UTM zone of its centroid
(``EPSG:326zz`` north of the equator, ``EPSG:327zz`` south, with the Norway
and Svalbard exceptions), and shifted by a whole-kilometre ``offset`` so the
farm's coordinates are small numbers (exact float geometry, readable plots)::

    x = E - offset[0],  y = N - offset[1]      (E, N: easting, northing of the EPSG code)

The farm file records ``"crs": {"epsg": code, "offset": [E0, N0]}``; the
GeoJSON writer inverts it. UTM distorts lengths by the scale factor
``k in [0.9996, ~1.001]`` inside a zone, i.e. by less than 0.1 %.

Swath angles in GeoJSON are degrees counter-clockwise from **true east** at
the field's centroid; in the farm they are radians from grid east.
:meth:`FarmCRS.grid_angle` and :meth:`FarmCRS.true_angle_deg` convert
(the two differ by the meridian convergence, up to about 3 degrees in a UTM
zone).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from instances.errors import EdvrpError
from instances.formats.numbers import OFFSET_MAX, number, show

#: Offsets are whole multiples of this (m).
OFFSET_STEP = 1000.0
#: Length (m) of the probe step used to turn directions between true and grid.
_PROBE = 100.0


def utm_epsg(lon: float, lat: float) -> int:
    """EPSG code of the WGS84 UTM zone containing (lon, lat) (with the Norway/Svalbard exceptions)."""
    if not (-180.0 <= lon <= 180.0 and -80.0 <= lat <= 84.0):
        raise EdvrpError(f"coordinates: ({lon:g}, {lat:g}) is outside the UTM range "
                         "(lon -180..180, lat -80..84)")
    zone = int((lon + 180.0) // 6.0) % 60 + 1
    if 56.0 <= lat < 64.0 and 3.0 <= lon < 12.0:
        zone = 32
    elif 72.0 <= lat < 84.0 and lon >= 0.0:
        if lon < 9.0:
            zone = 31
        elif lon < 21.0:
            zone = 33
        elif lon < 33.0:
            zone = 35
        elif lon < 42.0:
            zone = 37
    return (32600 if lat >= 0 else 32700) + zone


def _crs(code: Any, where: str):
    from pyproj import CRS
    from pyproj.exceptions import CRSError

    try:
        return CRS.from_user_input(code)
    except CRSError:
        raise EdvrpError(f"{where}: {show(code)} is not a known coordinate reference system") from None


@dataclass(frozen=True)
class FarmCRS:
    """A projected CRS (by EPSG code) and the offset of the farm's frame in it."""

    epsg: int
    offset: tuple[float, float] = (0.0, 0.0)

    @cached_property
    def _to_plane(self):
        from pyproj import Transformer

        return Transformer.from_crs("EPSG:4326", f"EPSG:{self.epsg}", always_xy=True)

    @cached_property
    def _to_lonlat(self):
        from pyproj import Transformer

        return Transformer.from_crs(f"EPSG:{self.epsg}", "EPSG:4326", always_xy=True)

    @cached_property
    def name(self) -> str:
        return _crs(f"EPSG:{self.epsg}", "crs").name

    # -- points ----------------------------------------------------------------
    def forward(self, lonlat: np.ndarray) -> np.ndarray:
        """(K, 2) lon/lat -> (K, 2) farm x, y (m)."""
        p = np.asarray(lonlat, dtype=float).reshape(-1, 2)
        e, n = self._to_plane.transform(p[:, 0], p[:, 1])
        return np.column_stack([np.asarray(e) - self.offset[0], np.asarray(n) - self.offset[1]])

    def inverse(self, xy: np.ndarray) -> np.ndarray:
        """(K, 2) farm x, y (m) -> (K, 2) lon/lat."""
        p = np.asarray(xy, dtype=float).reshape(-1, 2)
        lon, lat = self._to_lonlat.transform(p[:, 0] + self.offset[0], p[:, 1] + self.offset[1])
        return np.column_stack([np.asarray(lon), np.asarray(lat)])

    # -- directions --------------------------------------------------------------
    def grid_angle(self, deg_from_true_east: float, at_xy: tuple[float, float]) -> float:
        """Grid angle (radians from grid east) of a ground direction given at a farm point."""
        from pyproj import Geod

        (lon, lat), = self.inverse(np.array([at_xy]))
        lon2, lat2, _ = Geod(ellps="WGS84").fwd(lon, lat, 90.0 - deg_from_true_east, _PROBE)
        (x0, y0), (x1, y1) = self.forward(np.array([[lon, lat], [lon2, lat2]]))
        return math.atan2(y1 - y0, x1 - x0)

    def true_angle_deg(self, grid_angle: float, at_xy: tuple[float, float]) -> float:
        """Inverse of :meth:`grid_angle`: degrees from true east of a grid direction at a farm point."""
        from pyproj import Geod

        x, y = at_xy
        (lon0, lat0), (lon1, lat1) = self.inverse(np.array(
            [[x, y], [x + _PROBE * math.cos(grid_angle), y + _PROBE * math.sin(grid_angle)]]))
        az, _, _ = Geod(ellps="WGS84").inv(lon0, lat0, lon1, lat1)
        deg = 90.0 - az
        return (deg + 180.0) % 360.0 - 180.0

    # -- file form -----------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        return {"epsg": self.epsg, "name": self.name, "offset": [self.offset[0], self.offset[1]]}

    @classmethod
    def from_dict(cls, d: Any, where: str = "crs") -> FarmCRS:
        """Parse ``{"epsg": int, "offset": [E0, N0]}`` (``name`` is informative only)."""
        code, off = crs_member(d, where)
        crs = _crs(f"EPSG:{code}", f"{where}.epsg")
        if not crs.is_projected:
            raise EdvrpError(f"{where}.epsg: EPSG:{code} ({crs.name}) is not a projected (metric) CRS")
        return cls(code, off)


def crs_member(d: Any, where: str = "crs") -> tuple[int, tuple[float, float]]:
    """The EPSG code and offset of a farm's ``crs`` member, checked as numbers (no pyproj)."""
    if not isinstance(d, dict) or "epsg" not in d:
        raise EdvrpError(f"{where}: must be an object with an integer 'epsg'")
    code = int(number(d["epsg"], f"{where}.epsg", lo=1, hi=10**6, integer=True))
    off = d.get("offset", [0.0, 0.0])
    if not isinstance(off, list) or len(off) != 2:
        raise EdvrpError(f"{where}.offset: {show(off)} is not [E0, N0]")
    e0, n0 = (number(v, f"{where}.offset[{i}]", lo=-OFFSET_MAX, hi=OFFSET_MAX, unit="m") for i, v in enumerate(off))
    return code, (e0, n0)


def projected_epsg(code: Any, where: str = "--crs") -> tuple[int, bool]:
    """(EPSG code, is_geographic) of a user-named CRS (``EPSG:32632``, ``32632``, an OGC URN)."""
    crs = _crs(code if not isinstance(code, int) else f"EPSG:{code}", where)
    epsg = crs.to_epsg()
    if epsg is None:
        raise EdvrpError(f"{where}: {show(code)} has no EPSG code")
    if crs.is_geographic:
        if epsg != 4326:
            raise EdvrpError(f"{where}: geographic CRS EPSG:{epsg} is not supported; use WGS84 (EPSG:4326)")
        return epsg, True
    if not crs.is_projected:
        raise EdvrpError(f"{where}: {crs.name} is neither WGS84 lon/lat nor a projected CRS")
    unit = crs.axis_info[0].unit_name if crs.axis_info else "metre"
    if unit not in ("metre", "meter"):
        raise EdvrpError(f"{where}: EPSG:{epsg} ({crs.name}) is in {unit}, not metres")
    return epsg, False


def local_offset(xy: np.ndarray) -> tuple[float, float]:
    """Whole-kilometre (E0, N0) at or below the south-west corner of the points."""
    p = np.asarray(xy, dtype=float).reshape(-1, 2)
    return (float(math.floor(p[:, 0].min() / OFFSET_STEP) * OFFSET_STEP),
            float(math.floor(p[:, 1].min() / OFFSET_STEP) * OFFSET_STEP))
