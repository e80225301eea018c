"""Build small GeoJSON farms for tests: shapes in metres around an origin, written in lon/lat."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import numpy as np
from pyproj import Transformer

EXAMPLES = Path(__file__).resolve().parents[2] / "instances" / "data" / "examples"
EXAMPLE_NAMES = ("two_fields", "l_field_road", "pond_field")


class Drawer:
    """Metres in a local azimuthal equidistant frame (y = true north at the origin) -> lon/lat."""

    def __init__(self, lon0: float = 11.62, lat0: float = 48.21, metric: bool = False):
        self.metric = metric
        local = f"+proj=aeqd +lat_0={lat0} +lon_0={lon0} +datum=WGS84 +units=m"
        self._inv = Transformer.from_crs(local, "EPSG:4326", always_xy=True)

    def pts(self, xy: Sequence[Sequence[float]]) -> list[list[float]]:
        p = np.asarray(xy, dtype=float).reshape(-1, 2)
        if self.metric:
            return p.tolist()
        lon, lat = self._inv.transform(p[:, 0], p[:, 1])
        return np.column_stack([lon, lat]).tolist()

    def ring(self, xy: Sequence[Sequence[float]]) -> list[list[float]]:
        r = self.pts(xy)
        return r + [r[0]]

    def field(self, outer, holes=(), **props: Any) -> dict:
        return feature("Polygon", [self.ring(outer)] + [self.ring(h) for h in holes], role="field", **props)

    def depot(self, xy, **props: Any) -> dict:
        return feature("Point", self.pts([xy])[0], role="depot", **props)

    def road(self, xy, **props: Any) -> dict:
        return feature("LineString", self.pts(xy), role="road", **props)


def feature(geom_type: str, coords: Any, **props: Any) -> dict:
    return {"type": "Feature", "properties": props, "geometry": {"type": geom_type, "coordinates": coords}}


def collection(*features: dict, **members: Any) -> dict:
    return {"type": "FeatureCollection", **members, "features": list(features)}


def rectangle(x0: float, y0: float, x1: float, y1: float) -> list[tuple[float, float]]:
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
