"""The overhead camera (30 fps, Gaussian pose noise, detection dropouts) and the vision line.

One capture per agent step (the chapter's agent acts once per camera frame, Sect. 3.2). Each
capture measures every robot's pose and the ball's position with Gaussian noise; a robot or the
ball is missed with a fixed probability per frame. A missed object keeps its last reported value
and its *age* (frames since it was last really detected) grows, so the agent can tell fresh
reports from held ones. Velocities are what a vision system can give: the difference of the last
two detections over the time between them (held through dropouts); they carry the camera noise,
and they are never the simulator's truth.

The vision line then delays whole captures by ``vision_frames`` (``latency.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "VISION_PRESETS",
    "Camera",
    "VisionConfig",
    "VisionLine",
    "VisionReport",
    "vision_preset",
]


@dataclass(frozen=True)
class VisionConfig:
    """Camera noise and dropouts (standard deviations per axis, probabilities per frame)."""

    robot_position_sigma_m: float = 0.003  # grSim noise default sigma_x = sigma_y = 3 mm
    robot_heading_sigma_rad: float = math.radians(2.0)  # grSim sigma_theta = 2 deg
    ball_position_sigma_m: float = 0.003  # grSim uses the robots' sigma for the ball
    robot_dropout: float = 0.02  # ER-Force "Realistic": missing_robot_detections 0.02
    ball_dropout: float = 0.05  # ER-Force "Realistic": missing_ball_detections 0.05
    name: str = "custom"

    def __post_init__(self) -> None:
        for key in ("robot_position_sigma_m", "robot_heading_sigma_rad", "ball_position_sigma_m"):
            value = getattr(self, key)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{key} must be finite and >= 0, got {value}")
        for key in ("robot_dropout", "ball_dropout"):
            value = getattr(self, key)
            if not 0.0 <= value < 1.0:
                raise ValueError(f"{key} must lie in [0, 1), got {value}")

    @property
    def noisy(self) -> bool:
        return (
            self.robot_position_sigma_m > 0
            or self.robot_heading_sigma_rad > 0
            or self.ball_position_sigma_m > 0
        )

    @property
    def drops(self) -> bool:
        return self.robot_dropout > 0 or self.ball_dropout > 0


VISION_PRESETS: dict[str, VisionConfig] = {
    # The chapter's 30 fps camera of 2007 gives no noise figures; grSim's noise model (3 mm, 2 deg)
    # with ER-Force's dropout rates (robots 2 %, ball 5 %), robotics-erlangen/framework
    # config/simulator-realism/Realistic.txt.
    "paper": VisionConfig(name="paper"),
    # ER-Force simulator "Realistic" profile: sigma 1.3 mm robots, 1.4 mm ball, 0.01 rad heading;
    # missing detections 2 % robots, 5 % ball (config/simulator-realism/Realistic.txt).
    "ssl-2024": VisionConfig(
        robot_position_sigma_m=0.0013,
        robot_heading_sigma_rad=0.01,
        ball_position_sigma_m=0.0014,
        robot_dropout=0.02,
        ball_dropout=0.05,
        name="ssl-2024",
    ),
    # A perfect camera: the truth of the capture instant (still delayed by the vision line).
    "ideal": VisionConfig(0.0, 0.0, 0.0, 0.0, 0.0, name="ideal"),
}


def vision_preset(name: str | VisionConfig) -> VisionConfig:
    """A preset by name ("paper", "ssl-2024", "ideal"), or a config passed through."""
    if isinstance(name, VisionConfig):
        return name
    if name not in VISION_PRESETS:
        raise ValueError(f"unknown vision preset {name!r}; known: {', '.join(VISION_PRESETS)}")
    return VISION_PRESETS[name]


def wrap_angle(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped into [-pi, pi)."""
    return (angle + np.pi) % (2.0 * np.pi) - np.pi


def wrap_scalar(angle: float) -> float:
    """``wrap_angle`` of one float (Python's % and numpy's remainder round alike)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


_all = np.logical_and.reduce

# Columns of a camera state row: pose, velocity, age. Row i < n is robot i, row n the ball
# (its heading and angular velocity stay 0).
STATE_COLUMNS = 7


class VisionReport:
    """One camera report: views into a state array (valid until that buffer is overwritten;
    copy what you keep).

    ``robots``: (n, 3) x, y, heading; ``robot_velocities``: (n, 3) vx, vy, omega (world frame,
    from detections); ``robot_age``: (n,) frames since each robot was last detected at capture
    time (0: detected in this capture); ``ball``: (2,); ``ball_velocity``: (2,); ``ball_age``:
    (1,); ``frame``: the capture's frame index.
    """

    __slots__ = (
        "_frames",
        "_slot",
        "ball",
        "ball_age",
        "ball_velocity",
        "robot_age",
        "robot_velocities",
        "robots",
        "state",
    )

    def __init__(self, state: np.ndarray, frames: np.ndarray, slot: int) -> None:
        n = state.shape[0] - 1
        self.state = state  # (n + 1, 7): x, y, heading, vx, vy, omega, age; the ball last
        self.robots = state[:n, 0:3]
        self.robot_velocities = state[:n, 3:6]
        self.robot_age = state[:n, 6]
        self.ball = state[n, 0:2]
        self.ball_velocity = state[n, 3:5]
        self.ball_age = state[n, 6:7]
        self._frames, self._slot = frames, slot

    @property
    def frame(self) -> int:
        return int(self._frames[self._slot])


class Camera:
    """Measures the truth once per frame with noise and dropouts; keeps the held values.

    Its state is one (n + 1, 7) array (robots, then the ball): pose, velocity, age. A capture is
    one compiled pass over it (``frame_kernels.camera_frame``), with the random numbers drawn
    here from the env's generator: the noise (n + 1, 3) standard normals, then the dropouts
    (n + 1) uniforms.
    """

    def __init__(self, n_robots: int, config: VisionConfig, frame_hz: float) -> None:
        self.n, self.config, self.frame_dt = int(n_robots), config, 1.0 / float(frame_hz)
        n = self.n
        self._sigma = np.zeros((n + 1, 3))
        self._sigma[:n, 0:2] = config.robot_position_sigma_m
        self._sigma[:n, 2] = config.robot_heading_sigma_rad
        self._sigma[n, 0:2] = config.ball_position_sigma_m
        self._dropout = np.empty(n + 1)
        self._dropout[:n] = config.robot_dropout
        self._dropout[n] = config.ball_dropout
        self.state = np.zeros((n + 1, STATE_COLUMNS))
        self._truth = np.zeros((n + 1, 3))
        self._frames = np.zeros(1, dtype=np.int64)
        self.report = VisionReport(self.state, self._frames, 0)
        # Named views, for tests and readers.
        self.robots, self.robot_velocities = self.report.robots, self.report.robot_velocities
        self.robot_age, self.ball = self.report.robot_age, self.report.ball
        self.ball_velocity, self.ball_age = self.report.ball_velocity, self.report.ball_age
        self._pose = self.state[:, 0:3]
        self._velocity = self.state[:, 3:6]
        self._age = self.state[:, 6]
        # Buffers for the random draws (numpy is slow to allocate).
        self._noise = np.zeros((n + 1, 3))
        self._uniform = np.ones(n + 1)
        # Objects moved by hand (referee placements): their next detection starts a new track
        # (velocity 0) instead of reporting the jump as motion.
        self._restart = np.zeros(n + 1, dtype=bool)
        # Some age is above 0; some restart is pending.
        self._flags = np.zeros(2, dtype=bool)

    def restart_tracks(self, rows: np.ndarray | slice) -> None:
        """Objects ``rows`` (robot indices; ``n`` is the ball) were placed by hand."""
        self._restart[rows] = True
        self._flags[1] = True

    def _fill_truth(self, robot_poses: np.ndarray, ball_xy: np.ndarray) -> np.ndarray:
        truth = self._truth
        truth[: self.n] = robot_poses
        truth[self.n, 0:2] = ball_xy[0:2]
        return truth

    def reset(self, rng: np.random.Generator, robot_poses: np.ndarray, ball_xy: np.ndarray) -> None:
        """The first capture: everything detected (noisy), velocities zero."""
        truth = self._fill_truth(robot_poses, ball_xy)
        if self.config.noisy:
            meas = rng.standard_normal(out=self._noise)
            np.multiply(meas, self._sigma, meas)
            np.add(meas, truth, meas)
            meas[:, 2] = wrap_angle(meas[:, 2])
            truth = meas
        self._pose[:] = truth
        self._velocity.fill(0.0)
        self._age.fill(0.0)
        self._frames[0] = 0
        self._restart.fill(False)
        self._flags.fill(False)

    def capture(
        self, rng: np.random.Generator, robot_poses: np.ndarray, ball_xy: np.ndarray
    ) -> None:
        """Measure the truth (robot poses (n, 3), ball position (>= 2,)) for one new frame
        (``frame_kernels.camera_frame``: noise, velocity from the last detection over the
        frames since it, dropouts, new tracks after placements)."""
        from mavsoccer.envs.soccer.frame_kernels import camera_frame

        truth = self._fill_truth(robot_poses, ball_xy)
        config = self.config
        # Draw in the order the model uses them: the noise, then the dropouts.
        if config.noisy:
            rng.standard_normal(out=self._noise)
        if config.drops:
            rng.random(out=self._uniform)
        camera_frame(self.state, truth, self._noise, self._sigma, config.noisy, self._uniform,
                     self._dropout, config.drops, self._restart, self._flags, self.frame_dt)
        self._frames[0] += 1


class VisionLine:
    """Camera reports delayed by whole frames: ``delayed()`` is the capture ``frames`` ago."""

    def __init__(self, n_robots: int, frames: int) -> None:
        self.n, self.frames = int(n_robots), int(frames)
        size = self.frames + 1
        self._buf = np.zeros((size, self.n + 1, STATE_COLUMNS))
        self._frame = np.zeros(size, dtype=np.int64)
        self._reports = [VisionReport(self._buf[i], self._frame, i) for i in range(size)]
        self.count = 0

    def reset(self, camera: Camera) -> None:
        """Fill the line with the first capture (the world stood still before the episode)."""
        self._buf[:] = camera.state
        self._frame[:] = 0
        self.count = 0

    def push(self, camera: Camera) -> None:
        """Queue the camera's newest capture."""
        self.count += 1
        slot = self.count % (self.frames + 1)
        self._buf[slot] = camera.state
        self._frame[slot] = self.count

    def delayed(self) -> VisionReport:
        """The report that reaches the agent now (views into the line's buffer; valid until
        ``frames`` more pushes). Before ``frames`` captures have passed it is the reset
        capture."""
        return self._reports[(self.count - self.frames) % (self.frames + 1)]
