"""Delay lines: the camera-to-wheel latency split into a vision line and a command line.

Prüter et al. (2007, Sect. 3.2, Fig. 14) measured 7 control cycles = 234 ms at 30 camera
frames/s from camera to wheel, robot response included, with DECT radio jitter of up to 8 ms
(p. 211). We split that latency in two transport delays and let the simulated robot add its own
response (motor speed loop, inertia, traction), as the real one did:

- the **vision line** delays camera reports by whole frames (observations arrive late): the agent
  acting at frame ``k`` sees the capture of frame ``k - vision_frames``;
- the **command line** delays actions by ``command_delay_s`` plus a radio jitter drawn uniformly
  in ``[0, jitter_s]`` for every robot and command. It works at physics-substep resolution: a
  command takes effect at the first substep at or after its arrival time, so jitter moves *when
  within a frame* a command starts to act. The link keeps its order (a command never overtakes
  the one sent before it), as a DECT link does.

Both lines are ring buffers over all robots at once; nothing is allocated per step but small
arrays. The game sends a frame's commands and reads what acts at each substep in one compiled
pass (``CommandLine.send``, ``frame_kernels.command_frame``); ``push`` and ``schedule`` are the
same model as numpy steps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

__all__ = [
    "LATENCY_PROFILES",
    "CommandLine",
    "LatencyConfig",
    "latency_profile",
]

_EPS = 1e-9
_add_reduce = np.add.reduce


@dataclass(frozen=True)
class LatencyConfig:
    """Transport delays between camera and wheel (the robot's own response comes on top).

    ``vision_frames``: whole camera frames between exposure and the observation.
    ``command_delay_s``: action to wheel set-point (processing + radio), seconds.
    ``jitter_s``: extra radio delay, uniform in ``[0, jitter_s]`` per robot and command.
    """

    vision_frames: int = 4
    command_delay_s: float = 0.08
    jitter_s: float = 0.008
    name: str = "custom"

    def __post_init__(self) -> None:
        if int(self.vision_frames) != self.vision_frames or self.vision_frames < 0:
            raise ValueError(f"vision_frames must be a whole number >= 0, got {self.vision_frames}")
        if not (math.isfinite(self.command_delay_s) and self.command_delay_s >= 0.0):
            raise ValueError(f"command_delay_s must be finite and >= 0, got {self.command_delay_s}")
        if not (math.isfinite(self.jitter_s) and self.jitter_s >= 0.0):
            raise ValueError(f"jitter_s must be finite and >= 0, got {self.jitter_s}")

    def command_substeps(self, physics_dt: float) -> tuple[int, int]:
        """(fewest, most) whole substeps a command waits before it acts."""
        low = math.ceil(self.command_delay_s / physics_dt - _EPS)
        high = math.ceil((self.command_delay_s + self.jitter_s) / physics_dt - _EPS)
        return low, high

    def command_frames(self, physics_dt: float, substeps_per_frame: int) -> int:
        """The most frames a command can stay in flight (0: it acts within its own frame)."""
        return math.ceil(self.command_substeps(physics_dt)[1] / substeps_per_frame - _EPS)

    def transport_s(self, frame_hz: float) -> float:
        """Nominal transport delay (vision + command, mean jitter), seconds."""
        return self.vision_frames / frame_hz + self.command_delay_s + 0.5 * self.jitter_s

    def mean_command_substeps(self, physics_dt: float) -> float:
        """Mean number of whole substeps a command waits (arrival rounded up to a substep),
        over the uniform jitter."""
        delay = self.command_delay_s / physics_dt - _EPS
        if self.jitter_s == 0.0:
            return float(math.ceil(delay))
        jitter = np.linspace(0.0, self.jitter_s / physics_dt, 2001)
        return float(np.ceil(delay + jitter).mean())

    def transport_frames(self, physics_dt: float, substeps_per_frame: int) -> float:
        """Mean transport delay in frames as the simulation applies it: the vision frames plus
        the mean command wait rounded up to substeps (the robot's response comes on top)."""
        return self.vision_frames + self.mean_command_substeps(physics_dt) / substeps_per_frame

    def history_frames(self, physics_dt: float, substeps_per_frame: int) -> int:
        """How many past actions matter for predicting the present from the delayed camera:
        those still in flight plus those issued since the observed frame was captured."""
        return int(self.vision_frames) + self.command_frames(physics_dt, substeps_per_frame)


# The identified camera-to-wheel delay is the two transport delays plus the robot's own response
# (motor speed loop, inertia, traction). ``soccer-latency`` identifies our default robot's
# response as 0.3 to 0.4 frames (both lines and the camera ideal), so the "paper" transport delays
# add up to the rest of the chapter's 7 frames: 4 frames on the vision line (grabbing, YUV411
# compression, serial transfer, image processing, Sect. 3.1) and 80 ms plus DECT jitter on the
# command line (strategy and radio). A command then waits 10 or 11 substeps at 120 Hz (2.65
# frames on average), so the total is about 7.0 frames: the identified peak is 7.
# (If the robot model changes, ``test_paper_profile_identifies_seven_frames`` says so.)
LATENCY_PROFILES: dict[str, LatencyConfig] = {
    # Pruter et al. 2007, Sect. 3.2 and p. 211: 7 frames = 234 ms camera to wheel, robot
    # response included; DECT jitter up to 8 ms.
    "paper": LatencyConfig(vision_frames=4, command_delay_s=0.08, jitter_s=0.008, name="paper"),
    # ER-Force simulator "Realistic" profile (robotics-erlangen/framework
    # config/simulator-realism/Realistic.txt): 35 ms vision delay (one 30 fps frame here) + 10 ms
    # processing + 3 ms command delay; radio under 4.5 ms for six robots (RoboCIn, arXiv
    # 2106.14617). About 45 ms of transport in all.
    "ssl-2024": LatencyConfig(
        vision_frames=1, command_delay_s=0.013, jitter_s=0.0045, name="ssl-2024"
    ),
    # No transport delay at all: the camera frame of this step, commands act at once.
    "ideal": LatencyConfig(vision_frames=0, command_delay_s=0.0, jitter_s=0.0, name="ideal"),
}


def latency_profile(name: str | LatencyConfig) -> LatencyConfig:
    """A profile by name ("paper", "ssl-2024", "ideal"), or a config passed through."""
    if isinstance(name, LatencyConfig):
        return name
    if name not in LATENCY_PROFILES:
        raise ValueError(f"unknown latency profile {name!r}; known: {', '.join(LATENCY_PROFILES)}")
    return LATENCY_PROFILES[name]


def with_extra_frames(config: LatencyConfig, frames: int) -> LatencyConfig:
    """``config`` with ``frames`` more frames on the vision line (experiments and tests)."""
    return replace(
        config, vision_frames=config.vision_frames + frames, name=f"{config.name}+{frames}"
    )


class CommandLine:
    """Commands in flight for ``n`` robots, at physics-substep resolution.

    ``push(commands, rng)`` is called once per frame (frame ``k``: substeps ``kS .. kS+S-1``);
    ``schedule()`` then gives the command acting at each of those ``S`` substeps for every robot,
    and ``end_frame()`` moves on. Before any command arrives a robot holds the zero command
    (standing still).

    The ring holds the last ``capacity`` commands, one slot per frame (slot = issue % capacity);
    arrival substeps grow with the issue index for every robot, so the commands that have
    arrived by a substep are always the oldest ones in the ring, and the acting one is the
    newest of those.
    """

    def __init__(
        self,
        n: int,
        width: int,
        config: LatencyConfig,
        physics_dt: float,
        substeps_per_frame: int,
        min_capacity: int = 0,
    ) -> None:
        self.n, self.width, self.config = int(n), int(width), config
        self.physics_dt, self.substeps = float(physics_dt), int(substeps_per_frame)
        self._delay_sub = config.command_delay_s / self.physics_dt - _EPS
        self._jitter_sub = config.jitter_s / self.physics_dt
        self.max_frames_in_flight = config.command_frames(self.physics_dt, self.substeps)
        # At most this many commands wait at the start of a frame: the one sent at frame j acts
        # at substep <= j S + high, so it still waits at (k + 1) S, after frame k, only if
        # j > k + 1 - high / S; that holds for ceil(high / S) - 1 frames j <= k.
        high = config.command_substeps(self.physics_dt)[1]
        self.max_in_flight = max(-(-high // self.substeps) - 1, 0)
        # The newest command that already acts is at most max_frames_in_flight + 1 frames old.
        # ``min_capacity`` keeps a longer history of sent commands for the observations.
        self.capacity = max(self.max_frames_in_flight + 2, int(min_capacity))
        cap = self.capacity
        self._buf = np.zeros((cap, self.n, self.width))
        # Arrival substep of each slot's command, per robot (floats holding whole numbers).
        self._eff = np.zeros((cap, self.n))
        self._issue = np.zeros(cap, dtype=np.int64)
        self._offsets = np.arange(self.substeps, dtype=np.float64)
        self._robots = np.arange(self.n)
        # Slots oldest first, for every value of frame % capacity.
        self._oldest_first = (np.arange(cap)[:, None] + np.arange(cap)[None, :]) % cap
        self._fixed_delay = math.ceil(self._delay_sub) if self._jitter_sub == 0.0 else None
        # Buffers and constants for the per-frame arithmetic (numpy is slow to convert Python
        # scalars and to allocate; the values are the same).
        self._jitters = np.full(self.n, self._jitter_sub)
        self._delays = np.full(self.n, self._delay_sub)
        self._uniform = np.zeros(self.n)
        self._substeps = np.empty(self.substeps)
        self._eff_by_slot = self._eff[:, None, :]  # (cap, 1, n)
        self._substep_column = self._substeps[None, :, None]  # (1, S, 1)
        self._arrived_mask = np.empty((cap, self.substeps, self.n), dtype=bool)
        self._arrived = np.empty((self.substeps, self.n), dtype=np.intp)
        self.frame = 0
        self.reset()

    def reset(self) -> None:
        """Empty the line: every robot holds the zero command from the start."""
        self._buf.fill(0.0)
        # Empty slots are old zero commands that already act (issue indices -capacity .. -1).
        self._issue[:] = np.arange(self.capacity) - self.capacity
        self._eff.fill(-1.0)
        self.frame = 0

    def push(self, commands: np.ndarray, rng: np.random.Generator | None) -> None:
        """Send this frame's commands, shape (n, width); draws one jitter per robot."""
        k = self.frame
        cap = self.capacity
        slot = k % cap
        base = k * self.substeps
        eff = self._eff[slot]
        if self._fixed_delay is not None:
            eff.fill(base + self._fixed_delay)
        else:
            if rng is None:
                np.ceil(self._delay_sub + 0.5 * self._jitter_sub, out=eff)
            else:
                delay = np.multiply(rng.random(out=self._uniform), self._jitters, self._uniform)
                np.add(delay, self._delays, delay)
                np.ceil(delay, eff)
            eff += base
            # The link keeps its order: never before the command sent one frame earlier.
            np.maximum(eff, self._eff[(k - 1) % cap], out=eff)
        self._buf[slot] = commands
        self._issue[slot] = k

    def send(
        self, commands: np.ndarray, rng: np.random.Generator | None, wheel_max: float | None,
        row_map: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
        """``push(commands, rng)`` then ``schedule()``, compiled (``frame_kernels.
        command_frame``), for rows laid out as ``game.py``'s: returns the acting wheel
        set-points (S, n, 3) (clipped to +-``wheel_max`` unless it is None), kick speeds (S, n)
        and dribblers (S, n) (new arrays), and whether any kick or dribble value is above 0.
        With ``row_map``, ``commands`` are the game's normalised actions (n, 5) and the rows
        sent are ``frame_kernels.action_rows(commands, row_map)``, made in the same call."""
        from mavsoccer.envs.soccer.frame_kernels import (
            JITTER_DRAWN,
            JITTER_FIXED,
            JITTER_MEAN,
            action_frame,
            command_frame,
        )

        if self._fixed_delay is not None:
            mode, fixed = JITTER_FIXED, self._fixed_delay
        else:
            mode, fixed = (JITTER_MEAN if rng is None else JITTER_DRAWN), 0
            if rng is not None:
                rng.random(out=self._uniform)
        s, n = self.substeps, self.n
        setpoints = np.empty((s, n, 3))
        kick = np.empty((s, n))
        dribble = np.empty((s, n), dtype=bool)
        clip, top = wheel_max is not None, 0.0 if wheel_max is None else wheel_max
        shape = (n, self.width) if row_map is None else (n, row_map.shape[0])
        if commands.shape != shape or (row_map is not None and row_map.shape[1] != self.width):
            raise ValueError(f"commands must have shape {shape} and a row map {self.width} wide;"
                             f" got {commands.shape}")
        if row_map is None:
            requested = command_frame(
                self._buf, self._eff, self._issue, commands, self.frame, s, mode, fixed,
                self._uniform, self._delay_sub, self._jitter_sub, clip, top, setpoints, kick,
                dribble)
        else:
            requested = action_frame(
                self._buf, self._eff, self._issue, commands, row_map, self.frame, s, mode,
                fixed, self._uniform, self._delay_sub, self._jitter_sub, clip, top, setpoints,
                kick, dribble)
        return setpoints, kick, dribble, requested

    def schedule(self) -> np.ndarray:
        """(S, n, width): the command acting at each substep of the current frame."""
        k, cap = self.frame, self.capacity
        np.add(self._offsets, k * self.substeps, self._substeps)  # the frame's substeps (S,)
        # (cap, S, n): slot's command has arrived by the substep; counted over the slots.
        np.less_equal(self._eff_by_slot, self._substep_column, self._arrived_mask)
        arrived = _add_reduce(self._arrived_mask, 0, np.intp, self._arrived)  # (S, n)
        # The ring holds issues k - cap + 1 .. k; the newest arrived one is k - cap + arrived.
        np.add(arrived, k - cap, arrived)
        np.remainder(arrived, cap, arrived)
        return self._buf[arrived, self._robots]

    @property
    def ring(self) -> np.ndarray:
        """(capacity, n, width): the sent commands, slot = issue % capacity, the ring's oldest
        slot frame % capacity (the line's own buffer: read it, do not change it)."""
        return self._buf

    def end_frame(self) -> None:
        """Advance to the next frame (call after the frame's substeps have run)."""
        self.frame += 1

    def history(self, frames: int) -> np.ndarray:
        """(frames, n, width): the last ``frames`` commands sent, oldest first (zeros before the
        first)."""
        if frames == 0:
            return self._buf[:0]
        if frames > self.capacity:
            raise ValueError(f"history of {frames} frames exceeds the line's {self.capacity}")
        # Slots of frames before the first are the zero commands ``reset`` left there.
        order = self._oldest_first[self.frame % self.capacity]
        return self._buf[order[self.capacity - frames :]]

    def waiting(
        self, rows: int, robot: int | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The commands sent but not acting at the start of the current frame, per robot,
        oldest first, in ``rows`` fixed rows (at least ``max_in_flight``; fixed shapes batch).

        Returns ``(commands (n, rows, width), wait_s (n, rows), count (n,))``, new arrays; the
        rows from ``count[i]`` on are empty: zero commands that never act (``wait_s`` inf).
        With ``robot``, only that robot's (a leading axis of 1 instead of n).
        """
        if not self.max_in_flight <= rows <= self.capacity:
            raise ValueError(
                f"rows must lie in {self.max_in_flight}..{self.capacity}, got {rows}"
            )
        start = self.frame * self.substeps
        cap = self.capacity
        # The ``rows`` newest slots, oldest first. Arrivals grow with the issue index (the link
        # keeps its order), so the waiting commands are the newest ones: a robot's last
        # ``count`` of these rows.
        newest = self._oldest_first[self.frame % cap][cap - rows :]
        # Only the robots asked for are gathered (a single-robot task asks for one of n).
        robots = slice(None) if robot is None else slice(robot, robot + 1)
        eff = self._eff[newest, robots]  # (rows, n)
        count = _add_reduce(eff > start, 0, np.intp)
        commands = self._buf[newest, robots].transpose(1, 0, 2)  # (n, rows, width), a new array
        wait = (eff.T - start) * self.physics_dt
        if rows == 0 or count.min() == rows:  # every row in use: the usual case
            return commands, wait, count
        for robot in np.flatnonzero(count < rows).tolist():  # early frames, other configs
            k = int(count[robot])
            commands[robot, :k] = commands[robot, rows - k :].copy()
            wait[robot, :k] = wait[robot, rows - k :].copy()
            commands[robot, k:] = 0.0
            wait[robot, k:] = np.inf
        return commands, wait, count

    def waiting_parts(
        self, rows: int, robot: int | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``waiting(rows, robot)`` for rows laid out as ``game.py``'s, compiled
        (``frame_kernels.waiting_frame``) and split into new arrays: body velocities
        (n, rows, 3), kick speeds (n, rows), dribblers (n, rows, bool), ``wait_s`` (n, rows) and
        ``count`` (n,) (a leading axis of 1 instead of n with ``robot``)."""
        from mavsoccer.envs.soccer.frame_kernels import waiting_frame

        if not self.max_in_flight <= rows <= self.capacity:
            raise ValueError(
                f"rows must lie in {self.max_in_flight}..{self.capacity}, got {rows}"
            )
        first, m = (0, self.n) if robot is None else (int(robot), 1)
        body = np.empty((m, rows, 3))
        kick = np.empty((m, rows))
        dribble = np.empty((m, rows), dtype=bool)
        wait = np.empty((m, rows))
        count = np.empty(m, dtype=np.intp)
        waiting_frame(self._buf, self._eff, self.frame, self.substeps, self.physics_dt, first,
                      body, kick, dribble, wait, count)
        return body, kick, dribble, wait, count

    def in_flight(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Commands sent but not yet acting at the start of the current frame.

        Returns ``(commands (L, n, width), wait_s (L, n), mask (L, n))`` in sending order, oldest
        first; ``mask`` marks the entries really in flight, ``wait_s`` the time until each acts.
        """
        start = self.frame * self.substeps
        order = self._oldest_first[self.frame % self.capacity]
        eff = self._eff[order]
        mask = eff > start
        wait = (eff - start) * self.physics_dt
        wait[~mask] = 0.0
        return self._buf[order], wait, mask
