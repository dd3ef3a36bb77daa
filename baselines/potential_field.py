"""An attractive/repulsive potential-field velocity law: a non-chapter navigation baseline.

The form is Khatib's (Int. J. Robotics Research 5(1), 1986): a quadratic well at the goal and,
around each obstacle, the FIRAS barrier that grows without bound at the obstacle's surface and
vanishes beyond an influence distance rho_0::

    U(p) = 1/2 k_att |p - g|^2
           + sum_o 1/2 k_rep (1/rho_o - 1/rho_0)^2   for rho_o < rho_0 (else 0)
    rho_o = |p - c_o| - R_o              (distance to the obstacle's surface)
    v(p) = -grad U(p), then scaled down to |v| <= max_speed

The velocity is the negative gradient itself (the gains carry 1/s), so the law is a first-order
"move down the potential" command. ``R_o`` is the radius to keep clear of the obstacle's centre
(for robots: robot radius + obstacle radius). Inside that radius rho is held at ``min_distance``
so that the push out stays finite. Like every such field it has local minima: an obstacle
exactly on the line to the goal gives no sideways push (the symmetry the tests check), and
the robot stalls where the forces balance.

The module also holds the potential-field agent, :class:`PotentialNavigateAgent`
(``potential_navigate``), on the plumbing the three ``OmniNavigate-v0`` agents share
(``navigation.NavigateAgentBase``); the straight-line agent is in ``naive.py``, the GA planner
agent in ``ga_planner.py``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mavsoccer.baselines.navigation import NavigateAgentBase

__all__ = [
    "PotentialNavigateAgent",
    "potential",
    "potential_field_velocity",
]

# Defaults are ours: k_att 1/s reaches 2 m/s two metres out; k_rep and rho_0 give a push of
# ~0.7 m/s at 0.3 m from a surface and saturate closer in; 2 m/s is below the 3 m/s v_max of an
# SSL robot (robotics-erlangen/framework config/robots/generation_2020.txt).
K_ATT = 1.0
K_REP = 0.05
INFLUENCE = 0.5
MAX_SPEED = 2.0
MIN_DISTANCE = 1e-3


def _as_obstacles(obstacles: np.ndarray, obstacle_radius: float | np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray]:
    centres = np.asarray(obstacles, dtype=float).reshape(-1, 2)
    radii = np.broadcast_to(np.asarray(obstacle_radius, dtype=float), centres.shape[:1])
    return centres, radii


def potential(position: np.ndarray, goal: np.ndarray, obstacles: np.ndarray,
              obstacle_radius: float | np.ndarray, *, k_att: float = K_ATT,
              k_rep: float = K_REP, influence: float = INFLUENCE,
              min_distance: float = MIN_DISTANCE) -> float:
    """U(p) of the module docstring (m^2/s), for checks and plots."""
    p = np.asarray(position, dtype=float)
    g = np.asarray(goal, dtype=float)
    centres, radii = _as_obstacles(obstacles, obstacle_radius)
    u = 0.5 * k_att * float(np.sum((p - g) ** 2))
    if centres.shape[0]:
        rho = np.maximum(np.linalg.norm(p - centres, axis=1) - radii, min_distance)
        near = rho < influence
        u += float(np.sum(0.5 * k_rep * (1.0 / rho[near] - 1.0 / influence) ** 2))
    return u


def potential_field_velocity(position: np.ndarray, goal: np.ndarray, obstacles: np.ndarray,
                             obstacle_radius: float | np.ndarray, *, k_att: float = K_ATT,
                             k_rep: float = K_REP, influence: float = INFLUENCE,
                             max_speed: float = MAX_SPEED,
                             min_distance: float = MIN_DISTANCE) -> np.ndarray:
    """v = -grad U at ``position`` (2,), saturated at ``max_speed``; metres and m/s.

    ``obstacles`` (K, 2) centres (K may be 0), ``obstacle_radius`` R_o scalar or (K,).
    Where the position coincides with an obstacle's centre the push points away from the goal
    (or along +x when the goal is there too).
    """
    p = np.asarray(position, dtype=float).reshape(2)
    g = np.asarray(goal, dtype=float).reshape(2)
    if max_speed <= 0 or influence <= 0 or min_distance <= 0:
        raise ValueError("max_speed, influence and min_distance must be positive")
    centres, radii = _as_obstacles(obstacles, obstacle_radius)
    v = k_att * (g - p)
    if centres.shape[0]:
        away = p - centres  # (K, 2)
        dist = np.linalg.norm(away, axis=1)
        rho = np.maximum(dist - radii, min_distance)
        near = rho < influence
        if near.any():
            fallback = -v / np.linalg.norm(v) if np.any(v) else np.array([1.0, 0.0])
            unit = np.where(dist[:, None] > 0, away / np.where(dist > 0, dist, 1.0)[:, None],
                            fallback)
            gain = k_rep * (1.0 / rho - 1.0 / influence) / rho**2
            # d rho / dp is the unit vector away from the centre; held rho has no gradient in
            # the model, but the push out is what a robot inside the disc needs, so keep it.
            v = v + np.sum((gain * near)[:, None] * unit, axis=0)
    speed = float(np.hypot(v[0], v[1]))
    if speed > max_speed:
        v = v * (max_speed / speed)
    return v


class PotentialNavigateAgent(NavigateAgentBase):
    """``potential_navigate``: the attractive/repulsive field of :func:`potential_field_velocity`
    on the extrapolated camera obstacles, saturated at the cruise speed and the stopping profile.

    ``obstacle_radius`` R_o is the distance from an obstacle's centre to keep clear (robot +
    obstacle radius, 0.18 m, plus ``margin``). ``gain`` scales k_att and k_rep together (the
    same field, traversed faster): with the module's k_att = 1/s the linear well alone would
    take ~3 s for the last 1.5 m, so the default 3 lets the stopping profile, not the well,
    set the approach, as it does for the other navigation agents. ``influence`` rho_0 0.8 m
    (the module's 0.5 m reacts too late to robots that move at up to 0.8 m/s; both tried on
    development seeds 0-99, as were margin 0 / 0.05 / 0.12 and gain 1 / 3).
    """

    def __init__(self, env: Any, margin: float = 0.05, gain: float = 3.0,
                 influence: float = 0.8, **kwargs: Any) -> None:
        super().__init__(env, **kwargs)
        if gain <= 0 or influence <= 0:
            raise ValueError("gain and influence must be > 0")
        self.obstacle_radius = 2.0 * self.robot_radius + float(margin)
        self.k_att, self.k_rep = K_ATT * float(gain), K_REP * float(gain)
        self.influence = float(influence)

    def velocity(self, position: np.ndarray, goal: np.ndarray,
                 obstacles: np.ndarray) -> np.ndarray:
        remaining = float(np.hypot(*(goal - position)))
        return potential_field_velocity(position, goal, obstacles, self.obstacle_radius,
                                        k_att=self.k_att, k_rep=self.k_rep,
                                        influence=self.influence,
                                        max_speed=max(self.speed_limit(remaining), 1e-3))
