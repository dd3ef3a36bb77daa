"""The one-dimensional extended Kohonen map of Pruter, Burchardt and Salomon (2007), Sect. 2.3.

The map takes the desired driving direction phi and returns three wheel-speed factors; the
run-time law (their Fig. 8) multiplies the factors by the desired speed v and adds the wheel
speeds of the desired rotation omega. ``KohonenMap1D`` stores and returns factors only; the
wheel geometry lives with ``SlipCompensator`` (the run-time law for one robot's map at one
speed, reusable by any team agent) and ``SpeedScheduledCompensator`` (maps at several speeds,
interpolated in speed), which are fitted from the camera-measured calibration runs of
``som_calibration`` (the chapter's Sect. 2.2 measurement) and which ``SOMDriveAgent`` (the
``som`` baseline) drives with. Angles are in radians inside (the chapter's degrees appear only
in comments).

Decisions where the chapter (Pruter et al. 2007, Sect. 2, Eq. 2) leaves a gap: how the map's
targets between the 12 measured directions were obtained, the number of training samples, the
angle wrap at 0/360 degrees, and how the neighbourhood h shrinks:

* The map is a *ring*: phi wraps at 0/360 deg, so node 0 and node n-1 are neighbours and all
  angle differences are taken modulo 2 pi.
* Eq. 2 is read with the input x_k (as printed it says x_j). The extended map updates each
  node's label (the three factors) by the same rule toward the sample's target factors,
  ``label_j += eta h(i, j) (y_k - label_j)``, and the node angle toward the sample's direction.
* h starts as the chapter's neighbourhood 1 / 0.5 / 0 (winner / ring neighbours / others), and
  the neighbours' weight is halved whenever eta is (0.5, 0.25, ..., 0.03): the chapter says
  that eta and h both "have to be decreased" during learning but gives a schedule for eta
  only. Why it matters: a neighbour weight held at 0.5 pulls every label toward its
  neighbours' samples to the end, smoothing the correction over about three nodes (34 deg at
  32 nodes); the correction changes quickly with the direction where the start slips. On the
  development robots 101-106 (``mavsoccer reproduce som-drift``'s directions and speed) the
  held weight left a mean ``drift_deg`` of 0.67 deg with the circle calibration (3.6x less
  than the naive agent's 2.41 deg) and 0.61 deg with the steady one (4.0x); the shrinking
  weight 0.49 deg (4.9x) and 0.44 deg (5.5x). (A weight of 0 throughout gave 4.9x and 5.4x,
  no training at all, the labels' linear start, 5.3x and 5.8x.) ``shrink_neighbourhood=False``
  keeps the weight (the previous behaviour).
* One iteration = one cycle = one pass over the training set in an order drawn from the rng;
  eta starts at 0.3 and is halved every 30 cycles; training stops after 150 iterations
  (eta: 0.3, 0.15, 0.075, 0.0375, 0.01875).
* Output: the activation a_i = exp(-d_i) (Eq. 3) picks the two most active units, and the
  factors are interpolated *linearly in angle* between them (Fig. 8, step 3). We take the pair
  of ring neighbours that brackets phi; for a map whose nodes keep their ring order and near-even
  spacing (as the equidistant start and the small training steps give) these are the two most
  active units, and bracketing never extrapolates. An input exactly on a node returns that
  node's label. (A weighted average with weights exp(-d) would depend on the angle unit and
  would not return a node's label at the node.)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

# The calibration runs live in their own module; re-exported here, where callers found them.
from mavsoccer.baselines.som_calibration import (
    CALIBRATION_SEED_BASE,
    MEASURES,
    DriveCalibration,
    HoldAction,
    _to_action,
    calibrate_drive,
    calibrate_speeds,
    drive_and_measure,
    fit_body_velocity,
    make_calibration_env,
)

__all__ = [
    "CALIBRATION_SEED_BASE",
    "DriveCalibration",
    "HoldAction",
    "KohonenMap1D",
    "MEASURES",
    "SOMDriveAgent",
    "SlipCompensator",
    "SpeedScheduledCompensator",
    "calibrate_drive",
    "calibrate_speeds",
    "drive_and_measure",
    "fit_body_velocity",
    "make_calibration_env",
    "ring_difference",
    "runtime_wheel_speeds",
]

TWO_PI = 2.0 * np.pi


def ring_difference(a: np.ndarray | float, b: np.ndarray | float) -> np.ndarray:
    """a - b wrapped to [-pi, pi)."""
    return (np.asarray(a) - np.asarray(b) + np.pi) % TWO_PI - np.pi


class KohonenMap1D:
    """A ring of ``n_nodes`` units over the driving direction, each labelled with factors.

    >>> som = KohonenMap1D(32).fit(directions, factors, rng)   # doctest: +SKIP
    >>> som.factors(np.deg2rad([0.0, 95.0]))                   # doctest: +SKIP
    """

    def __init__(self, n_nodes: int = 32, n_outputs: int = 3, eta0: float = 0.3,
                 halve_every: int = 30, n_iterations: int = 150,
                 neighbour_weight: float = 0.5, train_angles: bool = True,
                 shrink_neighbourhood: bool = True) -> None:
        # Defaults: Pruter et al. 2007, Sect. 2.3-2.4 (32 neurons; eta 0.3 halved every 30
        # cycles, stop after 150; h = 1 / 0.5 / 0).
        if n_nodes < 1 or n_outputs < 1:
            raise ValueError(f"n_nodes and n_outputs must be >= 1, got {n_nodes}, {n_outputs}")
        if eta0 <= 0 or halve_every < 1 or n_iterations < 0:
            raise ValueError("eta0 > 0, halve_every >= 1 and n_iterations >= 0 are required")
        self.n_nodes = n_nodes
        self.n_outputs = n_outputs
        self.eta0 = eta0
        self.halve_every = halve_every
        self.n_iterations = n_iterations
        self.neighbour_weight = neighbour_weight
        self.train_angles = train_angles
        self.shrink_neighbourhood = shrink_neighbourhood
        # phi_i <- i * 360 / n (Sect. 2.3), in radians.
        self.angles = np.arange(n_nodes) * (TWO_PI / n_nodes)
        self.labels = np.zeros((n_nodes, n_outputs))
        self.eta_history: list[float] = []

    def learning_rate(self, iteration: int) -> float:
        """eta at a (0-based) iteration: eta0 halved every ``halve_every`` iterations."""
        return self.eta0 * 0.5 ** (iteration // self.halve_every)

    def neighbour_weight_at(self, iteration: int) -> float:
        """h of the winner's ring neighbours at a (0-based) iteration: ``neighbour_weight``,
        halved with eta if ``shrink_neighbourhood``."""
        if not self.shrink_neighbourhood:
            return self.neighbour_weight
        return self.neighbour_weight * 0.5 ** (iteration // self.halve_every)

    def fit(self, directions: np.ndarray, factors: np.ndarray,
            rng: np.random.Generator, init_labels: bool = True) -> KohonenMap1D:
        """Train on samples (direction phi_k [rad], target factors y_k) by the chapter's rule.

        ``directions`` (N,), ``factors`` (N, n_outputs). With ``init_labels`` each node's
        label starts at the samples' targets interpolated linearly in angle round the ring at
        the node (so that a map with more nodes than samples starts smooth rather than in
        steps; ours: the chapter does not say how labels start), otherwise the current labels
        are refined.
        """
        phi = np.asarray(directions, dtype=float).reshape(-1) % TWO_PI
        y = np.asarray(factors, dtype=float).reshape(phi.size, self.n_outputs)
        if phi.size == 0:
            raise ValueError("KohonenMap1D.fit: no training samples")
        if not (np.all(np.isfinite(phi)) and np.all(np.isfinite(y))):
            raise ValueError("KohonenMap1D.fit: directions and factors must be finite")
        if init_labels:
            order = np.argsort(phi, kind="stable")
            ring_phi = np.concatenate([phi[order] - TWO_PI, phi[order], phi[order] + TWO_PI])
            ring_y = np.concatenate([y[order]] * 3)
            self.labels = np.stack([np.interp(self.angles, ring_phi, ring_y[:, j])
                                    for j in range(self.n_outputs)], axis=1)
        n = self.n_nodes
        angles, labels = self.angles, self.labels
        # Neighbourhood on the ring: offsets -1, 0, +1 with h = 0.5, 1, 0.5 (fewer nodes: the
        # same node is not updated twice).
        offsets = [0] if n == 1 else ([0, 1] if n == 2 else [-1, 0, 1])
        is_neighbour = np.array([o != 0 for o in offsets])
        offsets_arr = np.array(offsets)
        self.eta_history = []
        for iteration in range(self.n_iterations):
            eta = self.learning_rate(iteration)
            self.eta_history.append(eta)
            h = np.where(is_neighbour, self.neighbour_weight_at(iteration), 1.0)
            for k in rng.permutation(phi.size):
                # The winner: smallest distance d_i on the ring (largest activation e^-d_i).
                winner = int(np.abs(ring_difference(phi[k], angles)).argmin())
                nodes = (winner + offsets_arr) % n
                step = eta * h
                if self.train_angles:
                    angles[nodes] = (angles[nodes]
                                     + step * ring_difference(phi[k], angles[nodes])) % TWO_PI
                labels[nodes] += step[:, None] * (y[k] - labels[nodes])
        return self

    def activations(self, directions: np.ndarray) -> np.ndarray:
        """a_i = exp(-d_i) (Eq. 3), d_i the ring distance in radians; (..., n_nodes)."""
        phi = np.asarray(directions, dtype=float)
        return np.exp(-np.abs(ring_difference(phi[..., None], self.angles)))

    def factors(self, directions: np.ndarray | float) -> np.ndarray:
        """Wheel-speed factors at ``directions`` [rad], (...,) -> (..., n_outputs).

        Linear interpolation in angle between the two ring nodes that bracket each direction.
        """
        phi = np.asarray(directions, dtype=float) % TWO_PI
        order = np.argsort(self.angles, kind="stable")
        sorted_angles = self.angles[order]
        n = self.n_nodes
        upper_pos = np.searchsorted(sorted_angles, phi, side="right") % n
        lower_pos = (upper_pos - 1) % n
        lower, upper = order[lower_pos], order[upper_pos]
        d_lower = (phi - self.angles[lower]) % TWO_PI
        d_upper = (self.angles[upper] - phi) % TWO_PI
        span = d_lower + d_upper
        w_upper = np.where(span > 0, d_lower / np.where(span > 0, span, 1.0), 0.0)
        w_upper = w_upper[..., None]
        return (1.0 - w_upper) * self.labels[lower] + w_upper * self.labels[upper]


def runtime_wheel_speeds(som: KohonenMap1D, direction: np.ndarray | float,
                         speed: np.ndarray | float,
                         rotation_wheel_speeds: np.ndarray | float = 0.0) -> np.ndarray:
    """Fig. 8: factors(phi) * v + the wheel speeds of the desired rotation omega.

    ``rotation_wheel_speeds`` (..., n_outputs) are the nominal inverse kinematics of the pure
    rotation omega, which the caller (who knows the wheel geometry) computes.
    """
    speed = np.asarray(speed, dtype=float)
    return som.factors(direction) * speed[..., None] + np.asarray(rotation_wheel_speeds)


LABEL_KINDS = ("full", "residual")


class SlipCompensator:
    """The chapter's run-time law (Fig. 8) on a calibrated Kohonen map, for one robot.

    ``body_command(direction_world, speed, omega, heading)``: the travel direction in the robot
    frame, phi = direction_world - heading, goes into the map; its wheel-speed factors (rad/s per
    m/s) times the speed, plus the nominal wheel speeds of the rotation omega, are the wheel
    set-points; these are returned as the robot-frame body command (vx, vy, omega) in SI units
    whose nominal inverse kinematics gives exactly those set-points (the env's action is a body
    velocity; three wheels make the kinematics invertible). Normalise by the robot's
    ``max_speed`` / ``max_angular_speed`` to make an env action.

    ``labels="full"`` (the chapter's): each node holds the three wheel speeds per unit speed.
    ``labels="residual"`` (ours): each node holds the difference from the nominal inverse
    kinematics, which is added back exactly; then even a few nodes leave no interpolation error
    in the nominal part. An uncalibrated (``nominal``) compensator returns the naive command:
    exactly for residual labels, to the chord error of linear interpolation for full labels
    (32 nodes: < 0.01 deg and < 0.5 % in speed).
    """

    def __init__(self, som: KohonenMap1D, robot: Any, labels: str = "full") -> None:
        if labels not in LABEL_KINDS:
            raise ValueError(f"labels must be one of {LABEL_KINDS}, got {labels!r}")
        if som.n_outputs != 3:
            raise ValueError(f"the map must have 3 outputs (wheels), got {som.n_outputs}")
        from mavsoccer.baselines.kinematics import wheel_to_body_matrix
        from mavsoccer.envs.soccer.drive import wheel_jacobian

        self.som = som
        self.robot = robot
        self.labels = labels
        jacobian = wheel_jacobian(robot)
        self._body_to_wheels = jacobian.T / robot.wheel_radius  # row vector @ -> wheel speeds
        self._wheels_to_body = wheel_to_body_matrix(robot).T  # its inverse

    # -- construction --------------------------------------------------------------------------
    def nominal_factors(self, direction_body: np.ndarray | float) -> np.ndarray:
        """Wheel speeds per m/s of the nominal kinematics for travel in ``direction_body``."""
        phi = np.asarray(direction_body, dtype=float)
        unit = np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], axis=-1)
        return unit @ self._body_to_wheels

    @classmethod
    def nominal(cls, robot: Any, n_nodes: int = 32, labels: str = "full") -> SlipCompensator:
        """An uncalibrated compensator: the nominal kinematics at every node (an ideal robot)."""
        compensator = cls(KohonenMap1D(n_nodes), robot, labels)
        if labels == "full":
            compensator.som.labels = compensator.nominal_factors(compensator.som.angles)
        return compensator

    @classmethod
    def fit(cls, calibration: DriveCalibration, robot: Any, n_nodes: int = 32,
            labels: str = "full", seed: int = 0, **map_kwargs: Any) -> SlipCompensator:
        """Train an ``n_nodes`` map on the calibration's (direction, wheel speeds / v) samples
        with the chapter's schedule (``KohonenMap1D`` defaults; ``map_kwargs`` override)."""
        compensator = cls(KohonenMap1D(n_nodes, **map_kwargs), robot, labels)
        factors = (calibration.commands @ compensator._body_to_wheels) / calibration.speed
        if labels == "residual":
            factors = factors - compensator.nominal_factors(calibration.directions)
        compensator.som.fit(calibration.directions, factors, np.random.default_rng(seed))
        return compensator

    # -- run time ------------------------------------------------------------------------------
    def wheel_factors(self, direction_body: np.ndarray | float) -> np.ndarray:
        """The map's wheel speeds per m/s of travel in ``direction_body`` (rad), (..., 3)."""
        factors = self.som.factors(direction_body)
        if self.labels == "residual":
            factors = factors + self.nominal_factors(np.asarray(direction_body, dtype=float)
                                                     % TWO_PI)
        return factors

    def wheel_speeds(self, direction_body: float, speed: float, omega: float) -> np.ndarray:
        """Fig. 8: factors(phi) * v + the nominal wheel speeds of the rotation omega (rad/s)."""
        rotation = np.array([0.0, 0.0, float(omega)]) @ self._body_to_wheels
        return runtime_wheel_speeds(self.som, direction_body, speed, rotation) if (
            self.labels == "full") else self.wheel_factors(direction_body) * speed + rotation

    def body_command(self, direction_world: float, speed: float, omega: float,
                     heading: float) -> np.ndarray:
        """(3,) robot-frame (vx, vy, omega), SI, that makes this robot travel along
        ``direction_world`` (rad, world frame) at ``speed`` (m/s) while turning at ``omega``
        (rad/s), for a robot whose heading is ``heading`` (rad, world frame)."""
        values = (direction_world, speed, omega, heading)
        if not all(math.isfinite(float(v)) for v in values):
            raise ValueError(f"SlipCompensator.body_command: non-finite input {values}")
        if speed < 0:
            raise ValueError(f"SlipCompensator.body_command: speed must be >= 0, got {speed}")
        phi = (float(direction_world) - float(heading)) % TWO_PI
        return self.wheel_speeds(phi, float(speed), float(omega)) @ self._wheels_to_body


class SpeedScheduledCompensator:
    """Slip compensation calibrated at several speeds: one ``SlipCompensator`` per calibration
    speed, the wheel-speed factors interpolated linearly in the commanded speed between the two
    calibration speeds that bracket it (held at the nearest one outside their range), then the
    chapter's run-time law (Fig. 8). The chapter's drift depends on the speed (Fig. 6: four
    speeds) but it trains one map over phi; a map per speed is ours. With one calibration it is
    that speed's ``SlipCompensator``, whatever the commanded speed."""

    def __init__(self, compensators: Sequence[SlipCompensator], speeds: Sequence[float]) -> None:
        self.compensators = tuple(compensators)
        self.speeds = np.array([float(v) for v in speeds])
        if not self.compensators or len(self.compensators) != self.speeds.size:
            raise ValueError("one compensator per calibration speed is required")
        if np.any(np.diff(self.speeds) <= 0) or self.speeds[0] <= 0:
            raise ValueError(f"calibration speeds must be > 0 and increasing: {self.speeds}")
        self.robot = self.compensators[0].robot

    @classmethod
    def fit(cls, calibrations: Sequence[DriveCalibration], robot: Any, n_nodes: int = 32,
            labels: str = "full", seed: int = 0, **map_kwargs: Any
            ) -> SpeedScheduledCompensator:
        """``SlipCompensator.fit`` on each calibration (sorted by speed)."""
        ordered = sorted(calibrations, key=lambda c: c.speed)
        return cls([SlipCompensator.fit(c, robot, n_nodes, labels, seed, **map_kwargs)
                    for c in ordered], [c.speed for c in ordered])

    def wheel_factors(self, direction_body: float, speed: float) -> np.ndarray:
        """(3,) wheel speeds per m/s of travel in ``direction_body`` (rad) at ``speed``."""
        speeds = self.speeds
        if speeds.size == 1 or speed <= speeds[0]:
            return self.compensators[0].wheel_factors(direction_body)
        if speed >= speeds[-1]:
            return self.compensators[-1].wheel_factors(direction_body)
        upper = int(np.searchsorted(speeds, speed, side="right"))
        w = (speed - speeds[upper - 1]) / (speeds[upper] - speeds[upper - 1])
        return ((1.0 - w) * self.compensators[upper - 1].wheel_factors(direction_body)
                + w * self.compensators[upper].wheel_factors(direction_body))

    def body_command(self, direction_world: float, speed: float, omega: float,
                     heading: float) -> np.ndarray:
        """As ``SlipCompensator.body_command``, with the factors interpolated in speed."""
        values = (direction_world, speed, omega, heading)
        if not all(math.isfinite(float(v)) for v in values):
            raise ValueError(f"SpeedScheduledCompensator.body_command: non-finite input {values}")
        if speed < 0:
            raise ValueError(f"SpeedScheduledCompensator.body_command: speed must be >= 0, "
                             f"got {speed}")
        base = self.compensators[0]
        phi = (float(direction_world) - float(heading)) % TWO_PI
        rotation = np.array([0.0, 0.0, float(omega)]) @ base._body_to_wheels
        wheels = self.wheel_factors(phi, float(speed)) * float(speed) + rotation
        return wheels @ base._wheels_to_body


def default_calibration_speeds(env: Any, count: int = 4) -> tuple[float, ...]:
    """``count`` speeds evenly over the env's ``speed_range``, its ends included (OmniDrive's
    default range: 0.3, 0.6, 0.9, 1.2 m/s; the chapter's Fig. 6 shows four speeds)."""
    low, high = getattr(env.unwrapped, "speed_range", (0.3, 1.2))
    if high <= low or count == 1:
        return (0.5 * (low + high),)
    return tuple(float(v) for v in np.linspace(low, high, count))


_CALIBRATIONS: dict[tuple, tuple[DriveCalibration, ...]] = {}  # see _calibrations


def _calibrations(env: Any, speeds: tuple[float, ...], n_directions: int, iterations: int,
                  measure: str, seed: int) -> tuple[DriveCalibration, ...]:
    """``calibrate_speeds`` on a copy of ``env``, remembered for this process: the world is
    deterministic given its configuration, the robot and the episode seeds, so a second agent
    for the same robot and settings (a hybrid and its baseline, say) would drive the very same
    runs."""
    u = env.unwrapped
    key = (repr(u.config), u.robot_seed, u.speed_range, u.heading, speeds, n_directions,
           iterations, measure, seed)
    if key not in _CALIBRATIONS:
        calibration_env = make_calibration_env(env)
        try:
            _CALIBRATIONS[key] = calibrate_speeds(calibration_env, speeds, n_directions,
                                                  iterations, seed, measure)
        finally:
            calibration_env.close()
        while len(_CALIBRATIONS) > 8:
            _CALIBRATIONS.pop(next(iter(_CALIBRATIONS)))
    return _CALIBRATIONS[key]


class SOMDriveAgent:
    """``OmniDrive-v0``: the chapter's Kohonen-map slip compensation (Sects. 2.2-2.4).

    At construction the agent calibrates its maps on the robot it will drive, on a copy of the
    env (same configuration, same ``robot_seed``): ``som_calibration.calibrate_speeds`` at
    ``calibration_speeds`` (default: four speeds over the env's speed range), ``n_directions``
    directions x ``iterations`` open-loop runs from rest each, corrected by ``measure``; then
    ``SpeedScheduledCompensator.fit`` (an ``n_nodes`` map per speed). That needs a fixed robot:
    with ``robot_seed=None`` (a new robot every episode) it raises.

    Each step: travel direction = the commanded world direction, speed = the commanded speed,
    omega = 0, through the compensator's ``body_command`` with the heading from ``heading``
    (``naive.drive_heading``): ``"start"`` (default) the start heading, open loop as the
    chapter's robots drove their map; ``"filtered"`` the camera heading through a low-pass
    (``naive.HeadingFilter``, gain ``heading_filter_gain``) started at the start heading;
    ``"camera"`` the raw camera heading, as ``naive_drive`` uses it.

    Why the defaults (measure "steady", heading "start", a shrinking neighbourhood): the
    calibration aims each direction's travel once the robot is at speed, which, open loop from
    rest, holds the start's heading jump; that jump repeats run after run on one robot, and a
    robot that then drives open loop repeats it too. A camera heading sees the jump and rotates
    the command a second time, so it goes with ``measure="body"`` (the steady drift in the
    robot frame). The map's neighbourhood shrinks with its learning rate (``KohonenMap1D``),
    as the chapter asks; held at 0.5 it smoothed the correction away where it changes quickly
    with the direction. Measured: in ``mavsoccer reproduce som-drift`` (held-out robots and
    directions, 0.75 m/s) the defaults cut mean ``drift_deg`` 5.3x and the 1 m circle 5.8x
    (the previous default, the chord calibration with the neighbourhood held, 3.3x and 3.6x;
    ``shrink_neighbourhood=False, measure="circle"`` restores it); on the leaderboard's
    OmniDrive task (robot 0, speeds 0.3-1.2 m/s, seeds 1000000-1000049) the IQM of
    ``drift_deg`` is 0.26 deg against the previous default's 0.49 deg (paired -0.25 [-0.37,
    -0.14]; naive 1.95 deg, paired against it -1.59 [-1.77, -1.44]) and the mean circle drift
    0.29 against 0.52 deg. The cost: 4 x 36 x 3 = 432 calibration runs of 3 s (10 s of wall
    time in the reproduction), remembered per process (``_calibrations``).

    ``calibration`` (a ``DriveCalibration`` or a sequence of them, for this robot) skips the
    calibration runs, e.g. to compare maps of several sizes on one calibration. Calibration
    episodes use seeds from ``CALIBRATION_SEED_BASE + 1000 seed``.
    """

    def __init__(self, env: Any, n_nodes: int = 32, n_directions: int = 36,
                 iterations: int = 3, calibration_speeds: Sequence[float] | None = None,
                 measure: str = "steady", heading: str = "start", labels: str = "full",
                 heading_filter_gain: float = 0.1, seed: int = 0,
                 calibration: DriveCalibration | Sequence[DriveCalibration] | None = None,
                 shrink_neighbourhood: bool = True) -> None:
        from mavsoccer.baselines.naive import DRIVE_HEADING_SOURCES, HeadingFilter

        if heading not in DRIVE_HEADING_SOURCES:
            raise ValueError(f"heading must be one of {DRIVE_HEADING_SOURCES}, got {heading!r}")
        if measure not in MEASURES:
            raise ValueError(f"measure must be one of {MEASURES}, got {measure!r}")
        unwrapped = env.unwrapped
        if calibration is None and getattr(unwrapped, "robot_seed", None) is None:
            raise ValueError(
                "SOMDriveAgent calibrates its map on the robot it drives (the chapter calibrated "
                "each robot); OmniDrive-v0 with robot_seed=None draws a new robot every episode. "
                "Pass robot_seed=<int> to the env.")
        robot = unwrapped.config.robot
        self.heading_source = heading
        self.heading_filter = HeadingFilter(heading_filter_gain)
        if calibration is None:
            speeds = tuple(float(v) for v in (calibration_speeds if calibration_speeds
                                              is not None else default_calibration_speeds(env)))
            calibration = _calibrations(env, speeds, n_directions, iterations, measure,
                                        CALIBRATION_SEED_BASE + 1000 * int(seed))
        elif isinstance(calibration, DriveCalibration):
            calibration = (calibration,)
        self.calibrations = tuple(calibration)
        self.compensator = SpeedScheduledCompensator.fit(
            self.calibrations, robot, n_nodes, labels, seed=seed,
            shrink_neighbourhood=shrink_neighbourhood)

    @property
    def calibration(self) -> DriveCalibration:
        """The calibration at the lowest speed (the only one for a one-speed agent)."""
        return self.calibrations[0]

    def reset(self, seed: int | None = None) -> None:
        self.heading_filter.reset()

    def act(self, observation: Any, info: dict[str, Any]) -> np.ndarray:
        from mavsoccer.baselines.naive import drive_heading

        target = info["target"]
        heading = drive_heading(self.heading_source, info, self.heading_filter)
        body = self.compensator.body_command(float(target["direction"]), float(target["speed"]),
                                             0.0, heading)
        return _to_action(body, self.compensator.robot)
