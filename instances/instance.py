"""The :class:`Instance`: what every solver sees.

An instance holds the line lengths l_0..l_L (l_0 = 0 is the depot), the
distance tensor d of shape (L+1, L+1, 2, 2) with ``d[i, j, a, b]`` the
shortest passable distance from entrance a of node i to entrance b of node j
(node 0 is the depot, whose two entrances are the same point), and the fleet.
Line lengths are in (0, 1e7] m and distances in [0, 1e7] m
(:data:`instances.numbers.LENGTH_MAX`).

Optional per-line data help heuristics but never change the objective:
``line_field`` (field id of each line; -1 for the depot) and ``line_rank``
(position of the line across its field, used by intra-group sorting). Without
them every line is its own field. ``farm`` holds the geometry when the
instance came from a farm (for rendering and export).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from instances.errors import EdvrpError
from instances.machines import Machine, machine_arrays
from instances.numbers import INT_MAX, LENGTH_MAX, check_upper


def _int_vector(values: Any, name: str) -> np.ndarray:
    """``values`` as a 1-D int64 array; anything else is bad input naming ``name``."""
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise EdvrpError(f"{name}: must be a list of integers (depot first)") from None
    if (arr.ndim != 1 or not np.all(np.isfinite(arr)) or not np.all(arr == np.round(arr))
            or np.any(np.abs(arr) > INT_MAX)):
        raise EdvrpError(f"{name}: must be a list of integers (depot first)")
    return arr.astype(np.int64)


@dataclass(frozen=True, eq=False)
class Instance:
    """An EDVRP instance (see module docstring for the conventions)."""

    name: str
    line_length: np.ndarray
    distance: np.ndarray
    machines: tuple[Machine, ...]
    line_field: np.ndarray | None = None
    line_rank: np.ndarray | None = None
    farm: Any = None
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        ll = np.asarray(self.line_length, dtype=float)
        d = np.asarray(self.distance, dtype=float)
        if ll.ndim != 1 or ll.size < 2:
            raise EdvrpError("line_length: needs [0, l_1, .., l_L] with at least one line")
        n = ll.size
        if ll[0] != 0:
            raise EdvrpError(f"line_length[0]: the depot has length 0, got {ll[0]}")
        bad = np.flatnonzero(~np.isfinite(ll[1:]) | (ll[1:] <= 0))
        if bad.size:
            raise EdvrpError(f"line_length: line {bad[0] + 1} has non-positive length {ll[bad[0] + 1]}")
        check_upper(ll, "line_length", LENGTH_MAX, "length")
        if d.shape != (n, n, 2, 2):
            raise EdvrpError(f"distance: shape {d.shape} should be ({n}, {n}, 2, 2) for {n - 1} lines")
        if np.isnan(d).any():
            i, j, a, b = np.argwhere(np.isnan(d))[0]
            raise EdvrpError(f"distance[{i}][{j}][{a}][{b}]: not a number")
        if (d < 0).any():
            i, j, a, b = np.argwhere(d < 0)[0]
            raise EdvrpError(f"distance[{i}][{j}][{a}][{b}]: negative distance {d[i, j, a, b]}")
        if np.isinf(d).any():
            i, j, a, b = np.argwhere(np.isinf(d))[0]
            raise EdvrpError(
                f"distance[{i}][{j}][{a}][{b}]: no passable path "
                f"(entrance {a} of node {i} to entrance {b} of node {j}); the graph is disconnected"
            )
        check_upper(d, "distance", LENGTH_MAX, "distance")
        if not np.array_equal(d[0, :, 0, :], d[0, :, 1, :]) or not np.array_equal(d[:, 0, :, 0], d[:, 0, :, 1]):
            raise EdvrpError("distance: the depot's two entrances must be the same point "
                             "(d[0][j][0][b] == d[0][j][1][b])")
        if not self.machines:
            raise EdvrpError("machines: at least one machine is needed")
        for k, m in enumerate(self.machines):
            if not isinstance(m, Machine):
                raise EdvrpError(f"machines[{k}]: not a Machine")
        L = n - 1
        lf = np.arange(-1, L, dtype=np.int64) if self.line_field is None else _int_vector(self.line_field, "line_field")
        lr = np.zeros(n, dtype=np.int64) if self.line_rank is None else _int_vector(self.line_rank, "line_rank")
        if lf.shape != (n,):
            raise EdvrpError(f"line_field: needs {n} entries (depot first), got {lf.shape[0] if lf.ndim else 0}")
        if lr.shape != (n,):
            raise EdvrpError(f"line_rank: needs {n} entries (depot first), got {lr.shape[0] if lr.ndim else 0}")
        ll.setflags(write=False)
        d.setflags(write=False)
        lf.setflags(write=False)
        lr.setflags(write=False)
        object.__setattr__(self, "line_length", ll)
        object.__setattr__(self, "distance", d)
        object.__setattr__(self, "machines", tuple(self.machines))
        object.__setattr__(self, "line_field", lf)
        object.__setattr__(self, "line_rank", lr)
        arr = machine_arrays(self.machines)
        for key, v in arr.items():
            v.setflags(write=False)
            object.__setattr__(self, "_" + key, v)
        flat = d.transpose(0, 2, 1, 3).reshape(2 * n, 2 * n).copy()
        flat.setflags(write=False)
        object.__setattr__(self, "_flat", flat)

    # -- sizes -------------------------------------------------------------
    @property
    def n_lines(self) -> int:
        """Number of working lines L."""
        return self.line_length.size - 1

    @property
    def n_machines(self) -> int:
        """Number of machines M."""
        return len(self.machines)

    # -- per-machine vectors ----------------------------------------------
    @property
    def work_speed(self) -> np.ndarray:
        return self._work_speed  # type: ignore[attr-defined]

    @property
    def idle_speed(self) -> np.ndarray:
        return self._idle_speed  # type: ignore[attr-defined]

    @property
    def work_fuel(self) -> np.ndarray:
        return self._work_fuel  # type: ignore[attr-defined]

    @property
    def idle_fuel(self) -> np.ndarray:
        return self._idle_fuel  # type: ignore[attr-defined]

    @property
    def flat_distance(self) -> np.ndarray:
        """d as a (2(L+1)) x (2(L+1)) matrix: ``D[2i+a, 2j+b] = d[i, j, a, b]``.

        Entrance a of line i is node ``2i+a``; when a line is entered at e the
        machine leaves it from node ``2i + 1 - e``. The depot is node 0 (= 1).
        """
        return self._flat  # type: ignore[attr-defined]

    # -- properties of d ---------------------------------------------------
    def triangle_violation(self, tol: float = 1e-9) -> float:
        """Largest relative violation of d(x,z) <= d(x,y) + d(y,z) over entrance points.

        Checked on the flat matrix over all pairs through every intermediate
        entrance point; 0 means d is a metric closure (shortest-path distances).
        """
        D = self.flat_distance
        worst = 0.0
        for y in range(D.shape[0]):
            via = D[:, y : y + 1] + D[y : y + 1, :]
            excess = D - via
            m = float(excess.max())
            if m > worst:
                worst = m
        scale = max(float(D.max()), 1.0)
        return worst / scale if worst > tol * scale else 0.0

    def obeys_triangle(self, tol: float = 1e-9) -> bool:
        """True when d satisfies the triangle inequality (to relative ``tol``)."""
        return self.triangle_violation(tol) == 0.0

    def with_machines(self, machines: tuple[Machine, ...]) -> Instance:
        """A copy with another fleet."""
        return Instance(self.name, self.line_length, self.distance, tuple(machines),
                        self.line_field, self.line_rank, self.farm, dict(self.meta))
