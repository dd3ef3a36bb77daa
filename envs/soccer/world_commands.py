"""Checking and clipping the commands SoccerWorld steps with (kept apart from world.py).

A wrong shape or a non-finite value raises ValueError naming the argument and the expected
shape; wheel set-points beyond the wheels' top speed and kick speeds outside [0, the kicker's
top speed] are clipped. ``None`` stands for "nobody kicks" and "no dribbler on".
"""

from __future__ import annotations

import math

import numpy as np

_add_reduce = np.add.reduce  # the sum, without np.sum's Python wrapper


def _clip(values: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """min(max(values, low), high) as two ufunc calls (np.clip's wrapper costs more); NaN
    stays NaN."""
    return np.minimum(np.maximum(values, low), high)

__all__ = ["bounds", "check_commands", "requests", "step_requests"]


def bounds(low: float, high: float) -> tuple[np.ndarray, np.ndarray]:
    """Clip bounds for ``check_commands`` (0-d arrays: numpy converts them faster than Python
    floats, to the same values)."""
    return np.array(float(low)), np.array(float(high))


def check_commands(wheel_setpoints, kick_speed, dribble, lead: tuple[int, ...], n: int,
                   wheel_bounds: tuple, kick_bounds: tuple):
    """Commands of shape ``lead + (n, 3)``, ``lead + (n,)``, ``lead + (n,)`` (lead is () for
    one step, (S,) for S steps), the set-points clipped to ``wheel_bounds`` and the kicks to
    ``kick_bounds`` (each ``bounds(low, high)``). Returns (clipped set-points, clipped kicks
    or None, dribble booleans or None); None where the argument is None."""
    setpoints = np.asarray(wheel_setpoints, dtype=np.float64)
    if setpoints.shape != (*lead, n, 3):
        raise ValueError(f"wheel_setpoints must have shape {(*lead, n, 3)}, "
                         f"got {setpoints.shape}")
    clipped = _clip(setpoints, *wheel_bounds)
    if not math.isfinite(_add_reduce(clipped, None)):  # NaN survives the clip; inf does not
        raise ValueError("wheel_setpoints must be finite")
    kick = drib = None
    if kick_speed is not None:
        raw = np.asarray(kick_speed, dtype=np.float64)
        if raw.shape != (*lead, n):
            raise ValueError(f"kick_speed must have shape {(*lead, n)}, got {raw.shape}")
        if not math.isfinite(_add_reduce(raw, None)):
            raise ValueError("kick_speed must be finite")
        kick = _clip(raw, *kick_bounds)
    if dribble is not None:
        raw = np.asarray(dribble)
        if raw.shape != (*lead, n):
            raise ValueError(f"dribble must have shape {(*lead, n)}, got {raw.shape}")
        drib = raw if raw.dtype == np.bool_ else raw.astype(bool)
    return clipped, kick, drib


def requests(kick: np.ndarray | None, drib: np.ndarray | None) -> list | None:
    """(robot, kick speed, dribbler on) for the robots of one step that kick or dribble, or
    None when none does."""
    if kick is None and drib is None:
        return None
    n = (kick if kick is not None else drib).shape[0]
    kicks = kick.tolist() if kick is not None else [0.0] * n
    dribbles = drib.tolist() if drib is not None else [False] * n
    chosen = [(i, k, d) for i, (k, d) in enumerate(zip(kicks, dribbles, strict=True))
              if k > 0.0 or d]
    return chosen or None


def step_requests(kick: np.ndarray | None, drib: np.ndarray | None) -> list | None:
    """``requests`` for each of S steps at once, from kicks (S, n) and dribble (S, n) (either
    None): a list of S entries (each a list, or None when no robot kicks or dribbles in that
    step), or None when none does in any step."""
    if kick is None and drib is None:
        return None
    steps, n = (kick if kick is not None else drib).shape
    kicks = kick.tolist() if kick is not None else [[0.0] * n] * steps
    dribbles = drib.tolist() if drib is not None else [[False] * n] * steps
    return [[(i, k, d) for i, (k, d) in enumerate(zip(ks, ds, strict=True)) if k > 0.0 or d]
            or None for ks, ds in zip(kicks, dribbles, strict=True)]
