"""Calibration runs for the Kohonen-map slip compensator (Pruter et al. 2007, Sect. 2.2).

The chapter measured its robots in two stages (Sect. 2.2, Fig. 5): the robot starts at the
centre of a circle of 1 m radius, drives 1 m at a moderate speed with the nominal wheel speeds
(their Eq. 1), and the camera measures its orientation error (stage 1, corrected at the rear
wheel by hand until the orientation "does not change while moving") and then the drift angle
between the commanded direction and where it crosses the circle (stage 2), in twelve directions.
What the robot does at the start is part of what it measures.

Here the stages are automated as a self-supervised inverse model, learnt by iterative
correction: for each calibration direction phi (robot frame) the robot drives open loop at a
constant body command c = (vx, vy, omega) from rest for a run of ``CALIBRATION_RUN_S``; the
camera alone (``info["vision"]``, fresh detections) measures the run; the command is corrected
and driven again. Each run yields both measurements (``CalibrationRun``):

* ``body``: the body velocity once the robot is at speed, a least-squares fit of the camera
  track (``fit_body_velocity``) -- what a static map can cancel of the steady drift;
* ``circle_error``: the chapter's stage-2 drift, the angle from the commanded direction to the
  chord from the start to the point where the track crosses the circle of
  ``drive_env.CIRCLE_RADIUS_M`` (half the run if that is shorter), the start included;
* ``steady_error``: the angle from the commanded direction to the direction the robot travels
  in once at speed, in the world frame (a least-squares line through the same camera track).

``measure`` picks how the command is corrected:

* ``"circle"`` (the chapter's measurement; ``calibrate_drive``'s default): the rotation rate at
  speed is cancelled, omega <- omega - body_omega (stage 1: the orientation must not change
  while moving; the heading jump of a slipping start is a one-off offset, which a rotation rate
  could undo only by turning the robot after the 1 m point), then the translation is turned by
  the circle error and by what the changed rotation will turn the chord
  (``CalibrationRun.lever_s``), and scaled to the speed measured at speed (ours: the chapter's
  stages leave the speed alone). The command then aims through the start's repeatable
  transient, which is what a robot driving open loop (the chapter's robots, ``heading="start"``
  in the agent) needs.
* ``"steady"`` (the ``som`` agent's default): as ``"circle"``, with the steady travel
  direction aimed instead of the chord. The chord also holds the start's sideways slip, so a
  command that aims it leaves the rest of the run off by about that slip over the circle's
  radius; the steady direction holds the start's heading jump (which the open-loop robot
  keeps) but not the slip. Measured on the development robots 101-106 (``mavsoccer reproduce
  som-drift``'s directions and speed, three runs per direction, the map's neighbourhood held
  as it was then, ``som.KohonenMap1D``): mean ``drift_deg`` 2.41 -> 0.61 deg (4.0x) against
  the circle's 0.67 deg (3.6x), the 1 m circle 0.46 deg with either; per frame, the circle
  leaves 0.58 deg after the first half second and the steady aim 0.51 deg, and they leave 2.3
  and 2.4 deg in the first quarter second, the start's slip, which no constant command can
  cancel.
* ``"body"``: c <- c + (b_desired - b) with b the steady body velocity, b_desired =
  (v cos phi, v sin phi, 0): the steady drift only, measured in the robot frame; it suits an
  agent that rotates its command by a camera heading (which sees the start's heading jump).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "CALIBRATION_RUN_S",
    "CALIBRATION_SEED_BASE",
    "MEASURES",
    "CalibrationRun",
    "DriveCalibration",
    "HoldAction",
    "calibrate_drive",
    "calibrate_speeds",
    "drive_and_measure",
    "fit_body_velocity",
    "make_calibration_env",
]

TWO_PI = 2.0 * np.pi
MEASURES = ("circle", "steady", "body")
CALIBRATION_SEED_BASE = 3_000_000  # episode seeds of calibration runs: outside the protocol's
# training (seed * 1000 + i), validation (500_000 + ...) and held-out (1_000_000 + ...) ranges.
CALIBRATION_RUN_S = 3.0  # OmniDrive's default episode: at 0.75 m/s, 2.25 m across the field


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


@dataclass(frozen=True)
class CalibrationRun:
    """What the camera saw in one open-loop run from rest.

    ``body`` (3,): the body velocity (vx, vy, omega) once at speed (``fit_body_velocity``);
    ``circle_error``: signed angle (rad, counter-clockwise positive) from the commanded
    direction to the chord from the start to the circle crossing; ``circle_radius_m`` the
    circle's radius; ``lever_s``: how far (rad per rad/s) a change of the command's rotation
    rate turns that chord -- the distance-weighted mean time of the path inside the circle
    after the command arrived (a heading error growing from then on turns each piece of the
    path by its heading); ``steady_error``: signed angle from the commanded direction to the
    world-frame direction of travel once at speed, and ``steady_lever_s`` how far a change of
    the rotation rate turns it (the mean time after the command arrived of the captures it
    is fitted to); NaN where a run did not measure them."""

    body: np.ndarray
    circle_error: float
    circle_radius_m: float
    lever_s: float
    steady_error: float = math.nan
    steady_lever_s: float = math.nan

    def aimed(self, measure: str) -> tuple[float, float]:
        """(error, lever) of what ``measure`` aims: the chord ("circle") or the steady travel
        direction ("steady")."""
        if measure == "steady":
            return self.steady_error, self.steady_lever_s
        return self.circle_error, self.lever_s


def _circle_measurement(times: np.ndarray, poses: np.ndarray, commanded: float,
                        radius: float, command_delay_s: float) -> tuple[float, float]:
    """(circle error, lever) of one camera track; see ``CalibrationRun``."""
    xy = poses[:, :2]
    # The robot cannot move before the first command arrives: those captures give the start.
    at_rest = times <= command_delay_s
    start = xy[at_rest].mean(axis=0) if at_rest.any() else xy[0]
    r = np.hypot(xy[:, 0] - start[0], xy[:, 1] - start[1])
    outside = np.flatnonzero(r >= radius)
    if outside.size == 0 or outside[0] == 0:
        raise ValueError(f"calibration run never crossed its {radius:.2f} m circle "
                         f"(reached {r.max():.2f} m)")
    k = int(outside[0])
    w = (radius - r[k - 1]) / (r[k] - r[k - 1])
    crossing = xy[k - 1] + w * (xy[k] - xy[k - 1])
    crossed_at = times[k - 1] + w * (times[k] - times[k - 1])
    chord = crossing - start
    error = math.remainder(math.atan2(chord[1], chord[0]) - commanded, 2.0 * math.pi)
    path = np.vstack([xy[:k], crossing])
    when = np.append(times[:k], crossed_at)
    pieces = np.hypot(*np.diff(path, axis=0).T)
    mid = 0.5 * (when[1:] + when[:-1])
    lever = float((pieces * np.maximum(mid - command_delay_s, 0.0)).sum() / pieces.sum())
    return error, lever


def _steady_measurement(times: np.ndarray, poses: np.ndarray, commanded: float,
                        command_delay_s: float) -> tuple[float, float]:
    """(steady error, lever) of the captures of a robot at speed; see ``CalibrationRun``: the
    direction of the least-squares velocity of x(t) and y(t)."""
    t = times - times.mean()
    vx = float(t @ (poses[:, 0] - poses[:, 0].mean()))
    vy = float(t @ (poses[:, 1] - poses[:, 1].mean()))
    error = math.remainder(math.atan2(vy, vx) - commanded, 2.0 * math.pi)
    return error, float(np.mean(times - command_delay_s))


def drive_and_measure(env: Any, body_command: np.ndarray, direction_body: float, speed: float,
                      seed: int) -> CalibrationRun:
    """One open-loop calibration run in ``OmniDrive-v0``: reset with the direction and speed (so
    the run is placed on the field), hold the robot-frame ``body_command`` (SI) for the whole
    episode, and measure it from the fresh camera detections (``CalibrationRun``). Reads
    ``info["vision"]`` and ``info["target"]`` (the start heading the robot was placed at)."""
    from mavsoccer.baselines.rollout import play_episode
    from mavsoccer.envs.soccer.drive_env import CIRCLE_RADIUS_M

    unwrapped = env.unwrapped
    robot = unwrapped.config.robot
    latency = unwrapped.config.latency
    heading = float(getattr(unwrapped, "heading", 0.0))
    options = {"direction": heading + direction_body, "speed": speed, "heading": heading}
    times: list[float] = []
    poses: list[np.ndarray] = []

    def collect(info: dict[str, Any]) -> None:
        vision = info["vision"]
        fresh = vision["age_frames"] <= latency.vision_frames
        if fresh and (not times or vision["capture_time_s"] > times[-1]):
            times.append(float(vision["capture_time_s"]))
            poses.append(np.array(vision["pose"], dtype=float))

    episode = play_episode(env, HoldAction(_to_action(body_command, robot)), seed,
                           options=options, on_step=lambda t, observation, info: collect(info))
    collect(episode.final_info)
    t, p = np.array(times), np.array(poses)
    after = _steady_after_s(env, speed)
    steady = t >= after
    if steady.sum() < 10:
        raise ValueError(
            f"calibration run too short: {int(steady.sum())} camera captures after the robot "
            f"reached speed ({after:.2f} s); use runs of a few seconds (make_calibration_env)")
    radius = min(CIRCLE_RADIUS_M, 0.5 * speed * unwrapped.max_steps * unwrapped.frame_dt)
    commanded = heading + direction_body
    error, lever = _circle_measurement(t, p, commanded, radius, latency.command_delay_s)
    steady_error, steady_lever = _steady_measurement(t[steady], p[steady], commanded,
                                                     latency.command_delay_s)
    return CalibrationRun(fit_body_velocity(t[steady], p[steady]), error, radius, lever,
                          steady_error, steady_lever)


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
    """What the calibration runs at one speed found, one row per calibration direction.

    ``directions`` (K,) robot-frame directions [rad]; ``speed`` the calibration speed [m/s];
    ``commands`` (K, 3) the corrected body commands (SI) for each direction; ``measured``
    (I, K, 3) the steady body velocity the camera measured in each iteration (iteration 0: the
    nominal command); ``runs`` the episodes driven; ``measure`` the correction used
    (``MEASURES``); ``circle_errors`` and ``steady_errors`` (I, K) the signed circle and steady
    errors of each run (rad; ``CalibrationRun``)."""

    directions: np.ndarray
    speed: float
    commands: np.ndarray
    measured: np.ndarray
    runs: int
    measure: str = "body"
    circle_errors: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    steady_errors: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))


def _corrected(command: np.ndarray, run: CalibrationRun, desired: np.ndarray, measure: str,
               sensitivity: float = 1.0, omega_gain: float = 1.0
               ) -> tuple[np.ndarray, float, float]:
    """The next command for one direction after ``run`` (see the module docstring), the turn of
    its translation (rad) and how far its rotation change should turn what it aims (rad; both
    0 for ``"body"``). ``sensitivity``: radians the aimed chord or steady direction turns per
    radian the command turns (``calibrate_drive`` estimates it per direction);
    ``omega_gain``: the share of the measured rotation rate that is cancelled."""
    if measure == "body":
        # The nominal kinematics are the identity on body velocities: the error corrects it.
        return command + (desired - run.body), 0.0, 0.0
    d_omega = -omega_gain * float(run.body[2])
    error, lever = run.aimed(measure)
    turn = -(error + d_omega * lever) / sensitivity
    scale = math.hypot(desired[0], desired[1]) / max(math.hypot(run.body[0], run.body[1]), 1e-6)
    c, s = math.cos(turn), math.sin(turn)
    vx, vy = float(command[0]), float(command[1])
    corrected = np.array([scale * (c * vx - s * vy), scale * (s * vx + c * vy),
                          float(command[2]) + d_omega])
    return corrected, turn, d_omega * lever


# A secant estimate of the chord's sensitivity from one correction: trusted only when that
# correction was well above the camera's noise on the difference of two circle errors (about
# 0.3 deg), and held to a plausible range.
SECANT_MIN_STEP_RAD = math.radians(2.0)
SENSITIVITY_RANGE = (0.5, 3.0)


def calibrate_drive(env: Any, n_directions: int = 36, speed: float | None = None,
                    iterations: int = 3, seed: int = CALIBRATION_SEED_BASE,
                    measure: str = "circle") -> DriveCalibration:
    """Calibration runs on ``env`` (an ``OmniDrive-v0``, ideally a copy of the one to be played,
    with the same robot): ``n_directions`` evenly spaced robot-frame directions (k 360 / K deg),
    each driven ``iterations`` times, the command corrected by ``measure`` after every run; that
    is ``iterations * n_directions`` episodes. ``speed`` defaults to the middle of the env's
    speed range. The circle correction assumes at first that the chord turns as the command
    does; after a correction of at least ``SECANT_MIN_STEP_RAD`` it uses the measured ratio
    (a secant step, per direction): on robot 21 the chord turned 1.4-1.8 times as far as the
    command, so fixed steps overshot and alternated in sign (2.8, -2.3, 1.0, -0.6 deg). The
    steady correction uses the same secant on its own error."""
    if n_directions < 1 or iterations < 1:
        raise ValueError("n_directions and iterations must be >= 1")
    if measure not in MEASURES:
        raise ValueError(f"measure must be one of {MEASURES}, got {measure!r}")
    unwrapped = env.unwrapped
    if speed is None:
        low, high = getattr(unwrapped, "speed_range", (0.3, 1.2))
        speed = 0.5 * (low + high)
    directions = np.arange(n_directions) * (TWO_PI / n_directions)
    desired = np.stack([speed * np.cos(directions), speed * np.sin(directions),
                        np.zeros(n_directions)], axis=1)
    commands = desired.copy()
    measured = np.zeros((iterations, n_directions, 3))
    circle_errors = np.zeros((iterations, n_directions))
    steady_errors = np.zeros((iterations, n_directions))
    aimed = circle_errors if measure != "steady" else steady_errors
    sensitivity = np.ones(n_directions)
    turns, rotation_turns = np.zeros(n_directions), np.zeros(n_directions)
    for iteration in range(iterations):
        for k, phi in enumerate(directions):
            run_seed = seed + iteration * n_directions + k
            run = drive_and_measure(env, commands[k], float(phi), speed, run_seed)
            measured[iteration, k] = run.body
            circle_errors[iteration, k] = run.circle_error
            steady_errors[iteration, k] = run.steady_error
            if iteration > 0 and abs(turns[k]) >= SECANT_MIN_STEP_RAD:
                # The start's transient changes with the direction too (the drift curve has a
                # slope over phi), so the chord may turn more or less than the command did.
                actual = aimed[iteration, k] - aimed[iteration - 1, k] - rotation_turns[k]
                sensitivity[k] = float(np.clip(actual / turns[k], *SENSITIVITY_RANGE))
            # Gains 1, 1, 1/2, 1/3, ... on the rotation rate: two full steps (the first leaves
            # a systematic part), then the mean of the per-run estimates, each with the camera
            # fit's noise (about 0.4 deg/s, which an open-loop robot integrates over its run).
            commands[k], turns[k], rotation_turns[k] = _corrected(
                commands[k], run, desired[k], measure, sensitivity[k],
                1.0 / max(iteration, 1))
    return DriveCalibration(directions, float(speed), commands, measured,
                            iterations * n_directions, measure, circle_errors, steady_errors)


def calibrate_speeds(env: Any, speeds: Sequence[float], n_directions: int = 36,
                     iterations: int = 3, seed: int = CALIBRATION_SEED_BASE,
                     measure: str = "circle") -> tuple[DriveCalibration, ...]:
    """``calibrate_drive`` at each of ``speeds`` (increasing), with disjoint episode seeds: the
    chapter's drift differs with the speed (Fig. 6, four speeds), so the compensator keeps one
    map per speed (``som.SpeedScheduledCompensator``)."""
    speeds = [float(s) for s in speeds]
    if not speeds or any(b <= a for a, b in zip(speeds, speeds[1:], strict=False)):
        raise ValueError(f"speeds must be a non-empty increasing sequence, got {speeds}")
    block = iterations * n_directions
    return tuple(calibrate_drive(env, n_directions, s, iterations, seed + i * block, measure)
                 for i, s in enumerate(speeds))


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
