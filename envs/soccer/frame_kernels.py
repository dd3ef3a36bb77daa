"""The per-frame arithmetic of the soccer envs, compiled with numba (``cache=True``: compiled
once per machine on first use, then loaded from the cache; nothing compiles at import).

One agent step runs, besides the physics, a handful of small array computations over every
robot: the command line (``latency.CommandLine``: send the frame's commands with their radio
jitter, find the command acting at each substep), the camera (``vision.Camera``: noisy
measurement, velocity from the last detection, dropouts), the wheel encoders and the
observation table (``observation.SoccerObservation``). As numpy calls each costs a few
microseconds of call overhead for a few dozen numbers; here each is one plain loop, called once
per frame by ``game.SoccerGame`` and the envs.

The kernels compute exactly what the straightforward numpy evaluation computes, operation for
operation (the same IEEE additions, products and quotients in the same order, no fused
multiply-add, Python's float modulo for angle wrapping), so trajectories are bit for bit those
of the numpy code they replaced; the random numbers are drawn by the caller from the env's
generator, in the model's order, and passed in. Transcendental functions (sin, cos, atan2) stay
with numpy, whose SIMD versions may differ from the C library's in the last bit.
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
    "camera_frame",
    "command_frame",
    "encoder_speeds",
    "near_requests",
    "wrap",
]

TWO_PI = 2.0 * math.pi
# How the command line times a command (``command_frame``'s ``mode``): a fixed whole number of
# substeps (no jitter), the mean jitter (no generator), or a jitter drawn per robot.
JITTER_FIXED, JITTER_MEAN, JITTER_DRAWN = 0, 1, 2
# Columns of a command-line row (game.py): wheel set-points, kick speed, dribble.
WHEELS, KICK, DRIBBLE = 8, 11, 12
# Columns of a camera state row (vision.py): x, y, heading, vx, vy, omega, age.
HEADING, AGE = 2, 6


@njit(cache=True)
def wrap(angle: float) -> float:  # pragma: no cover - compiled
    """``vision.wrap_angle`` of one float: (angle + pi) mod 2 pi - pi, the modulo Python's (and
    numba's, and numpy's remainder): the C fmod moved into the divisor's sign."""
    return (angle + math.pi) % TWO_PI - math.pi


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
    buf[slot] = rows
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
