"""The soccer world's truth (read-only arrays), placements, contact queries, pybullet's copy of
the bodies (read in full, or brought up to date after substeps that skipped pybullet) and the
guard that keeps every body in the plane: the parts of ``SoccerWorld`` that read or set its
state between substeps (world.py steps it).

Truth arrays are read-only numpy arrays, computed lazily after each substep (a cheap attribute
read; a new array after every substep, so a reference you hold does not change). Placements and
contact queries are logged for copies (world_replay.py).
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as p

from mavsoccer.envs.soccer.traction import (
    HEAD_C,
    HEAD_S,
    OMEGA,
    VX,
    VY,
    X,
    Y,
    Z,
    set_robot_state,
)

__all__ = ["PLANE_TOLERANCE", "TILT_TOLERANCE", "TOUCH_DISTANCE", "WorldTruth"]

# A robot or the ball that leaves the plane by more than this (m, or quaternion roll/pitch
# component) is put back; contacts between upright cylinders and a sphere on the floor push
# almost purely sideways, so this is a guard, checked every world.DRIFT_CHECK_EVERY substeps.
PLANE_TOLERANCE = 1e-4
TILT_TOLERANCE = 1e-8  # on 1 - (qw^2 + qz^2) = qx^2 + qy^2: a tilt of 2e-4 rad
TOUCH_DISTANCE = 1e-3


def _readonly(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)  # cheaper than through ``array.flags``
    return array


class WorldTruth:
    """Truth, placements and contacts of a ``SoccerWorld`` (a mixin: world.py has the state)."""

    # -------------------------------------------------------------------------- truth
    @property
    def time(self) -> float:
        """Seconds since the last reset."""
        return self._steps * self.physics_dt

    @property
    def robot_poses(self) -> np.ndarray:
        """(n, 3) x, y, heading (rad, in (-pi, pi])."""
        value = self._truth.get("poses")
        if value is None:
            body = self._body
            value = np.empty((self.n_robots, 3))
            value[:, 0:2] = body[:, X:Y + 1]
            np.arctan2(body[:, HEAD_S], body[:, HEAD_C], out=value[:, 2])
            self._truth["poses"] = value = _readonly(value)
        return value

    @property
    def robot_velocities(self) -> np.ndarray:
        """(n, 3) world-frame vx, vy, omega."""
        value = self._truth.get("velocities")
        if value is None:
            body = self._body
            value = np.empty((self.n_robots, 3))
            value[:, 0:2] = body[:, VX:VY + 1]
            value[:, 2] = body[:, OMEGA]
            self._truth["velocities"] = value = _readonly(value)
        return value

    @property
    def ball_position(self) -> np.ndarray:
        """(3,) x, y, z of the ball's centre."""
        value = self._truth.get("ball_position")
        if value is None:
            self._truth["ball_position"] = value = _readonly(np.array(self._ball_pos))
        return value

    @property
    def ball_velocity(self) -> np.ndarray:
        """(3,) vx, vy, vz of the ball."""
        value = self._truth.get("ball_velocity")
        if value is None:
            self._truth["ball_velocity"] = value = _readonly(np.array(self._ball_vel))
        return value

    @property
    def wheel_speeds(self) -> np.ndarray:
        """(n, 3) true wheel angular speeds, rad/s."""
        value = self._truth.get("wheel_speeds")
        if value is None:
            self._wheel_truth()
            value = self._truth["wheel_speeds"]
        return value

    @property
    def encoder_ticks(self) -> np.ndarray:
        """(n, 3) int64 cumulative ticks of each *wheel* (signed: forward turns count up)."""
        value = self._truth.get("ticks")
        if value is None:
            self._wheel_truth()
            value = self._truth["ticks"]
        return value

    def _wheel_truth(self) -> None:
        """Both wheel truths at once (frame_kernels.wheel_truth), new read-only arrays."""
        from mavsoccer.envs.soccer.frame_kernels import wheel_truth

        model = self._model
        ticks = np.empty((self.n_robots, 3), dtype=np.int64)
        speeds = np.empty((self.n_robots, 3))
        scale = self.physics_dt * self.robot.encoder_ticks_per_rev / (2 * math.pi)
        wheel_truth(model.wheels, model.radius, scale, ticks, speeds)
        self._truth["ticks"] = _readonly(ticks)
        self._truth["wheel_speeds"] = _readonly(speeds)

    @property
    def kick_ready(self) -> np.ndarray:
        """(n,) bool: the robot's kicker is charged."""
        return self._ball_handling.ready_at <= self.time + 1e-12

    @property
    def last_kicker(self) -> int:
        """Index of the robot that kicked last since reset (-1: none)."""
        return self._ball_handling.last_kicker

    # ---------------------------------------------------------------- placement, contacts
    def set_ball(self, position: np.ndarray, velocity: np.ndarray | None = None) -> None:
        """Put the ball at ``position`` ((2,) or (3,); it lies on the floor) with ``velocity``
        (default at rest), rolling (referee placements)."""
        self._check_open()
        xy = self._planar("position", position)
        v = np.zeros(2) if velocity is None else self._planar("velocity", velocity)
        self._log.call("set_ball", xy, v)
        self._sync_bullet()
        cid = self.client_id
        p.resetBasePositionAndOrientation(
            self._ball_id, (float(xy[0]), float(xy[1]), self.ball_config.radius),
            (0.0, 0.0, 0.0, 1.0), physicsClientId=cid)
        p.resetBaseVelocity(self._ball_id, (float(v[0]), float(v[1]), 0.0), (0.0, 0.0, 0.0),
                            physicsClientId=cid)
        self._ball_handling.sliding = False
        self._read()

    def set_robot_pose(self, index: int, pose: np.ndarray) -> None:
        """Put robot ``index`` at ``pose`` (x, y, heading), at rest with its wheels stopped
        (a robot placed by hand); its encoder count is kept."""
        self._check_open()
        if not 0 <= int(index) < self.n_robots:
            raise ValueError(f"index must be in 0..{self.n_robots - 1}, got {index}")
        x, y, heading = np.asarray(pose, dtype=float).reshape(3).tolist()
        if not all(math.isfinite(v) for v in (x, y, heading)):
            raise ValueError("pose must be finite")
        self._log.call("set_robot_pose", int(index), np.array([x, y, heading]))
        self._sync_bullet()
        cid = self.client_id
        body = self._robot_ids[int(index)]
        p.resetBasePositionAndOrientation(
            body, (x, y, self.robot.height / 2),
            (0.0, 0.0, math.sin(heading / 2), math.cos(heading / 2)), physicsClientId=cid)
        p.resetBaseVelocity(body, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), physicsClientId=cid)
        self._model.zero_robot(int(index))
        self._read()

    def _touching_pairs(self) -> list[tuple[int, int]]:
        self._log.call("_touching_pairs")  # the query refreshes pybullet's contact cache
        self._sync_bullet()
        cid = self.client_id
        p.performCollisionDetection(physicsClientId=cid)
        return [(c[1], c[2]) for c in p.getContactPoints(physicsClientId=cid)
                if c[8] <= TOUCH_DISTANCE]

    def robot_contacts(self) -> np.ndarray:
        """(k, 2) int64 index pairs (i < j) of robots touching each other now."""
        self._check_open()
        index = self._body_index
        pairs = set()
        for a, b in self._touching_pairs():
            i, j = index.get(a), index.get(b)
            if i is not None and j is not None and i != j:
                pairs.add((min(i, j), max(i, j)))
        return np.array(sorted(pairs), dtype=np.int64).reshape(-1, 2)

    def ball_contacts(self) -> np.ndarray:
        """(k,) int64 indices of the robots touching the ball now, ascending."""
        self._check_open()
        index = self._body_index
        ball = self._ball_id
        found = set()
        for a, b in self._touching_pairs():
            other = b if a == ball else a if b == ball else None
            if other is not None and other in index:
                found.add(index[other])
        return np.array(sorted(found), dtype=np.int64)

    # ------------------------------------------------------------ pybullet's copy
    @property
    def skip_free_steps(self) -> bool:
        """Whether a substep in which no two bodies can touch skips pybullet (default True;
        False steps pybullet every substep: a different trajectory, equally valid, that parts
        from this one at round-off). Kept by copies."""
        return self._skip_free_steps

    @skip_free_steps.setter
    def skip_free_steps(self, value: bool) -> None:
        self._check_open()
        self._log.call("_set_skip_free_steps", bool(value))
        self._set_skip_free_steps(bool(value))

    def _set_skip_free_steps(self, value: bool) -> None:
        self._skip_free_steps = value  # a stale copy is synced by the next pybullet step

    def _sync_bullet(self, velocities: bool = True) -> None:
        """Bring pybullet's copy of the bodies that steps without it left behind up to the
        world's state: the poses of the robots that moved (and of the ball, if it did), and
        with ``velocities`` every robot's velocity (before a contact query, a placement or a
        read of every body; a pybullet step writes them itself)."""
        if not self._stale:
            return
        self._stale = False
        cid, state, ids = self.client_id, self._body, self._robot_ids
        for i in np.flatnonzero(self._dirty).tolist():
            # The world's x, y and heading; pybullet's own height and tilt (a contact may have
            # left one within the plane guard's tolerance): its orientation turned about the
            # vertical by the difference in heading.
            x, y, c, s = state[i, X], state[i, Y], state[i, HEAD_C], state[i, HEAD_S]
            position, (qx, qy, qz, qw) = p.getBasePositionAndOrientation(ids[i],
                                                                        physicsClientId=cid)
            bullet = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
            half = 0.5 * (math.atan2(s, c) - bullet)
            tc, ts = math.cos(half), math.sin(half)
            p.resetBasePositionAndOrientation(
                ids[i], (float(x), float(y), position[2]),
                (tc * qx - ts * qy, tc * qy + ts * qx, tc * qz + ts * qw, tc * qw - ts * qz),
                physicsClientId=cid)
        self._dirty[:] = False
        if velocities:
            for i, (vx, vy, omega) in enumerate(state[:, [VX, VY, OMEGA]].tolist()):
                p.resetBaseVelocity(ids[i], (vx, vy, 0.0), (0.0, 0.0, omega),
                                    physicsClientId=cid)
        if self._ball_stale:
            self._ball_stale = False
            orientation = p.getBasePositionAndOrientation(self._ball_id, physicsClientId=cid)[1]
            p.resetBasePositionAndOrientation(self._ball_id, self._ball_pos, orientation,
                                              physicsClientId=cid)
            p.resetBaseVelocity(self._ball_id, self._ball_vel, (0.0, 0.0, 0.0),
                                physicsClientId=cid)

    def _read(self) -> None:
        """Every robot's and the ball's state from pybullet."""
        self._sync_bullet()
        cid, state = self.client_id, self._body
        get_pose, get_velocity = p.getBasePositionAndOrientation, p.getBaseVelocity
        for i, body in enumerate(self._robot_ids):
            position, orientation = get_pose(body, physicsClientId=cid)
            linear, angular = get_velocity(body, physicsClientId=cid)
            set_robot_state(state, i, position[0], position[1], position[2], orientation[2],
                            orientation[3], linear[0], linear[1], angular[2])
        self._ball_pos = get_pose(self._ball_id, physicsClientId=cid)[0]
        self._ball_vel = get_velocity(self._ball_id, physicsClientId=cid)[0]
        self._truth: dict[str, np.ndarray] = {}

    # ------------------------------------------------------------------------ the guard
    def _keep_planar(self) -> None:
        """Put back any robot that left the plane (z off, or tilted so that |qw + i qz|^2 =
        |e^{i heading}| < 1) and a ball that left the floor; fail loudly on a non-finite
        state."""
        body = self._body
        if not math.isfinite(float(np.add.reduce(body, None))):
            raise FloatingPointError("the soccer world's state became non-finite")
        z = self.robot.height / 2
        off = np.abs(body[:, Z] - z) > PLANE_TOLERANCE
        off |= np.hypot(body[:, HEAD_C], body[:, HEAD_S]) < 1.0 - TILT_TOLERANCE
        radius = self.ball_config.radius
        ball_off = abs(self._ball_pos[2] - radius) > PLANE_TOLERANCE
        if not (off.any() or ball_off):
            return
        self._sync_bullet()  # the fixes below write to pybullet and read it back
        cid = self.client_id
        for i in np.flatnonzero(off).tolist():
            half = math.atan2(body[i, HEAD_S], body[i, HEAD_C]) / 2
            p.resetBasePositionAndOrientation(
                self._robot_ids[i], (float(body[i, X]), float(body[i, Y]), z),
                (0.0, 0.0, math.sin(half), math.cos(half)), physicsClientId=cid)
            p.resetBaseVelocity(self._robot_ids[i], (float(body[i, VX]), float(body[i, VY]),
                                                     0.0),
                                (0.0, 0.0, float(body[i, OMEGA])), physicsClientId=cid)
        if ball_off:
            p.resetBasePositionAndOrientation(
                self._ball_id, (self._ball_pos[0], self._ball_pos[1], radius),
                (0.0, 0.0, 0.0, 1.0), physicsClientId=cid)
            p.resetBaseVelocity(self._ball_id, (self._ball_vel[0], self._ball_vel[1], 0.0),
                                (0.0, 0.0, 0.0), physicsClientId=cid)
        self._read()
