"""What a SoccerWorld needs to be copied: the commands since its last reset, replayed.

pybullet's state cannot be copied between clients bit for bit (its solver warm-starts from the
contact points it caches between steps, which no API writes), but a rebuilt world is
deterministic: the same build and the same calls give the same trajectory
(tests/envs/soccer/test_world.py). So a world keeps, since its last rebuild, the build's
arguments and every call that changes pybullet's state -- the substeps' set-points and kick /
dribble requests, the placements and the contact queries (``performCollisionDetection``
refreshes the contact cache) -- and a copy (``SoccerWorld.__setstate__``, used by pickle and
``copy.deepcopy``) opens its own client, rebuilds and replays them. The log grows by one entry
a frame (its set-points: about a kilobyte for ten robots) and is cleared at every reset.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["ReplayLog"]


class ReplayLog:
    """The calls since the last build, in order."""

    def __init__(self) -> None:
        self.entries: list[tuple] = []

    def start(self, poses: np.ndarray, ball_xy: np.ndarray, ball_v: np.ndarray,
              variation: Any) -> None:
        """A rebuild: the log starts again from it."""
        self.entries = [("build", poses, ball_xy, ball_v, variation)]

    def steps(self, setpoints: np.ndarray, chosen: list | None) -> None:
        """Substeps with set-points (S, n, 3) and requests (a list of S, or None)."""
        self.entries.append(("steps", setpoints, chosen))

    def frame(self, setpoints: np.ndarray, chosen: list | None) -> None:
        """A frame of substeps with the same set-points (n, 3) and requests."""
        self.entries.append(("frame", setpoints, chosen))

    def call(self, name: str, *args: Any) -> None:
        """A placement or a contact query: the world's method ``name`` with ``args``."""
        self.entries.append(("call", name, args))

    def replay(self, world: Any) -> None:
        """Drive ``world`` (just built with the same constructor arguments) through the logged
        calls; it logs them again as it goes."""
        for entry in self.entries:
            kind = entry[0]
            if kind == "build":
                world._build(*entry[1:])
            elif kind == "steps":
                world._run(entry[1], entry[2])
            elif kind == "frame":
                world._frame(entry[1], entry[2])
            else:
                getattr(world, entry[1])(*entry[2])
