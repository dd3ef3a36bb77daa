"""The scripted team's online Kohonen slip map, learnt from the camera while the team plays
(``scripted_team.py`` explains why online), and the camera-track velocity fit it learns from."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mavsoccer.baselines.kinematics import world_to_body

__all__ = ["OnlineSlipMap", "fit_track_velocity"]


class OnlineSlipMap:
    """Per-robot Kohonen maps over the travel direction, learnt online from the camera, read out
    through ``som.SlipCompensator`` (residual labels: the correction to the nominal inverse
    kinematics, in wheel speeds per m/s, so an untrained map drives the naive command exactly).

    Sample (a self-supervised inverse model): over a window of ``window`` fresh camera frames
    in which the robot's commanded world velocity stayed steady, the camera gives the body
    velocity b that the command c really produced; to travel like b one must send c, so at the
    direction of b the label is pulled towards (c - b) / |b| (through the nominal kinematics)
    by the chapter's rule label_j += eta h (y - label_j) (winner h = 1, ring neighbours 0.5),
    with a constant ``eta`` (online: no schedule to end). The nodes' angles stay at i 360 / n.

    Only the *direction* drift (the chapter's stage 2) is learnt; the rotation it causes (stage
    1) is left to the heading loop, which closes on every frame: the camera's heading noise
    (2 deg a frame, the "paper" vision) makes omega over the short steady windows of play far
    noisier (about 0.25 rad/s over 6 frames) than the rotation drift itself (a few 0.01 rad/s).
    """

    def __init__(self, robot: Any, n_robots: int, n_nodes: int = 32, eta: float = 0.05,
                 window: int = 6, min_speed: float = 0.4, max_correction: float = 0.3) -> None:
        from mavsoccer.baselines.som import SlipCompensator

        if not 0.0 < eta <= 1.0 or window < 3:
            raise ValueError("eta must lie in (0, 1] and window >= 3")
        self.robot = robot
        self.n_robots = int(n_robots)
        self.eta, self.window = float(eta), int(window)
        self.min_speed, self.max_correction = float(min_speed), float(max_correction)
        self.compensators = [SlipCompensator.nominal(robot, n_nodes, labels="residual")
                             for _ in range(self.n_robots)]
        self._to_wheels = self.compensators[0]._body_to_wheels
        self.samples = np.zeros(self.n_robots, dtype=np.int64)

    def forget(self) -> None:
        """Clear every map (new robots)."""
        for comp in self.compensators:
            comp.som.labels[:] = 0.0
        self.samples[:] = 0

    def body_command(self, robot: int, direction: float, speed: float, omega: float,
                     heading: float) -> np.ndarray:
        """``SlipCompensator.body_command`` of robot ``robot``'s map (SI, robot frame)."""
        return self.compensators[robot].body_command(direction, speed, omega, heading)

    def learn(self, robot: int, command: np.ndarray, measured: np.ndarray) -> bool:
        """One sample: the steady body command ``command`` (3,) SI produced the camera-measured
        body velocity ``measured`` (3,). Returns whether it was used."""
        speed = float(np.hypot(measured[0], measured[1]))
        if speed < self.min_speed:
            return False
        correction = np.zeros(3)
        correction[0:2] = (np.asarray(command, dtype=float)[0:2] - measured[0:2]) / speed
        if np.hypot(correction[0], correction[1]) > self.max_correction:
            return False  # a contact or a wall, not the robot's own drift
        som = self.compensators[robot].som
        phi = math.atan2(measured[1], measured[0]) % (2.0 * math.pi)
        winner = int(np.rint(phi / (2.0 * math.pi) * som.n_nodes)) % som.n_nodes
        target = correction @ self._to_wheels
        for offset, h in ((0, 1.0), (-1, 0.5), (1, 0.5)):
            j = (winner + offset) % som.n_nodes
            som.labels[j] += self.eta * h * (target - som.labels[j])
        self.samples[robot] += 1
        return True


def fit_track_velocity(times: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """Body velocity (vx, vy, omega) of a short camera track (least-squares lines in x, y and
    the unwrapped heading; the body velocity at the track's middle heading)."""
    t = times - times.mean()
    denom = float(t @ t)
    heading = np.unwrap(poses[:, 2])
    vx, vy, omega = (t @ poses[:, 0]) / denom, (t @ poses[:, 1]) / denom, (t @ heading) / denom
    return np.array([*world_to_body((vx, vy), float(heading.mean())), omega])


