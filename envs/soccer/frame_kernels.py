"""The per-frame arithmetic of the soccer envs, compiled with numba (``cache=True``: compiled
once per machine on first use, then loaded from the cache; nothing compiles at import).

One agent step runs, besides the physics, a handful of small array computations over every
robot: the actions' check and clip, their map to command rows (``game.SoccerGame``), the command
line (``latency.CommandLine``: send the frame's commands with their radio jitter, find the
command acting at each substep), the camera (``vision.Camera``: noisy measurement, velocity from
the last detection, dropouts), the wheel encoders, the 5v5 observation table
(``observation.SoccerObservation``) and a single-robot task's observation. As numpy calls each
costs a few microseconds of call overhead for a few dozen numbers; here each is one plain loop,
called once per frame by ``game.SoccerGame`` and the envs.

The kernels compute exactly what the straightforward numpy evaluation computes, operation for
operation (the same IEEE additions, products and quotients in the same order, no fused
multiply-add, Python's float modulo for angle wrapping), so trajectories are bit for bit those
of the numpy code they replaced (except ``action_rows``: it sums the action-to-row product term
by term in index order, where numpy's matrix product, which it replaced, goes through BLAS and
may round a sum differently in the last bit); the random numbers are drawn by the caller from
the env's generator, in the model's order, and passed in. Transcendental functions (sin, cos,
atan2) stay with numpy, whose SIMD versions may differ from the C library's in the last bit.
``tests/envs/soccer/test_frame_kernels.py`` compares every kernel with a numpy evaluation on
random inputs.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "JITTER_DRAWN",
    "JITTER_FIXED",
    "JITTER_MEAN",
    "action_frame",
    "action_rows",
    "camera_frame",
    "clip_actions",
    "command_frame",
    "encoder_speeds",
    "near_requests",
    "observation_frame",
    "own_frame",
    "waiting_frame",
    "wheel_truth",
    "wrap",
]

TWO_PI = 2.0 * math.pi
# How the command line times a command (``command_frame``'s ``mode``): a fixed whole number of
# substeps (no jitter), the mean jitter (no generator), or a jitter drawn per robot.
JITTER_FIXED, JITTER_MEAN, JITTER_DRAWN = 0, 1, 2
# Columns of a command-line row (game.py): body velocity, wheel set-points, kick, dribble.
BODY, WHEELS, KICK, DRIBBLE = 5, 8, 11, 12
# Rows of the drive's wheel state (traction.py: COMMAND, RIM, INTEGRAL, IMPULSE, TRAVEL).
RIM, TRAVEL = 1, 4
# Columns of a camera state row (vision.py): x, y, heading, vx, vy, omega, age.
HEADING, AGE = 2, 6


@njit(cache=True)
def wrap(angle: float) -> float:  # pragma: no cover - compiled
    """``vision.wrap_angle`` of one float: (angle + pi) mod 2 pi - pi, the modulo Python's (and
    numba's, and numpy's remainder): the C fmod moved into the divisor's sign."""
    return (angle + math.pi) % TWO_PI - math.pi


@njit(cache=True)
def clip_actions(actions, out):  # pragma: no cover - compiled
    """Copy ``actions`` (n, d) into ``out`` (n, d), each value clipped to [-1, 1]; returns
    False (``out`` untouched) if any value is not finite."""
    n, d = actions.shape
    for r in range(n):
        for c in range(d):
            if not math.isfinite(actions[r, c]):
                return False
    for r in range(n):
        for c in range(d):
            out[r, c] = min(max(actions[r, c], -1.0), 1.0)
    return True


@njit(cache=True)
def action_rows(actions, row_map, rows):  # pragma: no cover - compiled
    """Command-line rows (n, width) from normalised actions (n, 5) (``game.SoccerGame``): each
    row is the action times the constant ``row_map`` (5, width), summed in index order; the body
    velocity and wheel set-point columns from the action with its (vx, vy) norm clipped to 1;
    negative kick speeds to 0."""
    n, k = actions.shape
    width = row_map.shape[1]
    for r in range(n):
        norm = math.hypot(actions[r, 0], actions[r, 1])
        shrink = 1.0 / max(norm, 1.0)
        for c in range(width):
            total = 0.0
            for j in range(k):
                value = actions[r, j]
                if j < 2 and BODY <= c < KICK:
                    value *= shrink
                total = total + value * row_map[j, c] if j else value * row_map[j, c]
            rows[r, c] = total
        rows[r, KICK] = max(rows[r, KICK], 0.0)


@njit(cache=True)
def _push_and_schedule(buf, eff, issue, frame, substeps, mode, fixed_delay, uniforms,
                       delay_sub, jitter_sub, clip_wheels, wheel_max, setpoints, kick,
                       dribble):  # pragma: no cover - compiled
    """``command_frame`` once the frame's rows are in ``buf[frame % cap]``."""
    cap, n = buf.shape[0], buf.shape[1]
    slot = frame % cap
    previous = (frame - 1) % cap
    base = frame * substeps
    # Push: a command arrives after the delay plus its jitter, rounded up to a substep, and
    # never before the one sent a frame earlier (the link keeps its order).
    for r in range(n):
        if mode == JITTER_FIXED:
            arrival = float(base + fixed_delay)
        else:
            if mode == JITTER_MEAN:
                arrival = math.ceil(delay_sub + 0.5 * jitter_sub)
            else:
                arrival = math.ceil(uniforms[r] * jitter_sub + delay_sub)
            arrival += base
            arrival = max(arrival, eff[previous, r])
        eff[slot, r] = arrival
    issue[slot] = frame
    # Schedule: at substep t a robot's commands that have arrived are its oldest ones in the ring
    # (arrivals grow with the issue), so the acting one is the newest of those.
    requested = False
    for s in range(substeps):
        t = float(s) + base
        for r in range(n):
            arrived = 0
            for c in range(cap):
                if eff[c, r] <= t:
                    arrived += 1
            row = buf[(arrived + frame - cap) % cap, r]
            for w in range(3):
                value = row[WHEELS + w]
                if clip_wheels:
                    value = min(max(value, -wheel_max), wheel_max)
                setpoints[s, r, w] = value
            kick[s, r] = row[KICK]
            dribble[s, r] = row[DRIBBLE] > 0.0
            if row[KICK] > 0.0 or row[DRIBBLE] > 0.0:
                requested = True
    return requested


@njit(cache=True)
def command_frame(buf, eff, issue, rows, frame, substeps, mode, fixed_delay, uniforms,
                  delay_sub, jitter_sub, clip_wheels, wheel_max, setpoints, kick,
                  dribble):  # pragma: no cover - compiled
    """``CommandLine.push`` then ``schedule`` for frame ``frame``, and the acting rows split up.

    ``buf`` (cap, n, width) the ring of commands, ``eff`` (cap, n) their arrival substeps,
    ``issue`` (cap,) their frames; ``rows`` (n, width) this frame's commands; ``uniforms`` (n,)
    the jitter draws in [0, 1) (``mode == JITTER_DRAWN``). Writes the wheel set-points acting at
    each of the frame's ``substeps`` substeps into ``setpoints`` (S, n, 3), clipped to
    +-``wheel_max`` if ``clip_wheels``, the kick speeds into ``kick`` (S, n) and the dribblers
    into ``dribble`` (S, n, bool). Returns whether any kick speed or dribble value is above 0.
    """
    buf[frame % buf.shape[0]] = rows
    return _push_and_schedule(buf, eff, issue, frame, substeps, mode, fixed_delay, uniforms,
                              delay_sub, jitter_sub, clip_wheels, wheel_max, setpoints, kick,
                              dribble)


@njit(cache=True)
def action_frame(buf, eff, issue, actions, row_map, frame, substeps, mode, fixed_delay,
                 uniforms, delay_sub, jitter_sub, clip_wheels, wheel_max, setpoints, kick,
                 dribble):  # pragma: no cover - compiled
    """``command_frame`` for the rows ``action_rows(actions, row_map)``, written straight into
    the ring."""
    action_rows(actions, row_map, buf[frame % buf.shape[0]])
    return _push_and_schedule(buf, eff, issue, frame, substeps, mode, fixed_delay, uniforms,
                              delay_sub, jitter_sub, clip_wheels, wheel_max, setpoints, kick,
                              dribble)


@njit(cache=True)
def near_requests(body, ball_x, ball_y, near_sq, kick, dribble, out):  # pragma: no cover
    """The robots that ask to kick or dribble (``kick`` (n,) > 0 or ``dribble`` (n,)) with the
    ball's centre within ``sqrt(near_sq)`` of their own (``body``'s x, y columns 0 and 1), in
    index order, into ``out``; returns how many. The others the kicker skips anyway
    (``kicker.BallHandling.act``: the same distance test, the first it makes)."""
    count = 0
    for i in range(kick.shape[0]):
        if kick[i] > 0.0 or dribble[i]:
            dx, dy = ball_x - body[i, 0], ball_y - body[i, 1]
            if not dx * dx + dy * dy > near_sq:
                out[count] = i
                count += 1
    return count


@njit(cache=True)
def camera_frame(state, truth, noise, sigma, noisy, uniforms, dropout, drops, restart, flags,
                 frame_dt):  # pragma: no cover - compiled
    """``Camera.capture`` of ``truth`` (n + 1, 3) (robots' poses, then the ball's x, y, 0) into
    the camera ``state`` (n + 1, 7), and the encoders' speeds over the frame.

    ``noise`` (n + 1, 3) standard normal draws (used if ``noisy``) scaled by ``sigma``;
    ``uniforms`` (n + 1,) draws in [0, 1) (used if ``drops``): an object is seen if its draw is
    at least its ``dropout``. ``restart`` (n + 1, bool) marks objects placed by hand (their next
    detection reports velocity 0); ``flags`` (2, bool) holds the camera's "some age is above 0"
    and "some restart is pending" (updated).
    """
    rows = state.shape[0]
    held, pending = flags[0], flags[1]
    # Measurements: truth plus noise, headings wrapped (the truth's are wrapped already).
    meas = np.empty((rows, 3))
    for k in range(rows):
        for a in range(3):
            if noisy:
                meas[k, a] = noise[k, a] * sigma[k, a] + truth[k, a]
            else:
                meas[k, a] = truth[k, a]
        if noisy:
            meas[k, HEADING] = wrap(meas[k, HEADING])
    seen = np.ones(rows, dtype=np.bool_)
    all_seen = True
    if drops:
        for k in range(rows):
            seen[k] = uniforms[k] >= dropout[k]
            all_seen = all_seen and seen[k]
    still_pending = False
    delta = np.empty(3)
    for k in range(rows):
        # Velocity from the last detection to this one, over the frames between them.
        for a in range(3):
            delta[a] = meas[k, a] - state[k, a]
        delta[HEADING] = wrap(delta[HEADING])
        if held:
            span = (state[k, AGE] + 1.0) * frame_dt
            for a in range(3):
                delta[a] = delta[a] / span
        else:
            inverse_dt = 1.0 / frame_dt
            for a in range(3):
                delta[a] = delta[a] * inverse_dt
        if pending and restart[k]:
            if seen[k]:
                delta[:] = 0.0  # a new track
                restart[k] = False
            else:
                still_pending = True
        if seen[k]:
            for a in range(3):
                state[k, 3 + a] = delta[a]
                state[k, a] = meas[k, a]
            state[k, AGE] = 0.0
        else:
            state[k, AGE] += 1.0
    flags[0] = not all_seen
    flags[1] = still_pending


@njit(cache=True)
def encoder_speeds(ticks, previous_ticks, speeds, tick_speed):  # pragma: no cover - compiled
    """``speeds`` (n, 3) = (``ticks`` - ``previous_ticks``) x ``tick_speed``: each wheel's
    encoder speed over the frame (the tick counts are int64, their difference exact)."""
    for k in range(speeds.shape[0]):
        for i in range(speeds.shape[1]):
            speeds[k, i] = (ticks[k, i] - previous_ticks[k, i]) * tick_speed


# observation_frame's ``parts``: where each part of the observation table starts, and H.
POSE_PART, AGE_PART, ENC_PART, HIST_PART, BALL_PART, LOCAL_PART, TIME_PART, HISTORY = range(8)
# observation_frame's ``scale``: the reciprocal scales, then the scales the ball is divided by.
INV_X, INV_Y, INV_SPEED, INV_ANGULAR, INV_WHEEL, HALF_X, HALF_Y, MAX_SPEED = range(8)
AGE_SCALE = 10.0  # observation.AGE_SCALE: frames of camera age that map to 1.0
OBS_BOUND = 2.0  # observation.OBS_BOUND


@njit(cache=True)
def observation_frame(state, sin, cos, wheel_speeds, buf, frame, time_left, parts, scale,
                      table, index, out):  # pragma: no cover - compiled
    """``SoccerObservation.build``: every value any robot sees, once per team view, into
    ``table`` (2, size) (row 0 blue's view, row 1 yellow's: the world turned by pi), clipped
    to +-OBS_BOUND, then each robot's observation gathered from it, ``out[i, j] =
    float32(table.flat[index[i, j]])``.

    ``state`` (n + 1, 7) the camera report (robots, then the ball: x, y, heading, vx, vy,
    omega, age), ``sin``/``cos`` (n,) of the robots' reported headings, ``wheel_speeds`` (n, 3)
    rad/s, ``buf`` (cap, n, >= 3) the command line's ring (``CommandLine.ring``), whose H
    newest commands before frame ``frame`` give the normalised actions (columns 0-2), oldest
    first (the ring's slot frame mod cap is the oldest), ``time_left`` in [0, 1].
    """
    n = sin.shape[0]
    cap = buf.shape[0]
    pose, age, enc = parts[POSE_PART], parts[AGE_PART], parts[ENC_PART]
    hist, local, frames = parts[HIST_PART], parts[LOCAL_PART], parts[HISTORY]
    ball_x, ball_y = state[n, 0], state[n, 1]
    for k in range(n):
        # Pose and velocity, normalised; yellow's view flips all but omega.
        row = pose + 7 * k
        table[0, row] = state[k, 0] * scale[INV_X]
        table[0, row + 1] = state[k, 1] * scale[INV_Y]
        table[0, row + 2] = sin[k] * 1.0
        table[0, row + 3] = cos[k] * 1.0
        table[0, row + 4] = state[k, 3] * scale[INV_SPEED]
        table[0, row + 5] = state[k, 4] * scale[INV_SPEED]
        table[0, row + 6] = state[k, 5] * scale[INV_ANGULAR]
        for a in range(6):
            table[1, row + a] = table[0, row + a] * -1.0
        table[1, row + 6] = table[0, row + 6]
        value = min(state[k, AGE], AGE_SCALE) * (1.0 / AGE_SCALE)
        table[0, age + k] = value
        table[1, age + k] = value
        for i in range(3):
            value = wheel_speeds[k, i] * scale[INV_WHEEL]
            table[0, enc + 3 * k + i] = value
            table[1, enc + 3 * k + i] = value
        for h in range(frames):
            slot = (frame + cap - frames + h) % cap
            for a in range(3):
                column = hist + 3 * (frames * k + h) + a
                table[0, column] = buf[slot, k, a]
                table[1, column] = buf[slot, k, a]
        # The ball relative to the robot, in the robot's frame (the same in both views).
        dx, dy = ball_x - state[k, 0], ball_y - state[k, 1]
        first = cos[k] * dx + sin[k] * dy
        second = cos[k] * dy - sin[k] * dx
        table[0, local + 2 * k] = first * scale[INV_X]
        table[0, local + 2 * k + 1] = second * scale[INV_X]
        table[1, local + 2 * k] = table[0, local + 2 * k]
        table[1, local + 2 * k + 1] = table[0, local + 2 * k + 1]
    ball = parts[BALL_PART]
    table[0, ball] = ball_x / scale[HALF_X]
    table[0, ball + 1] = ball_y / scale[HALF_Y]
    table[0, ball + 2] = state[n, 3] / scale[MAX_SPEED]
    table[0, ball + 3] = state[n, 4] / scale[MAX_SPEED]
    table[0, ball + 4] = min(state[n, AGE] / AGE_SCALE, 1.0)
    for a in range(4):
        table[1, ball + a] = -table[0, ball + a]
    table[1, ball + 4] = table[0, ball + 4]
    table[0, parts[TIME_PART]] = time_left
    table[1, parts[TIME_PART]] = time_left
    flat = table.reshape(-1)
    for j in range(flat.shape[0]):
        flat[j] = max(min(flat[j], OBS_BOUND), -OBS_BOUND)
    for i in range(out.shape[0]):
        for j in range(out.shape[1]):
            out[i, j] = np.float32(flat[index[i, j]])


@njit(cache=True)
def own_frame(out, state, sin_h, cos_h, wheel_speeds, buf, frame, robot, history,
              reciprocals):  # pragma: no cover - compiled
    """A single-robot task's observation (single_robot.py): robot ``robot``'s own part written
    at the start of ``out`` (float32; the task's part, after it, already written), then all of
    ``out`` clipped to +-OBS_BOUND.

    The own part (``observation.own_parts``): the camera's x, y (times 1 / half length and
    width), ``sin_h``, ``cos_h`` of its heading, vx, vy (times 1 / top speed), omega (times
    1 / top rate), min(age, AGE_SCALE) / AGE_SCALE; the encoder speeds (times 1 / top wheel
    speed); the normalised actions (columns 0-2) of the ``history`` newest commands in the
    command line's ring ``buf`` (cap, n, width) before frame ``frame``, oldest first (the ring's
    slot frame mod cap is the oldest). ``state`` (7,) the camera report's row, ``reciprocals``
    ``ObservationScales.reciprocals``. Each value is one float64 product, rounded once to
    float32."""
    cap = buf.shape[0]
    out[0] = state[0] * reciprocals[0]
    out[1] = state[1] * reciprocals[1]
    out[2] = sin_h
    out[3] = cos_h
    out[4] = state[3] * reciprocals[2]
    out[5] = state[4] * reciprocals[2]
    out[6] = state[5] * reciprocals[3]
    out[7] = min(state[AGE], AGE_SCALE) * (1.0 / AGE_SCALE)
    for i in range(3):
        out[8 + i] = wheel_speeds[i] * reciprocals[4]
    for h in range(history):
        slot = (frame + cap - history + h) % cap
        for a in range(3):
            out[11 + 3 * h + a] = buf[slot, robot, a]
    bound = np.float32(OBS_BOUND)
    for j in range(out.shape[0]):
        out[j] = max(min(out[j], bound), -bound)


@njit(cache=True)
def waiting_frame(buf, eff, frame, substeps, physics_dt, first, body, kick, dribble, wait,
                  count):  # pragma: no cover - compiled
    """``CommandLine.waiting``, split into its parts: for robots ``first .. first + m - 1``
    (m = ``count``'s length), the commands sent but not acting at the start of frame ``frame``,
    oldest first, in ``R`` fixed rows (R = ``wait``'s second axis): ``body`` (m, R, 3) body
    velocities, ``kick`` (m, R) speeds, ``dribble`` (m, R) dribblers, ``wait`` (m, R) seconds
    until each acts, ``count`` (m,) the rows in use; the rows from ``count`` on are zero
    commands that never act (``wait`` inf)."""
    cap, rows = buf.shape[0], wait.shape[1]
    start = frame * substeps
    oldest = frame % cap  # the ring's oldest slot, ``rows`` newest ones from cap - rows on
    for m in range(count.shape[0]):
        r = first + m
        # Arrivals grow with the issue (the link keeps its order): the waiting commands are
        # the newest ones, the last ``in_flight`` of the ``rows`` newest slots.
        in_flight = 0
        for j in range(rows):
            if eff[(oldest + cap - rows + j) % cap, r] > start:
                in_flight += 1
        count[m] = in_flight
        for j in range(rows):
            if j < in_flight:
                slot = (oldest + cap - in_flight + j) % cap
                for a in range(3):
                    body[m, j, a] = buf[slot, r, BODY + a]
                kick[m, j] = buf[slot, r, KICK]
                dribble[m, j] = buf[slot, r, DRIBBLE] > 0.0
                wait[m, j] = (eff[slot, r] - start) * physics_dt
            else:
                body[m, j, :] = 0.0
                kick[m, j] = 0.0
                dribble[m, j] = False
                wait[m, j] = np.inf


@njit(cache=True)
def wheel_truth(wheels, radius, tick_scale, ticks, speeds):  # pragma: no cover - compiled
    """Each wheel's cumulative encoder ticks, ``ticks`` (n, 3) int64 = floor(rim travel x
    ``tick_scale`` / r) (``tick_scale`` = dt x ticks per revolution / 2 pi), and its angular
    speed, ``speeds`` (n, 3) = rim speed / r (rad/s), from the drive's wheel state ``wheels``
    (n, traction.N_WHEEL_STATE, 3) and radii ``radius`` (3, n)."""
    for k in range(ticks.shape[0]):
        for i in range(3):
            ticks[k, i] = math.floor(wheels[k, TRAVEL, i] * tick_scale / radius[i, k])
            speeds[k, i] = wheels[k, RIM, i] / radius[i, k]
