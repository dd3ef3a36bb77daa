"""The soccer world: a pybullet ``p.DIRECT`` world of walls, goals, omni robots and a ball, with
the compiled drive model (traction.py: firmware ramp, motor speed loops, rollers, wheel slip),
the kicker and the dribbler (kicker.py).

Model: no gravity and no floor body; every body moves in the plane. Each substep the drive model
turns each robot's velocity and wheel set-points into a new body velocity (velocity-level
traction impulses bounded by mu N dt) and into the world frame; kicker and dribbler act on the
ball (and back on the robot); the ball's rolling resistance is applied; every robot's velocity
is written to pybullet, and pybullet steps the contacts. A robot that no contact pushed moved
exactly x + v dt and turned omega dt (pybullet integrates the same way; ``advance_poses``), and
so does a ball that nothing can reach within the step, so only the robots and the ball that a
contact could reach (``traction.near_bodies``: closer to another
body or a wall than a margin plus both bodies' travel) are read back. A substep in which no two
bodies can touch (``traction.bodies_apart``: every gap wider than a margin plus both bodies'
travel, or both at rest; nobody kicking or dribbling; no body near another or a wall in
pybullet's last step) skips pybullet altogether: the world moves every body itself, and writes
the moved ones back to pybullet before its next step, contact query or placement
(``_sync_bullet``); ``skip_free_steps = False`` steps pybullet every substep. Runs of such
substeps go compiled (``traction.free_substeps``). A robot's velocity after a collision is what
the next drive step starts from, so collisions, pushing and the wheels' grip interact.

API: ``reset``, ``step_substep`` / ``step_substeps`` / ``step_frame`` (checked commands),
``run_substeps`` / ``run_frame`` (unchecked, for the game loop), truth, placements and contact
queries (world_truth.py), ``close``. A reset rebuilds the world from scratch
(``resetSimulation``: the only reset after which pybullet's contact caches cannot depend on past
episodes, so that the same arguments give the same trajectory). Pickling and ``copy.deepcopy``
give an independent world that continues the same trajectory bit for bit (world_replay.py).

Behaviour worth knowing:

* Robots take time to reach a wheel command: the firmware ramps the command vector at
  ``RobotConfig.max_acceleration``, then PI speed loops with a torque limit follow it; a
  full-power start slips (and the encoders over-read it).
* Wheel set-points beyond +-``RobotConfig.max_wheel_speed`` and kick speeds outside
  [0, ``kick_max_speed``] are clipped; a wrong shape or a non-finite value raises ValueError.
* A kick fires only with the ball in the kicker zone in front of the robot and the kicker
  charged; the ball leaves at (robot surface velocity + kick speed along the heading), capped at
  6.5 m/s, and the robot recoils.
* ``recorder``: set it to a list and every substep appends the velocities written to pybullet
  (robots' vx, vy, omega lists and the ball's (vx, vy, vz) or None; for the benchmark's
  floor).
"""

from __future__ import annotations

import numpy as np
import pybullet as p

from mavsoccer.envs.soccer.bodies import (
    BallConfig,
    build_ball,
    build_robots,
    build_walls,
    configure_engine,
    token_visual,
)
from mavsoccer.envs.soccer.clock import FRAME_HZ, PHYSICS_HZ
from mavsoccer.envs.soccer.drive import (
    RobotConfig,
    RobotVariation,
    VariationConfig,
    draw_variation,
)
from mavsoccer.envs.soccer.field import FieldGeometry, line_up_poses, wall_boxes
from mavsoccer.envs.soccer.kicker import BallHandling
from mavsoccer.envs.soccer.traction import (
    TractionModel,
    advance_poses,
    bodies_apart,
    free_substeps,
    near_bodies,
    set_robot_state,
)
from mavsoccer.envs.soccer.world_commands import (
    bounds,
    check_commands,
    requests,
    step_requests,
)
from mavsoccer.envs.soccer.world_replay import ReplayLog
from mavsoccer.envs.soccer.world_truth import WorldTruth

__all__ = ["SoccerWorld"]

# The state is checked for leaving the plane (and for NaN) every this many substeps
# (world_truth.WorldTruth._keep_planar).
DRIFT_CHECK_EVERY = 32
# A ball farther than this (plus both bodies' travel in the step) from every other body can have
# no contact point in the step: Bullet keeps a contact point only while the bodies are closer
# than its contact breaking threshold, 0.02 m (``gContactBreakingThreshold``,
# bullet3/src/BulletCollision/NarrowPhaseCollision/btPersistentManifold.cpp); more than twice
# that, to spare any shape margin.
BALL_CLEAR_MARGIN = 0.05

# The defaults of the constructor (frozen dataclasses).
DEFAULT_ROBOT = RobotConfig()
DEFAULT_VARIATION = VariationConfig()
DEFAULT_BALL = BallConfig()


class SoccerWorld(WorldTruth):
    """Walls, goals, ``2 n_per_team`` robots (0..n-1 blue, n..2n-1 yellow) and a ball.

    Physics runs at ``physics_hz`` (120 by default; 240 allowed), ``physics_hz / frame_hz``
    substeps per camera frame. Call ``reset`` to place everything (the constructor builds the
    world with identical robots in a plain line-up so that it can be stepped at once).
    """

    def __init__(self, field: FieldGeometry, robot: RobotConfig = DEFAULT_ROBOT,
                 variation: VariationConfig = DEFAULT_VARIATION, n_per_team: int | None = None,
                 physics_hz: int = PHYSICS_HZ, frame_hz: int = FRAME_HZ,
                 ball: BallConfig = DEFAULT_BALL) -> None:
        if not isinstance(field, FieldGeometry):
            raise TypeError(f"field must be a FieldGeometry, got {type(field).__name__}")
        n_per_team = field.robots_per_team if n_per_team is None else int(n_per_team)
        if n_per_team < 1:
            raise ValueError(f"n_per_team must be >= 1, got {n_per_team}")
        if frame_hz < 1 or physics_hz < frame_hz or physics_hz % frame_hz:
            raise ValueError(f"physics_hz ({physics_hz}) must be a multiple of frame_hz "
                             f"({frame_hz})")
        if physics_hz // frame_hz > 256:
            raise ValueError("at most 256 physics steps per frame")
        dt = 1.0 / physics_hz
        if robot.dribbler_time_constant < dt:
            raise ValueError("RobotConfig.dribbler_time_constant must be >= the physics step")
        self._arguments = (field, robot, variation, n_per_team, physics_hz, frame_hz, ball)
        self.field = field
        self.robot = robot
        self.variation = variation
        self.ball_config = ball
        self.n_per_team = n_per_team
        self.n_robots = 2 * n_per_team
        self.physics_hz = int(physics_hz)
        self.frame_hz = int(frame_hz)
        self.physics_dt = dt
        self.substeps_per_frame = physics_hz // frame_hz
        self._shape = (self.n_robots, 3)
        self._wheel_bounds = bounds(-robot.max_wheel_speed, robot.max_wheel_speed)
        self._kick_bounds = bounds(0.0, robot.kick_max_speed)
        self.recorder: list | None = None
        self._skip_free_steps = True  # see skip_free_steps
        # The wall boxes' centres and half extents in the plane (traction.near_bodies).
        self._wall_planar = np.array([[b.centre[0], b.centre[1], b.half_extents[0],
                                       b.half_extents[1]] for b in wall_boxes(field)])
        self._radii = np.array([robot.radius, ball.radius])  # traction.bodies_apart
        self._closed = True
        self.client_id = p.connect(p.DIRECT)
        self._closed = False
        self._log = ReplayLog()
        self._build(line_up_poses(field, n_per_team), np.zeros(2), np.zeros(2),
                    RobotVariation.identical(self.n_robots))

    # ------------------------------------------------------------------ building and reset
    def reset(self, rng: np.random.Generator, robot_poses: np.ndarray,
              ball_position: np.ndarray, ball_velocity: np.ndarray | None = None,
              variation_rng: np.random.Generator | None = None) -> None:
        """Rebuild the world exactly: robots at ``robot_poses`` (n, 3) x, y, heading, at rest
        with zero encoders; the ball at ``ball_position`` ((2,) or (3,); z is ignored) moving at
        ``ball_velocity``; each robot's variation drawn from ``variation_rng`` (default
        ``rng``). The same arguments (and generator states) give bit-identical trajectories.
        The world itself draws no other random numbers."""
        self._check_open()
        poses = np.asarray(robot_poses, dtype=float)
        if poses.shape != self._shape or not np.isfinite(poses).all():
            raise ValueError(f"robot_poses must be finite with shape {self._shape}, "
                             f"got {poses.shape}")
        ball_xy = self._planar("ball_position", ball_position)
        ball_v = np.zeros(2) if ball_velocity is None else self._planar("ball_velocity",
                                                                         ball_velocity)
        source = rng if variation_rng is None else variation_rng
        self._build(poses.copy(), ball_xy, ball_v,
                    draw_variation(self.variation, self.n_robots, source, self.robot))

    @staticmethod
    def _planar(name: str, value: np.ndarray) -> np.ndarray:
        value = np.asarray(value, dtype=float)
        if value.shape not in ((2,), (3,)) or not np.isfinite(value).all():
            raise ValueError(f"{name} must be finite with shape (2,) or (3,), got {value.shape}")
        return value[:2].copy()

    def _build(self, poses: np.ndarray, ball_xy: np.ndarray, ball_v: np.ndarray,
               variation: RobotVariation) -> None:
        self._log.start(poses, ball_xy, ball_v, variation)
        cid = self.client_id
        p.resetSimulation(physicsClientId=cid)
        configure_engine(cid, self.physics_dt)
        self._wall_id, self._goal_id = build_walls(cid, self.field)
        visual = token_visual(cid)
        self._robot_ids = build_robots(cid, self.robot, poses, visual)
        self._ball_id = build_ball(cid, self.ball_config, ball_xy, ball_v, visual)
        self._body_index = {b: i for i, b in enumerate(self._robot_ids)}
        self.robot_variation = variation
        self._model = TractionModel(self.robot, variation, self.physics_dt)
        self._body = self._model.body  # (n, traction.N_BODY): pose, velocities, spin
        self._steps = 0
        self._ball_handling = BallHandling(self.robot, self.ball_config, self.n_robots,
                                           self.physics_dt)
        # The velocities written to pybullet (which copies them): two lists reused for every
        # robot, rather than two new tuples per robot and substep.
        self._out_linear, self._out_angular = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
        self._chosen = np.empty(self.n_robots, dtype=np.int64)  # near_requests' output
        self._near = np.empty(self.n_robots, dtype=np.int64)  # near_bodies' output
        self._log.call("_set_skip_free_steps", self._skip_free_steps)  # copies replay it
        # Substeps in which no two bodies can touch skip pybullet (see _substep); then its copy
        # of the robots marked dirty, and of the ball if ``_ball_stale``, lags the world's
        # until ``_sync_bullet``. ``_quiet``: in pybullet's last step no body was near another
        # or a wall and the kicker pushed nobody (no contact point holds an impulse to
        # warm-start from).
        self._stale = self._ball_stale = False
        self._dirty = np.zeros(self.n_robots, dtype=np.bool_)
        self._quiet = True
        self._read()

    # ------------------------------------------------------------------------- stepping
    def _check(self, wheel_setpoints, kick_speed, dribble, lead: tuple[int, ...] = ()):
        self._check_open()
        return check_commands(wheel_setpoints, kick_speed, dribble, lead, self.n_robots,
                              self._wheel_bounds, self._kick_bounds)

    def step_substep(self, wheel_setpoints: np.ndarray, kick_speed: np.ndarray | None = None,
                     dribble: np.ndarray | None = None) -> None:
        """One physics step. ``wheel_setpoints`` (n, 3) rad/s; ``kick_speed`` (n,) m/s, 0 or
        None = no kick (acts only if the ball is at the kicker in front of the robot and the
        kicker is charged); ``dribble`` (n,) bool or None (no dribbler on)."""
        setpoints, kick, drib = self._check(wheel_setpoints, kick_speed, dribble)
        chosen = requests(kick, drib)
        self._log.steps(setpoints[None], None if chosen is None else [chosen])
        self._substep(setpoints, chosen)

    def step_substeps(self, wheel_setpoints: np.ndarray, kick_speed: np.ndarray | None = None,
                      dribble: np.ndarray | None = None) -> None:
        """``S`` physics steps with a command per step, checked once: ``wheel_setpoints``
        (S, n, 3), ``kick_speed`` (S, n) or None, ``dribble`` (S, n) or None -- the same as S
        calls of ``step_substep``."""
        steps = np.shape(wheel_setpoints)[0] if np.ndim(wheel_setpoints) == 3 else -1
        setpoints, kick, drib = self._check(wheel_setpoints, kick_speed, dribble, (steps,))
        self._run(setpoints, step_requests(kick, drib))

    def run_substeps(self, wheel_rows: np.ndarray, chosen: list | None) -> None:
        """``step_substeps`` without the input checks, for a caller whose commands are valid by
        construction (the game loop, which checks its actions once): ``wheel_rows`` (S, 3, n)
        finite wheel set-points within +-``max_wheel_speed`` (rad/s, one row per wheel),
        ``chosen`` what ``world_commands.step_requests`` gives for kick speeds within
        [0, ``kick_max_speed``] and the dribblers (None: nobody kicks or dribbles)."""
        # A copy: the log keeps it, and the drive reads contiguous rows.
        self._run(np.ascontiguousarray(np.transpose(wheel_rows, (0, 2, 1)), dtype=np.float64),
                  chosen)

    def run_frame(self, setpoints: np.ndarray, kick: np.ndarray | None,
                  dribble: np.ndarray | None) -> None:
        """``run_substeps`` for commands as arrays, unchecked: ``setpoints`` (S, n, 3)
        C-contiguous float64 wheel set-points within +-``max_wheel_speed``, ``kick`` (S, n)
        speeds within [0, ``kick_max_speed``] and ``dribble`` (S, n) bool, or both None (nobody
        kicks or dribbles). Arrays nobody changes later: the replay log keeps them. At each
        substep only the robots that ask and have the ball near enough for the kicker's test
        are handed to it (frame_kernels.near_requests; the kicker skips the others)."""
        self._log.call("run_frame", setpoints, kick, dribble)
        substep = self._substep
        if kick is None:
            if self._skip_free_steps and self.recorder is None:
                self._run_free(setpoints)
                return
            for row in setpoints:
                substep(row, None)
            return
        from mavsoccer.envs.soccer.frame_kernels import near_requests

        body, near_sq, chosen = self._body, self._ball_handling.near_sq, self._chosen
        for row, kicks, dribbles in zip(setpoints, kick, dribble, strict=True):
            ball = self._ball_pos
            count = near_requests(body, ball[0], ball[1], near_sq, kicks, dribbles, chosen)
            asked = None
            if count:
                asked = [(i, float(kicks[i]), bool(dribbles[i]))
                         for i in chosen[:count].tolist()]
            substep(row, asked)

    def _run(self, setpoints: np.ndarray, chosen: list | None) -> None:
        """S substeps with set-points (S, n, 3) (an array nobody changes later: the replay log
        keeps it) and per-step requests (or None)."""
        self._log.steps(setpoints, chosen)
        substep = self._substep
        if chosen is None:
            for row in setpoints:
                substep(row, None)
        else:
            for row, asked in zip(setpoints, chosen, strict=True):
                substep(row, asked)

    def step_frame(self, wheel_setpoints: np.ndarray, kick_speed: np.ndarray | None = None,
                   dribble: np.ndarray | None = None) -> None:
        """``substeps_per_frame`` physics steps with the same commands (a kick fires at most
        once: the kicker needs 0.1 s to recharge)."""
        setpoints, kick, drib = self._check(wheel_setpoints, kick_speed, dribble)
        self._frame(setpoints, requests(kick, drib))

    def _frame(self, setpoints: np.ndarray, chosen: list | None) -> None:
        self._log.frame(setpoints, chosen)
        substep = self._substep
        for _ in range(self.substeps_per_frame):
            substep(setpoints, chosen)

    def _run_free(self, setpoints: np.ndarray) -> None:
        """The substeps of ``setpoints`` (S, n, 3), nobody kicking or dribbling: those in which
        nothing can touch and the ball lies still run compiled in one call
        (``traction.free_substeps``: what ``_substep`` does when it skips pybullet), the
        others through ``_substep``; the same results, bit for bit."""
        model = self._model
        total, i = setpoints.shape[0], 0
        while i < total:
            ball_vel = self._ball_vel
            if not (self._quiet and ball_vel[0] == 0.0 and ball_vel[1] == 0.0
                    and ball_vel[2] == 0.0):
                self._substep(setpoints[i], None)
                i += 1
                continue
            # Stop at the plane check's step, which _finish_step makes.
            stop = min(total, i + DRIFT_CHECK_EVERY - self._steps % DRIFT_CHECK_EVERY)
            position = self._ball_pos
            done = free_substeps(model.matrices, model.params, model.wheels, model.body,
                                 setpoints, i, stop, model.out, model.constants, self._dirty,
                                 position[0], position[1], self._radii, BALL_CLEAR_MARGIN,
                                 self._wall_planar)
            if done:
                self._stale = True
                self._steps += done - 1
                self._finish_step(advanced=True)
                i += done
            if i < stop:  # substep i's drive step ran, and it is not free: pybullet finishes it
                self._after_drive(model.out, None, free=False)
                i += 1

    def _substep(self, setpoints: np.ndarray, asked: list | None) -> None:
        """One physics step towards ``setpoints`` (n, 3) with the kick and dribble requests
        ``asked`` (world_commands.requests; None: none)."""
        self._after_drive(self._model.step(setpoints), asked)

    def _after_drive(self, out: np.ndarray, asked: list | None, free: bool = True) -> None:
        """The rest of ``_substep`` once the drive step has given the robots' world-frame
        velocities ``out`` (3 n); ``free=False``: the free-step test has failed already."""
        cid = self.client_id
        velocities = out.tolist()  # vx0, vy0, omega0, vx1, ...
        ball_vel = self._ball_vel
        vx, vy = ball_vel[0], ball_vel[1]
        touched = kicked = False
        reacted: list[int] = []
        if asked:
            vx, vy, touched, kicked = self._ball_handling.act(
                asked, self._body, self._ball_pos, velocities, vx, vy,
                self._steps * self.physics_dt, reacted)
        ball_moved = True
        if kicked:
            # The kick sets the ball's speed as it leaves the kicker; friction from the next
            # step on.
            ball_written = (vx, vy, 0.0)
        elif vx or vy:
            scale = self._ball_handling.friction_scale(vx, vy)
            ball_written = (vx * scale, vy * scale, 0.0)
        elif touched:
            ball_written = (0.0, 0.0, 0.0)
        else:
            ball_written = None
            ball_moved = ball_vel[2] != 0.0  # it lies still, unless it moves up or down
        if self.recorder is not None:
            self.recorder.append((velocities[0::3], velocities[1::3], velocities[2::3],
                                  ball_written))
        # No contact can happen in this step (every gap wider than BALL_CLEAR_MARGIN plus both
        # bodies' travel, or both at rest; nothing near anything in pybullet's last step, so
        # no impulse to warm-start): pybullet would only move each body x + v dt, so the world
        # does that itself and leaves pybullet's copy behind until a step needs it.
        if (free and self._skip_free_steps and not asked and self._quiet
                and not (ball_written is None and ball_moved)):
            ball_v = (0.0, 0.0) if ball_written is None else ball_written
            position = self._ball_pos
            if bodies_apart(self._body, out, self._dirty, position[0],
                            position[1], ball_v[0], ball_v[1], self.physics_dt,
                            self._radii, BALL_CLEAR_MARGIN, self._wall_planar):
                self._stale = True
                if ball_written is not None:
                    self._advance_ball(ball_written)
                    self._ball_stale = True
                self._finish_step()
                return
        if self._stale:
            self._sync_bullet(velocities=False)
        reset_velocity = p.resetBaseVelocity
        linear, angular = self._out_linear, self._out_angular
        values = iter(velocities)
        for body, linear[0], linear[1], angular[2] in zip(self._robot_ids, values, values,
                                                          values, strict=False):
            reset_velocity(body, linear, angular, physicsClientId=cid)
        ball_id = self._ball_id
        # The bodies a contact could reach in this step (pybullet's contacts push no others),
        # at the velocities written (the kicker's recoil included).
        ball_v = self._ball_vel if ball_written is None else ball_written
        position = self._ball_pos
        count, ball_near = near_bodies(self._body, np.array(velocities) if reacted else out,
                                       position[0], position[1], ball_v[0], ball_v[1],
                                       self.physics_dt, self._radii, BALL_CLEAR_MARGIN,
                                       self._wall_planar, self._near)
        ball_free = False
        if ball_written is not None:
            reset_velocity(ball_id, ball_written, (0.0, 0.0, 0.0), physicsClientId=cid)
            # A ball that nothing can touch in this step (near_bodies marked it with nothing)
            # moves exactly x + v dt at the written velocity (pybullet's integration; measured
            # bit for bit), so it need not be read. The robots' travel counts at their written
            # velocities; a robot that a collision in this step speeds up by more than the
            # margin per step (6 m/s at 120 Hz) could reach a ball the test called clear.
            ball_free = not (ball_near or reacted)
        p.stepSimulation(physicsClientId=cid)
        # Read back the robots a contact could have pushed (those near another body or a wall)
        # and those the kicker or dribbler pushed; any other moved exactly x + v dt and turned
        # omega dt (advance_poses). The ball is read unless it lay still with nothing written
        # to it and nothing near (continuous collision detection may stop a moving ball
        # short), or it was clear of everything (ball_free).
        pushed = self._near[:count].tolist()
        pushed.extend(i for i in reacted if i not in pushed)
        ids, state = self._robot_ids, self._body
        get_pose, get_velocity = p.getBasePositionAndOrientation, p.getBaseVelocity
        advance_poses(state, self.physics_dt)
        for i in pushed:
            position, orientation = get_pose(ids[i], physicsClientId=cid)
            linear_v, angular_v = get_velocity(ids[i], physicsClientId=cid)
            set_robot_state(state, i, position[0], position[1], position[2], orientation[2],
                            orientation[3], linear_v[0], linear_v[1], angular_v[2])
        ball_moved = ball_moved or ball_near
        self._quiet = not (pushed or ball_near)
        if ball_free:
            self._advance_ball(ball_written)
        elif ball_moved:
            self._ball_pos = get_pose(ball_id, physicsClientId=cid)[0]
            self._ball_vel = get_velocity(ball_id, physicsClientId=cid)[0]
        self._finish_step(advanced=True)

    def _advance_ball(self, velocity: tuple[float, float, float]) -> None:
        """The ball moved x + v dt at ``velocity`` with no contact (pybullet's integration)."""
        dt, position = self.physics_dt, self._ball_pos
        self._ball_pos = (position[0] + velocity[0] * dt, position[1] + velocity[1] * dt,
                          position[2] + velocity[2] * dt)
        # + 0.0 as pybullet's velocity update does (v + a zero impulse): a ball that stopped
        # moving in -x or -y holds +0.0 there, not the -0.0 of the friction product.
        self._ball_vel = (velocity[0] + 0.0, velocity[1] + 0.0, 0.0)

    def _finish_step(self, advanced: bool = False) -> None:
        """The step's count, the robots' poses moved (unless ``advanced`` already), the truth
        cache cleared and, every DRIFT_CHECK_EVERY steps, the plane checked."""
        self._steps += 1
        if not advanced:
            advance_poses(self._body, self.physics_dt)
        self._truth = {}
        if not self._steps % DRIFT_CHECK_EVERY:
            self._keep_planar()

    # ----------------------------------------------------------------- pickling, closing
    def __getstate__(self) -> dict:
        """What a copy needs to rebuild this world and replay it to the same state: the
        constructor's arguments and the commands since the last reset (world_replay.py)."""
        self._check_open()
        return {"arguments": self._arguments, "log": self._log, "recorder": None}

    def __setstate__(self, state: dict) -> None:
        """A new pybullet client, the world rebuilt and replayed: an independent world in the
        same state as the original, bit for bit."""
        self.__init__(*state["arguments"])
        state["log"].replay(self)

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError("this SoccerWorld is closed")

    def close(self) -> None:
        """Disconnect from pybullet. Safe to call more than once."""
        if self._closed:
            return
        self._closed = True
        try:
            p.disconnect(physicsClientId=self.client_id)
        except p.error:  # pragma: no cover - already gone (interpreter shutdown)
            pass

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # pragma: no cover - interpreter shutdown
            pass

