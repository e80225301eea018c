"""A tiny instance small enough to score by hand (shared by several tests).

Points: depot O; line 1 (length 100) with ends 1a (entrance 0) and 1b
(entrance 1); line 2 (length 50) with ends 2a, 2b. Symmetric distances:

    O-1a 10, O-1b 30, O-2a 20, O-2b 40,
    1a-2a 15, 1a-2b 25, 1b-2a 35, 1b-2b 5,   1a-1b 100, 2a-2b 50.

Machines (v_w, v_v, c_w, c_v): M1 (2, 5, 0.01, 0.004), M2 (1, 4, 0.008, 0.005).
"""

from __future__ import annotations

import numpy as np

from instances.instance import Instance
from instances.machines import Machine

POINTS = ["O", "1a", "1b", "2a", "2b"]
PAIRS = {("O", "1a"): 10, ("O", "1b"): 30, ("O", "2a"): 20, ("O", "2b"): 40,
         ("1a", "2a"): 15, ("1a", "2b"): 25, ("1b", "2a"): 35, ("1b", "2b"): 5,
         ("1a", "1b"): 100, ("2a", "2b"): 50}


def point(i: int, a: int) -> str:
    return "O" if i == 0 else f"{i}{'ab'[a]}"


def hand_instance() -> Instance:
    def dist(u: str, v: str) -> float:
        return 0.0 if u == v else float(PAIRS.get((u, v), PAIRS.get((v, u))))

    d = np.array([[[[dist(point(i, a), point(j, b)) for b in (0, 1)] for a in (0, 1)]
                   for j in range(3)] for i in range(3)])
    machines = (Machine("M1", 2.0, 5.0, 0.01, 0.004), Machine("M2", 1.0, 4.0, 0.008, 0.005))
    return Instance("hand", np.array([0.0, 100.0, 50.0]), d, machines)
