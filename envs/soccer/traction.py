"""The drive of a team of three-wheel omni robots: firmware ramp, motor speed loops, rollers and
wheel-carpet traction with slip, one velocity-level physics step (no pybullet), compiled with
numba.

Per robot the state of a step of length dt is the body velocity q = [ux, uy, omega] (robot
frame) and, per wheel i, the rim speed rho_i = r_i W_i (m/s; W_i its angular speed, r_i its own
radius), the speed loop's integral term I_i, the wheel-speed command c_i / r_i (the ramp's
state) and the last traction impulse P_i. Wheel i sits at p_i = R (cos a_i, sin a_i); its axle
is turned by its mounting error delta_i, so it rolls along t_i = (-sin(a_i + delta_i),
cos(a_i + delta_i)) and its rollers run along d_i = (cos(a_i + delta_i), sin(a_i + delta_i)).
G_i = [t_i, p_i x t_i] = [t_ix, t_iy, R cos delta_i] gives a wheel's contact speed along its
rolling direction, G_i q; D_i = [d_ix, d_iy, R sin delta_i] the speed across it. M = diag(m, m,
I_z). One step, per robot (``drive_step``; each line is a line of the code):

0. Firmware ramp: the wheel-speed command vector moves towards the set-points by at most
   ``ramp_step`` (rad/s, in the wheel that changes most), keeping its direction; within one
   step of them it equals them.
1. Normal loads: n_i = max(f0_i + sum_j L_ij P_j, 0), the share of m g / 3 on wheel i, from
   the CoM offset (f0_i = 1 + (2 / R) p_i / R . c) and the load transfer of the last step's
   traction acceleration sum_j P_j t_j / (m dt) (drive.wheel_normal_loads).
2. Rollers: the friction across each wheel, Coulomb mu_r_i n_i (m g / 3) plus viscous
   c_r |s_i| on the lateral speed s_i = D_i q, as an impulse that at most stops the wheel's
   share m / 3 of the robot: lambda_i = -clip((m / 3) s_i, +-(mu_r_i n_i (m g / 3) + c_r |s_i|)
   dt); q_f = q + M^-1 D^T lambda.
3. Motor, a PI speed loop, torque tau_i = kp_i (W_c - W_i') + I_tau, its P term implicit (the
   loop sees the wheel inertia J + kp dt, stable at any physics step): with c_i = r_i W_c and
   e_i = c_i - rho_i the free rim speed is rho_f_i = c_i - keep_i e_i + I_i, keep = J / (J +
   kp dt).
4. Traction: the impulse that makes every wheel's slip (rim speed minus contact speed) vanish
   at the end of the step, P* = A^-1 (rho_f - G q_f), A = G M^-1 G^T + diag(r_i^2 / (J + kp_i
   dt)) -- the impulse both pushes the body and brakes the wheel. The carpet gives at most
   mu_i n_i (m g / 3) dt: P_i = clip(P*_i, +-that). What it cannot give stays as slip; the
   encoders count the wheel's turns, not the ground's. (Coulomb friction at the velocity level:
   stick or slide, never stiffer than the step.)
5. Torque limit: the rim-speed rise the loop asks for, gamma_i e_i + beta_i P_i + I_i (gamma =
   kp dt / (J + kp dt), beta = kp r^2 dt / (J (J + kp dt))), is clipped to +-tau_max r dt / J.
6. New rim speed rho_i' = rho_i + rise_i - (r_i^2 / J) P_i; integral term I_i' = I_i - keep_i
   (asked_i - rise_i) + (ki dt^2 / (J + kp dt)) (c_i - rho_i') (back-calculation anti-windup);
   encoder travel += rho_i'.
7. New body velocity q' = q_f + M^-1 G^T P.

A is exact per robot (its own radii, gains and angles), so an unsaturated step of an ideal robot
(``VariationConfig.none()``) leaves zero slip. The clips are applied once per step: where one
wheel slides, the others carry the rest of their impulse at the next step. The world then turns
q' into the world frame (``frame_step``). ``tests/envs/soccer/test_drive.py`` checks the
compiled step against a straightforward numpy evaluation of these equations.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from mavsoccer.envs.soccer.drive import GRAVITY, RobotConfig, RobotVariation

__all__ = [
    "TractionModel",
    "advance_poses",
    "bodies_apart",
    "drive_step",
    "frame_step",
    "free_substeps",
    "near_bodies",
    "set_robot_state",
]

# Per-wheel parameters, wheel_params[k, row, i].
RADIUS, KEEP, GAMMA, BETA, INTEGRAL_GAIN, R2_OVER_J, RISE_MAX, GRIP, LOAD0, ROLLER = range(10)
N_WHEEL_PARAMS = 10
# Per-robot matrices, matrices[k, which] (3 x 3).
A_INV, ROLLING, LATERAL, PUSH, LATERAL_PUSH, LOAD = range(6)
N_MATRICES = 6
# Per-wheel state, wheels[k, row, i].
COMMAND, RIM, INTEGRAL, IMPULSE, TRAVEL = range(5)
N_WHEEL_STATE = 5
# Per-robot state, body[k, column]: position, height, heading e^{i h} as (cos, sin), world
# velocity, robot-frame velocity (the next drive step's input), spin.
X, Y, Z, HEAD_C, HEAD_S, VX, VY, UX, UY, OMEGA = range(10)
N_BODY = 10
# constants[...]
RAMP_STEP, ROLLER_DAMPING_DT, LATERAL_MASS, DT = range(4)


@njit(cache=True)
def _clip(x: float, bound: float) -> float:
    return min(max(x, -bound), bound)


@njit(cache=True)
def drive_step(matrices, wheel_params, wheels, body, setpoints, out, constants):  # pragma: no cover
    """One physics step of every robot (steps 0-7 of the module docstring). ``setpoints``
    (n, 3) wheel speeds, rad/s. Writes the new robot-frame velocity q' into ``out`` (3 n:
    ux, uy, omega per robot); the caller turns it into the world frame (``frame_step``)."""
    n = body.shape[0]
    ramp_step = constants[RAMP_STEP]
    damping_dt = constants[ROLLER_DAMPING_DT]
    lateral_mass = constants[LATERAL_MASS]
    q = np.empty(3)
    q_f = np.empty(3)
    load = np.empty(3)
    lam = np.empty(3)
    slip = np.empty(3)
    impulse = np.empty(3)
    for k in range(n):
        w = wheels[k]
        par = wheel_params[k]
        mat = matrices[k]
        # 0. Firmware ramp.
        largest = 0.0
        for i in range(3):
            largest = max(largest, abs(setpoints[k, i] - w[COMMAND, i]))
        if largest <= ramp_step:
            for i in range(3):
                w[COMMAND, i] = setpoints[k, i]
        else:
            scale = ramp_step / largest
            for i in range(3):
                w[COMMAND, i] += scale * (setpoints[k, i] - w[COMMAND, i])
        q[0], q[1], q[2] = body[k, UX], body[k, UY], body[k, OMEGA]
        # 1. Normal loads (share of m g / 3) from the CoM and last step's traction.
        for i in range(3):
            share = par[LOAD0, i]
            for j in range(3):
                share += mat[LOAD, i, j] * w[IMPULSE, j]
            load[i] = max(share, 0.0)
        # 2. Rollers: Coulomb plus viscous friction across each wheel.
        for i in range(3):
            s = mat[LATERAL, i, 0] * q[0] + mat[LATERAL, i, 1] * q[1] + mat[LATERAL, i, 2] * q[2]
            bound = par[ROLLER, i] * load[i] + damping_dt * abs(s)
            lam[i] = -_clip(lateral_mass * s, bound)
        for a in range(3):
            q_f[a] = q[a] + (mat[LATERAL_PUSH, a, 0] * lam[0] + mat[LATERAL_PUSH, a, 1] * lam[1]
                             + mat[LATERAL_PUSH, a, 2] * lam[2])
        # 3. Motor: free rim speed of the implicit PI loop; 4. slip before the impulse.
        for i in range(3):
            c = par[RADIUS, i] * w[COMMAND, i]
            free = c - par[KEEP, i] * (c - w[RIM, i]) + w[INTEGRAL, i]
            slip[i] = free - (mat[ROLLING, i, 0] * q_f[0] + mat[ROLLING, i, 1] * q_f[1]
                              + mat[ROLLING, i, 2] * q_f[2])
        # 4. Traction: the sticking impulse, clipped to mu N dt.
        for i in range(3):
            stick = (mat[A_INV, i, 0] * slip[0] + mat[A_INV, i, 1] * slip[1]
                     + mat[A_INV, i, 2] * slip[2])
            impulse[i] = _clip(stick, par[GRIP, i] * load[i])
        for i in range(3):
            c = par[RADIUS, i] * w[COMMAND, i]
            error = c - w[RIM, i]
            # 5. The rise the loop asks for, within the torque limit.
            asked = par[GAMMA, i] * error + par[BETA, i] * impulse[i] + w[INTEGRAL, i]
            rise = _clip(asked, par[RISE_MAX, i])
            # 6. Rim speed, integral term (with anti-windup), encoder travel.
            rim = w[RIM, i] + rise - par[R2_OVER_J, i] * impulse[i]
            w[INTEGRAL, i] += (-par[KEEP, i] * (asked - rise)
                               + par[INTEGRAL_GAIN, i] * (c - rim))
            w[RIM, i] = rim
            w[IMPULSE, i] = impulse[i]
            w[TRAVEL, i] += rim
        # 7. Body velocity.
        for a in range(3):
            out[3 * k + a] = q_f[a] + (mat[PUSH, a, 0] * impulse[0] + mat[PUSH, a, 1] * impulse[1]
                                       + mat[PUSH, a, 2] * impulse[2])


@njit(cache=True)
def frame_step(matrices, wheel_params, wheels, body, setpoints, out, constants):  # pragma: no cover
    """``drive_step``, then to the world frame: the velocity pybullet moves each robot along
    while it turns through omega dt is q' at the step's mid heading (the midpoint rule), written
    into ``out`` (vx, vy, omega per robot) and into ``body``'s world velocity; the next step
    starts from q' turned back by the step's turn (a free robot keeps its world velocity).
    Positions move in ``advance_poses`` (after pybullet's step)."""
    drive_step(matrices, wheel_params, wheels, body, setpoints, out, constants)
    half_dt = 0.5 * constants[DT]
    for k in range(body.shape[0]):
        ux, uy, omega = out[3 * k], out[3 * k + 1], out[3 * k + 2]
        half_c, half_s = math.cos(omega * half_dt), math.sin(omega * half_dt)
        # e^{i (h + omega dt / 2)} = e^{i h} e^{i omega dt / 2}
        mid_c = body[k, HEAD_C] * half_c - body[k, HEAD_S] * half_s
        mid_s = body[k, HEAD_C] * half_s + body[k, HEAD_S] * half_c
        vx, vy = mid_c * ux - mid_s * uy, mid_s * ux + mid_c * uy
        body[k, VX], body[k, VY], body[k, OMEGA] = vx, vy, omega
        # q' e^{-i omega dt / 2}: the robot-frame velocity after the turn.
        body[k, UX], body[k, UY] = half_c * ux + half_s * uy, half_c * uy - half_s * ux
        out[3 * k], out[3 * k + 1] = vx, vy


@njit(cache=True)
def advance_poses(body, dt):  # pragma: no cover
    """x += v dt and e^{i h} *= e^{i omega dt} for every robot: what pybullet does to a body that
    no contact touched (the world reads back the ones a contact did)."""
    for k in range(body.shape[0]):
        body[k, X] += body[k, VX] * dt
        body[k, Y] += body[k, VY] * dt
        turn_c, turn_s = math.cos(body[k, OMEGA] * dt), math.sin(body[k, OMEGA] * dt)
        c, s = body[k, HEAD_C], body[k, HEAD_S]
        body[k, HEAD_C], body[k, HEAD_S] = c * turn_c - s * turn_s, c * turn_s + s * turn_c


@njit(cache=True)
def set_robot_state(body, k, x, y, z, qz, qw, vx, vy, omega):  # pragma: no cover
    """Robot ``k``'s state from pybullet's pose (position, the yaw quaternion's qz and qw) and
    velocity: heading (qw + i qz)^2 (its magnitude below 1 shows a tilt), and the robot-frame
    velocity the next drive step starts from."""
    c, s = qw * qw - qz * qz, 2.0 * qw * qz
    body[k, X], body[k, Y], body[k, Z] = x, y, z
    body[k, HEAD_C], body[k, HEAD_S] = c, s
    body[k, VX], body[k, VY], body[k, OMEGA] = vx, vy, omega
    body[k, UX], body[k, UY] = c * vx + s * vy, c * vy - s * vx


# The world's free substeps (world.SoccerWorld._substep): here, beside the drive step they
# call, because numba's cache checks only the source file of the function it compiled, so a
# cached kernel that called another file's kernel could keep running that kernel's old code.
@njit(cache=True)
def _pair_apart(dx, dy, reach, travel, touch, at_rest):  # pragma: no cover - compiled
    """Whether two bodies whose centres are (dx, dy) apart cannot touch in the step: both at
    rest, they must not overlap (``touch``, the sum of their radii: the solver gives bodies at
    rest with a gap no impulse); otherwise the gap must exceed ``reach`` plus ``travel``."""
    limit = touch if at_rest else reach + travel
    return dx * dx + dy * dy > limit * limit


@njit(cache=True)
def _box_apart(x, y, box, reach, travel, touch, at_rest):  # pragma: no cover - compiled
    """``_pair_apart`` for a disc at (x, y) and a wall box (centre x, y, half extents x, y),
    with the box grown by the reach (a square corner: conservative)."""
    grow = touch if at_rest else reach + travel
    return abs(x - box[0]) > box[2] + grow or abs(y - box[1]) > box[3] + grow


@njit(cache=True)
def near_bodies(body, velocities, ball_x, ball_y, ball_vx, ball_vy, dt, radii, margin, boxes,
                chosen, rest_apart=False):  # pragma: no cover - compiled
    """The bodies a contact could reach in the next step of ``dt``. Robots: ``body``'s x, y
    (columns 0, 1) and the step's world velocities ``velocities`` (3 n: vx, vy, omega); the ball
    at (``ball_x``, ``ball_y``) moving at (``ball_vx``, ``ball_vy``); the wall boxes ``boxes``
    (k, 4); ``radii``: robot, ball. A pair (robot-robot, robot-wall, robot-ball, ball-wall) is
    apart if its gap exceeds ``margin`` plus both bodies' travel; every other pair marks its
    bodies. Every body a contact pushes in pybullet's step is among them: a contact point needs
    a gap below pybullet's breaking threshold at the start of the step.

    With ``rest_apart``, a pair whose bodies are both at rest and do not overlap is apart too
    (the solver gives it no impulse if nothing else moves: ``bodies_apart``, which asks whether
    the whole world is free). Without it such a pair is marked: within a step a third body's
    push travels through their contact.

    Writes the marked robots' indices into ``chosen`` (n,), in index order; returns how many,
    and whether the ball is marked."""
    n = body.shape[0]
    robot_r, ball_r = radii[0], radii[1]
    near = np.zeros(n, dtype=np.bool_)
    ball_near = False
    ball_rest = rest_apart and ball_vx == 0.0 and ball_vy == 0.0
    ball_travel = math.sqrt(ball_vx * ball_vx + ball_vy * ball_vy) * dt
    for i in range(n):
        vx, vy, omega = velocities[3 * i], velocities[3 * i + 1], velocities[3 * i + 2]
        rest_i = rest_apart and vx == 0.0 and vy == 0.0 and omega == 0.0
        travel_i = math.sqrt(vx * vx + vy * vy) * dt
        x, y = body[i, 0], body[i, 1]
        for j in range(i + 1, n):
            ux, uy = velocities[3 * j], velocities[3 * j + 1]
            rest_j = ux == 0.0 and uy == 0.0 and velocities[3 * j + 2] == 0.0
            if not _pair_apart(x - body[j, 0], y - body[j, 1], 2.0 * robot_r + margin,
                               travel_i + math.sqrt(ux * ux + uy * uy) * dt, 2.0 * robot_r,
                               rest_i and rest_j):
                near[i] = near[j] = True
        if not near[i]:
            for b in range(boxes.shape[0]):
                if not _box_apart(x, y, boxes[b], robot_r + margin, travel_i, robot_r, rest_i):
                    near[i] = True
                    break
        if not _pair_apart(x - ball_x, y - ball_y, robot_r + ball_r + margin,
                           travel_i + ball_travel, robot_r + ball_r, rest_i and ball_rest):
            near[i] = True
            ball_near = True
    if not ball_near:
        for b in range(boxes.shape[0]):
            if not _box_apart(ball_x, ball_y, boxes[b], ball_r + margin, ball_travel, ball_r,
                              ball_rest):
                ball_near = True
                break
    count = 0
    for i in range(n):
        if near[i]:
            chosen[count] = i
            count += 1
    return count, ball_near


@njit(cache=True)
def bodies_apart(body, velocities, dirty, ball_x, ball_y, ball_vx, ball_vy, dt, radii, margin,
                 boxes):  # pragma: no cover - compiled
    """Whether no two bodies of the world can touch in the next step: ``near_bodies`` (the same
    arguments, ``rest_apart``) marks none. Then pybullet's step could change nothing but move
    every body x + v dt, which the world does itself.

    If so, ``dirty`` (n, bool) marks, in addition, every robot whose pybullet pose this step
    leaves behind: it moves or turns."""
    count, ball_near = near_bodies(body, velocities, ball_x, ball_y, ball_vx, ball_vy, dt, radii,
                                   margin, boxes, np.empty(body.shape[0], dtype=np.int64), True)
    if count or ball_near:
        return False
    for i in range(body.shape[0]):
        if velocities[3 * i] != 0.0 or velocities[3 * i + 1] != 0.0 or velocities[3 * i + 2] != 0.0:
            dirty[i] = True
    return True


@njit(cache=True)
def free_substeps(matrices, wheel_params, wheels, body, setpoints, first, stop, out, constants,
                  dirty, ball_x, ball_y, radii, margin, boxes):  # pragma: no cover
    """The world's substeps ``first`` .. ``stop - 1`` of ``setpoints`` (S, n, 3) while no two
    bodies can touch (``bodies_apart``; the ball lies still at (``ball_x``, ``ball_y``)): each
    the drive step (``frame_step``) and every robot moved x + v dt
    (``advance_poses``), as ``SoccerWorld._substep`` does when it skips pybullet.
    Returns how many it completed; if fewer than ``stop - first``, the next substep's drive
    step has run (its velocities in ``out``) and the caller finishes it with pybullet."""
    dt = constants[DT]
    done = 0
    for k in range(first, stop):
        frame_step(matrices, wheel_params, wheels, body, setpoints[k], out, constants)
        if not bodies_apart(body, out, dirty, ball_x, ball_y, 0.0, 0.0, dt, radii, margin,
                            boxes):
            return done
        advance_poses(body, dt)
        done += 1
    return done


def robot_matrices(config: RobotConfig, variation: RobotVariation, dt: float
                   ) -> tuple[np.ndarray, np.ndarray]:
    """The per-robot matrices (n, N_MATRICES, 3, 3) and per-wheel parameters
    (n, N_WHEEL_PARAMS, 3) of ``drive_step`` for robots with ``variation``."""
    n = variation.wheel_radius.shape[0]
    m, j = config.mass, config.wheel_inertia
    m_inv = np.diag([1.0 / m, 1.0 / m, 1.0 / config.inertia])
    base = np.asarray(config.wheel_angles, dtype=float)
    big_r = config.wheel_distance
    share = m * GRAVITY / 3
    matrices = np.zeros((n, N_MATRICES, 3, 3))
    params = np.zeros((n, N_WHEEL_PARAMS, 3))
    for k in range(n):
        delta = variation.wheel_angle[k]
        axle = base + delta
        rolling = np.stack([-np.sin(axle), np.cos(axle), big_r * np.cos(delta)], axis=1)
        lateral = np.stack([np.cos(axle), np.sin(axle), big_r * np.sin(delta)], axis=1)
        position = np.stack([np.cos(base), np.sin(base)], axis=1)  # p_i / R
        r = config.wheel_radius * variation.wheel_radius[k]
        kp = config.motor_gain * variation.motor_gain[k]
        j_eff = j + kp * dt
        a_mat = rolling @ m_inv @ rolling.T + np.diag(r * r / j_eff)
        matrices[k, A_INV] = np.linalg.inv(a_mat)
        matrices[k, ROLLING] = rolling
        matrices[k, LATERAL] = lateral
        matrices[k, PUSH] = m_inv @ rolling.T
        matrices[k, LATERAL_PUSH] = m_inv @ lateral.T
        # n_i = 1 + (2 / R) (p_i / R) . c_eff, c_eff = c - (h / g) sum_j P_j t_j / (m dt).
        matrices[k, LOAD] = -(2 * config.com_height / (big_r * GRAVITY * m * dt)) * (
            position @ rolling[:, :2].T)
        params[k, RADIUS] = r
        params[k, KEEP] = j / j_eff
        params[k, GAMMA] = kp * dt / j_eff
        params[k, BETA] = kp * r * r * dt / (j * j_eff)
        params[k, INTEGRAL_GAIN] = config.motor_integral_gain * variation.motor_gain[k] * dt**2 / (
            j_eff)
        params[k, R2_OVER_J] = r * r / j
        params[k, RISE_MAX] = config.motor_torque_limit * variation.motor_gain[k] * r * dt / j
        params[k, GRIP] = config.carpet_mu * variation.mu[k] * share * dt
        params[k, LOAD0] = 1.0 + (2.0 / big_r) * (position @ variation.com_offset[k])
        params[k, ROLLER] = config.roller_friction * variation.roller_friction[k] * share * dt
    return matrices, params


class TractionModel:
    """The drive state of ``n`` robots and the compiled step over it.

    ``body`` (n, N_BODY) holds each robot's planar state (the world owns its pose columns);
    ``wheels`` (n, N_WHEEL_STATE, 3) the wheels'. ``step(setpoints)`` advances the drive and
    returns the new world-frame velocities (3 n: vx, vy, omega per robot).
    """

    def __init__(self, config: RobotConfig, variation: RobotVariation, dt: float) -> None:
        n = variation.wheel_radius.shape[0]
        self.n = n
        self.dt = dt
        self.matrices, self.params = robot_matrices(config, variation, dt)
        self.radius = np.ascontiguousarray(self.params[:, RADIUS].T)  # (3, n)
        self.constants = np.zeros(4)
        self.constants[RAMP_STEP] = config.max_acceleration / config.wheel_radius * dt
        self.constants[ROLLER_DAMPING_DT] = config.roller_damping * dt
        self.constants[LATERAL_MASS] = config.mass / 3
        self.constants[DT] = dt
        self.wheels = np.zeros((n, N_WHEEL_STATE, 3))
        self.body = np.zeros((n, N_BODY))
        self.body[:, HEAD_C] = 1.0
        self.out = np.zeros(3 * n)

    def step(self, setpoints: np.ndarray) -> np.ndarray:
        """One physics step towards ``setpoints`` (n, 3, rad/s); the world-frame velocities
        (a view of an internal buffer, valid until the next step)."""
        frame_step(self.matrices, self.params, self.wheels, self.body, setpoints, self.out,
                   self.constants)
        return self.out

    @property
    def wheel_command(self) -> np.ndarray:
        """(3, n) wheel-speed commands, rad/s (the firmware ramp's state; a view)."""
        return self.wheels[:, COMMAND, :].T

    @property
    def rim_speeds(self) -> np.ndarray:
        """(3, n) rim speeds, m/s (a view)."""
        return self.wheels[:, RIM, :].T

    @property
    def impulses(self) -> np.ndarray:
        """(3, n) the last step's traction impulses, N s (a view)."""
        return self.wheels[:, IMPULSE, :].T

    @property
    def rim_travel(self) -> np.ndarray:
        """(3, n) sum of the rim speeds since reset (times dt: each rim's travel, m; a view)."""
        return self.wheels[:, TRAVEL, :].T

    @property
    def wheel_speeds(self) -> np.ndarray:
        """(3, n) wheel angular speeds, rad/s."""
        return self.rim_speeds / self.radius

    def zero_robot(self, index: int) -> None:
        """Stop robot ``index``'s wheels and its command ramp and clear its load state (a robot
        put down by hand); its encoder count is kept."""
        self.wheels[index, COMMAND:TRAVEL] = 0.0
        self.body[index, VX:] = 0.0
