"""The one-dimensional extended Kohonen map of Pruter, Burchardt and Salomon (2007), Sect. 2.3.

The map takes the desired driving direction phi and returns three wheel-speed factors; the
run-time law (their Fig. 8) multiplies the factors by the desired speed v and adds the wheel
speeds of the desired rotation omega. ``KohonenMap1D`` stores and returns factors only; the
wheel geometry lives with ``SlipCompensator`` (the run-time law for one robot's map, reusable
by any team agent), which ``calibrate_drive`` fits from camera-measured calibration runs in
``OmniDrive-v0`` and ``SOMDriveAgent`` (the ``som`` baseline) drives with. Angles are in
radians inside (the chapter's degrees appear only in comments).

Decisions where the chapter (Pruter et al. 2007, Sect. 2, Eq. 2) leaves a gap: how the map's
targets between the 12 measured directions were obtained, the number of training samples, the
angle wrap at 0/360 degrees, and how the neighbourhood h shrinks:

* The map is a *ring*: phi wraps at 0/360 deg, so node 0 and node n-1 are neighbours and all
  angle differences are taken modulo 2 pi.
* Eq. 2 is read with the input x_k (as printed it says x_j). The extended map updates each
  node's label (the three factors) by the same rule toward the sample's target factors,
  ``label_j += eta h(i, j) (y_k - label_j)``, and the node angle toward the sample's direction.
* h is the chapter's fixed neighbourhood 1 / 0.5 / 0 (winner / ring neighbours / others); the
  text's "h must shrink" is not applied, since the given h does not shrink.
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
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = [
    "CALIBRATION_SEED_BASE",
    "DriveCalibration",
    "KohonenMap1D",
    "SOMDriveAgent",
    "SlipCompensator",
    "calibrate_drive",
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
                 neighbour_weight: float = 0.5, train_angles: bool = True) -> None:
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
        # phi_i <- i * 360 / n (Sect. 2.3), in radians.
        self.angles = np.arange(n_nodes) * (TWO_PI / n_nodes)
        self.labels = np.zeros((n_nodes, n_outputs))
        self.eta_history: list[float] = []

    def learning_rate(self, iteration: int) -> float:
        """eta at a (0-based) iteration: eta0 halved every ``halve_every`` iterations."""
        return self.eta0 * 0.5 ** (iteration // self.halve_every)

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
        h = np.array([1.0 if o == 0 else self.neighbour_weight for o in offsets])
        offsets_arr = np.array(offsets)
        self.eta_history = []
        for iteration in range(self.n_iterations):
            eta = self.learning_rate(iteration)
            self.eta_history.append(eta)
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


# =============================================================================================
# Slip compensation on the robot: calibration, the run-time law, the OmniDrive agent.
# =============================================================================================
#
# Calibration (ours, in place of the chapter's hand-made two stages, Sect. 2.2): a self-supervised
# inverse model, learnt by iterative correction. For each calibration direction phi (robot frame)
# the robot drives open loop at a constant body command c; the camera alone measures the body
# velocity it really drove, b = (vx, vy, omega) (a least-squares fit of the camera track, see
# ``fit_body_velocity``); the command is corrected by the error through the nominal kinematics,
# c <- c + (b_desired - b), b_desired = (v cos phi, v sin phi, 0), and driven again. The omega
# term is the chapter's stage 1 (rotation compensation: correct the wheels until the heading
# stays constant), the (vx, vy) term its stage 2 (drift: correct until the robot goes where it is
# sent); we do both at once because the nominal kinematics decouple them to first order, and an
# automated loop needs no hand correction. The map is then trained on (phi, wheel speeds of c /
# v), all three wheels (the chapter's labels), and the run-time law is the chapter's Fig. 8.

CALIBRATION_SEED_BASE = 3_000_000  # episode seeds of calibration runs: outside the protocol's
# training (seed * 1000 + i), validation (500_000 + ...) and held-out (1_000_000 + ...) ranges.


def fit_body_velocity(times: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """The constant body velocity (vx, vy, omega) that best explains a camera track.

    ``times`` (N,) capture times, ``poses`` (N, 3) camera poses (x, y, heading). The heading is
    fitted as h0 + omega t (least squares on the unwrapped heading); with that heading the
    position of a robot driving the constant body velocity (vx, vy) is
    p(t) = p0 + vx (C(t), S(t)) + vy (-S(t), C(t)), C and S the integrals of cos h and sin h, which
    is linear in (p0, vx, vy): a second least-squares fit gives them.
    """
    t = np.asarray(times, dtype=float)
    poses = np.asarray(poses, dtype=float)
    if t.size < 4:
        raise ValueError(f"fit_body_velocity needs at least 4 captures, got {t.size}")
    t = t - t[0]
    heading = np.unwrap(poses[:, 2])
    omega, h0 = np.polyfit(t, heading, 1)
    if abs(omega) < 1e-9:
        c_int, s_int = t * math.cos(h0), t * math.sin(h0)
    else:
        c_int = (np.sin(h0 + omega * t) - math.sin(h0)) / omega
        s_int = (math.cos(h0) - np.cos(h0 + omega * t)) / omega
    n = t.size
    design = np.zeros((2 * n, 4))
    design[:n, 0] = 1.0
    design[n:, 1] = 1.0
    design[:n, 2], design[n:, 2] = c_int, s_int
    design[:n, 3], design[n:, 3] = -s_int, c_int
    rhs = np.concatenate([poses[:, 0], poses[:, 1]])
    solution = np.linalg.lstsq(design, rhs, rcond=None)[0]
    return np.array([solution[2], solution[3], omega])


def _steady_after_s(env: Any, speed: float) -> float:
    """When a run from rest has reached its speed: the command delay, the setpoint ramp (if the
    robot has one) and 0.25 s for the speed loops to settle."""
    config = env.unwrapped.config
    ramp = float(getattr(config.robot, "max_acceleration", 1.0))
    delay = config.latency.command_delay_s + config.latency.jitter_s
    return delay + speed / ramp + 0.25


def drive_and_measure(env: Any, body_command: np.ndarray, direction_body: float, speed: float,
                      seed: int) -> np.ndarray:
    """One open-loop calibration run in ``OmniDrive-v0``: reset with the direction and speed (so
    the run is placed on the field), hold the robot-frame ``body_command`` (SI) for the whole
    episode, and return the body velocity the camera saw (``fit_body_velocity`` over the fresh
    detections once the robot is at speed). Reads ``info["vision"]`` only."""
    unwrapped = env.unwrapped
    robot = unwrapped.config.robot
    fresh_age = unwrapped.config.latency.vision_frames
    heading = float(getattr(unwrapped, "heading", 0.0))
    options = {"direction": heading + direction_body, "speed": speed, "heading": heading}
    from mavsoccer.baselines.rollout import play_episode

    times, poses = [], []
    after = math.inf

    def collect(info: dict[str, Any]) -> None:
        vision = info["vision"]
        if vision["age_frames"] <= fresh_age and vision["capture_time_s"] >= after:
            times.append(vision["capture_time_s"])
            poses.append(np.array(vision["pose"], dtype=float))

    def on_step(t: int, observation: Any, info: dict[str, Any]) -> None:
        nonlocal after
        if t == 0:  # the reset's info: the run has not moved yet
            after = _steady_after_s(env, speed)
        else:
            collect(info)

    episode = play_episode(env, HoldAction(_to_action(body_command, robot)), seed,
                           options=options, on_step=on_step)
    collect(episode.final_info)
    if len(times) < 10:
        raise ValueError(
            f"calibration run too short: {len(times)} camera captures after the robot reached "
            f"speed ({after:.2f} s); use runs of a few seconds (make_calibration_env)")
    return fit_body_velocity(np.array(times), np.array(poses))


class HoldAction:
    """An agent that holds one action for the whole episode (an open-loop run)."""

    def __init__(self, action: np.ndarray) -> None:
        self.action = action

    def reset(self, seed: int | None = None) -> None:
        pass

    def act(self, observation: Any, info: dict[str, Any]) -> np.ndarray:
        return self.action


def _to_action(body_command: np.ndarray, robot: Any) -> np.ndarray:
    from mavsoccer.baselines.naive import body_velocity_to_action

    return body_velocity_to_action(body_command, robot.max_speed, robot.max_angular_speed)


@dataclass(frozen=True)
class DriveCalibration:
    """What the calibration runs found, one row per calibration direction.

    ``directions`` (K,) robot-frame directions [rad]; ``speed`` the calibration speed [m/s];
    ``commands`` (K, 3) the corrected body commands (SI) that drive each direction straight at
    ``speed`` without turning; ``measured`` (I, K, 3) the body velocity the camera measured in
    each iteration (iteration 0: the nominal command); ``runs`` the episodes driven."""

    directions: np.ndarray
    speed: float
    commands: np.ndarray
    measured: np.ndarray
    runs: int


def calibrate_drive(env: Any, n_directions: int = 36, speed: float | None = None,
                    iterations: int = 2, seed: int = CALIBRATION_SEED_BASE) -> DriveCalibration:
    """Calibration runs on ``env`` (an ``OmniDrive-v0``, ideally a copy of the one to be played,
    with the same robot): ``n_directions`` evenly spaced robot-frame directions (k 360 / K deg),
    each driven ``iterations`` times, the command corrected after every run; that is
    ``iterations * n_directions`` episodes. ``speed`` defaults to the middle of the env's speed
    range. (A first-order correction through the nominal kinematics cancels a small linear
    error in one step; later runs mostly average the camera's noise.)"""
    if n_directions < 1 or iterations < 1:
        raise ValueError("n_directions and iterations must be >= 1")
    unwrapped = env.unwrapped
    if speed is None:
        low, high = getattr(unwrapped, "speed_range", (0.3, 1.2))
        speed = 0.5 * (low + high)
    directions = np.arange(n_directions) * (TWO_PI / n_directions)
    desired = np.stack([speed * np.cos(directions), speed * np.sin(directions),
                        np.zeros(n_directions)], axis=1)
    commands = desired.copy()
    measured = np.zeros((iterations, n_directions, 3))
    for iteration in range(iterations):
        for k, phi in enumerate(directions):
            run_seed = seed + iteration * n_directions + k
            measured[iteration, k] = drive_and_measure(env, commands[k], float(phi), speed,
                                                       run_seed)
        # Every run drove the command it was given; its error, through the nominal
        # kinematics (the identity on body velocities), corrects that command.
        commands = commands + (desired - measured[iteration])
    return DriveCalibration(directions, float(speed), commands, measured,
                            iterations * n_directions)


CALIBRATION_RUN_S = 3.0  # OmniDrive's default episode: at 0.75 m/s, 2.25 m across the field


def make_calibration_env(env: Any, time_limit_s: float = CALIBRATION_RUN_S) -> Any:
    """A fresh ``OmniDriveEnv`` with the same configuration and robot as ``env`` (wrapped or not),
    for calibration runs of ``time_limit_s`` that leave the played env untouched."""
    from mavsoccer.envs.soccer.drive_env import OmniDriveEnv

    u = env.unwrapped
    config = u.config
    return OmniDriveEnv(
        speed_range=u.speed_range, heading=u.heading, robot_seed=u.robot_seed,
        field=config.field, latency=config.latency, vision=config.vision,
        variation=config.variation, robot=config.robot, physics_hz=config.physics_hz,
        time_limit_s=time_limit_s,
        n_per_team=config.n_per_team,
    )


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


class SOMDriveAgent:
    """``OmniDrive-v0``: the chapter's Kohonen-map slip compensation (Sects. 2.2-2.4).

    At construction the agent calibrates its map on the robot it will drive: ``calibrate_drive``
    on a copy of the env (same configuration, same ``robot_seed``), ``n_directions`` directions
    x ``iterations`` runs of the env's episode length, then ``SlipCompensator.fit`` (an
    ``n_nodes`` map). That needs a fixed robot: with ``robot_seed=None`` (a new robot every
    episode) it raises.

    Each step: travel direction = the commanded world direction, speed = the commanded speed,
    omega = 0, through ``SlipCompensator.body_command`` with the heading from ``heading``
    (``naive.drive_heading``): ``"filtered"`` (default) the camera heading through a low-pass
    (``naive.HeadingFilter``, gain ``heading_filter_gain``) started at the task's start heading;
    ``"camera"`` the raw camera heading, as ``naive_drive`` uses it; ``"start"`` the start
    heading, open loop as the chapter's robots drove (the map's rotation compensation must then
    keep the heading).

    ``calibration`` (a ``calibrate_drive`` result for this robot) skips the calibration runs,
    e.g. to compare maps of several sizes on one calibration.
    """

    def __init__(self, env: Any, n_nodes: int = 32, n_directions: int = 36,
                 iterations: int = 2, calibration_speed: float | None = None,
                 heading: str = "filtered", labels: str = "full",
                 heading_filter_gain: float = 0.1, seed: int = 0,
                 calibration: DriveCalibration | None = None) -> None:
        from mavsoccer.baselines.naive import DRIVE_HEADING_SOURCES, HeadingFilter

        if heading not in DRIVE_HEADING_SOURCES:
            raise ValueError(f"heading must be one of {DRIVE_HEADING_SOURCES}, got {heading!r}")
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
            calibration_env = make_calibration_env(env)
            try:
                calibration = calibrate_drive(
                    calibration_env, n_directions, calibration_speed, iterations,
                    seed=CALIBRATION_SEED_BASE + 1000 * int(seed))
            finally:
                calibration_env.close()
        self.calibration = calibration
        self.compensator = SlipCompensator.fit(self.calibration, robot, n_nodes, labels,
                                               seed=seed)

    def reset(self, seed: int | None = None) -> None:
        self.heading_filter.reset()

    def act(self, observation: Any, info: dict[str, Any]) -> np.ndarray:
        from mavsoccer.baselines.naive import drive_heading

        target = info["target"]
        heading = drive_heading(self.heading_source, info, self.heading_filter)
        body = self.compensator.body_command(float(target["direction"]), float(target["speed"]),
                                             0.0, heading)
        return _to_action(body, self.compensator.robot)
