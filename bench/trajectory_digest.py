"""A digest of every soccer env's trajectory, to check that a speed change left behaviour bit for
bit the same: run it with two checkouts' interpreters and compare the printed digests.

For each env (the four soccer gym ids and the PettingZoo game, with several settings) it plays
``STEPS`` seeded random actions (and, for one game, robots that chase the ball, so that goals,
kick-offs and balls out happen), resetting at episode ends, and hashes every observation,
reward, termination, truncation and info value (arrays by their bytes, dtypes and shapes;
floats by their exact bits), per env. ``--dump DIR`` also writes the per-step hashes, so that
the first differing step can be found.

    python bench/trajectory_digest.py [--steps 300] [--dump DIR]
"""

from __future__ import annotations

import argparse
import hashlib
import struct
import sys
from pathlib import Path

import numpy as np

STEPS = 300


def _feed(h, value) -> None:
    """Hash ``value`` (nested dicts, lists, tuples, arrays, scalars) into ``h``, with its type."""
    if isinstance(value, dict):
        h.update(b"{")
        for key in sorted(value, key=str):
            h.update(str(key).encode())
            _feed(h, value[key])
        h.update(b"}")
    elif isinstance(value, (list, tuple)):
        h.update(b"[" if isinstance(value, list) else b"(")
        for item in value:
            _feed(h, item)
        h.update(b"]")
    elif isinstance(value, np.ndarray):
        h.update(f"a{value.dtype.str}{value.shape}".encode())
        h.update(np.ascontiguousarray(value).tobytes())
    elif isinstance(value, (bool, np.bool_)):
        h.update(b"T" if value else b"F")
    elif isinstance(value, (int, np.integer)):
        h.update(f"i{type(value).__name__}{int(value)}".encode())
    elif isinstance(value, (float, np.floating)):
        h.update(f"f{type(value).__name__}".encode() + struct.pack("<d", float(value)))
    elif value is None:
        h.update(b"N")
    elif isinstance(value, str):
        h.update(b"s" + value.encode())
    else:
        raise TypeError(f"cannot hash {type(value).__name__}")


def _gym_cases():
    return [
        ("drive", "mavsoccer/OmniDrive-v0", {}),
        ("drive_ideal", "mavsoccer/OmniDrive-v0", {"latency": "ideal", "vision": "ideal"}),
        ("drive_ssl", "mavsoccer/OmniDrive-v0", {"latency": "ssl-2024", "vision": "ssl-2024",
                                                 "physics_hz": 240}),
        ("goto", "mavsoccer/OmniGoTo-v0", {}),
        ("goto_none", "mavsoccer/OmniGoTo-v0", {"variation": "none", "robot_seed": 3}),
        ("navigate", "mavsoccer/OmniNavigate-v0", {}),
        ("soccer_gym_random", "mavsoccer/OmniSoccer5v5-v0", {"opponent": "random"}),
        ("soccer_gym_scripted", "mavsoccer/OmniSoccer5v5-v0", {}),
        ("soccer_gym_shaped", "mavsoccer/OmniSoccer5v5-v0",
         {"opponent": "random", "reward": {"ball_progress": 1.0, "ball_approach": 0.5,
                                           "energy": 0.1, "own_approach": 0.2,
                                           "ball_credit": 0.3, "spacing": 0.1}}),
    ]


def _parallel_cases():
    return [
        ("parallel", {}),
        ("parallel_short", {"match_seconds": 3.0}),
        ("parallel_chase", {"chase": True, "match_seconds": 20.0}),
        ("parallel_ssl_b", {"field": "ssl-b", "latency": "ssl-2024", "vision": "ideal",
                            "end_on_goal": True, "max_cycles": 120}),
        ("parallel_shaped", {"reward": {"ball_progress": 1.0, "ball_approach": 0.5,
                                        "energy": 0.1, "own_approach": 0.2, "ball_credit": 0.3,
                                        "spacing": 0.1}, "robot_seed": 11}),
    ]


def _kick_heavy(rng: np.random.Generator, shape) -> np.ndarray:
    """Random actions in [-1.2, 1.2] (some clipped), kicking and dribbling often."""
    return rng.uniform(-1.2, 1.2, shape).astype(np.float32)


def digest_gym(env_id: str, kwargs: dict, steps: int) -> list[str]:
    import gymnasium as gym

    import mavsoccer.envs  # noqa: F401

    env = gym.make(env_id, **kwargs)
    rng = np.random.default_rng(1)
    hashes = []
    h = hashlib.sha256()
    _feed(h, env.reset(seed=5))
    hashes.append(h.hexdigest())
    episode = 0
    for _ in range(steps):
        h = hashlib.sha256()
        out = env.step(_kick_heavy(rng, env.action_space.shape))
        _feed(h, out)
        if out[2] or out[3]:
            episode += 1
            _feed(h, env.unwrapped.episode_metrics())
            _feed(h, env.reset(seed=5 + episode))
        hashes.append(h.hexdigest())
    env.close()
    return hashes


def _chase(env, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Every robot drives at the ball (from the truth), turns to face the goal it attacks and
    kicks, with noise: the ball goes out and into goals now and then (referee paths)."""
    world = env.game.world
    poses, ball = world.robot_poses, world.ball_position[:2]
    actions = {}
    for i, agent in enumerate(env.agents):
        dx, dy = ball - poses[i, :2]
        c, s = np.cos(poses[i, 2]), np.sin(poses[i, 2])
        fx, fy = c * dx + s * dy, -s * dx + c * dy
        norm = max(float(np.hypot(fx, fy)), 1e-9)
        facing = (0.0 if i < len(env.agents) // 2 else np.pi) - poses[i, 2]
        action = np.array([fx / norm, fy / norm, np.clip(np.sin(facing), -1, 1), 1.0,
                           rng.uniform(-1, 1)], np.float32)
        actions[agent] = action + rng.normal(0.0, 0.2, 5).astype(np.float32)
    return actions


def digest_parallel(kwargs: dict, steps: int) -> list[str]:
    from mavsoccer.envs.soccer import parallel_env

    chase = kwargs.pop("chase", False)
    env = parallel_env(**kwargs)
    rng = np.random.default_rng(2)
    hashes = []
    h = hashlib.sha256()
    _feed(h, env.reset(seed=9))
    _feed(h, env.state())
    hashes.append(h.hexdigest())
    episode = 0
    for _ in range(steps):
        h = hashlib.sha256()
        actions = (_chase(env, rng) if chase
                   else {a: _kick_heavy(rng, (5,)) for a in env.agents})
        out = env.step(actions)
        _feed(h, out)
        _feed(h, env.state())
        if not env.agents:
            episode += 1
            _feed(h, env.reset(seed=9 + episode))
        hashes.append(h.hexdigest())
    env.close()
    return hashes


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=STEPS)
    parser.add_argument("--dump", type=Path)
    parser.add_argument("--only")
    args = parser.parse_args(argv)
    cases = [(name, lambda i=i, k=k: digest_gym(i, k, args.steps))
             for name, i, k in _gym_cases()]
    cases += [(name, lambda k=k: digest_parallel(dict(k), args.steps))
              for name, k in _parallel_cases()]
    for name, run in cases:
        if args.only and args.only not in name:
            continue
        hashes = run()
        total = hashlib.sha256("".join(hashes).encode()).hexdigest()[:16]
        print(f"{name:<22} {total}", flush=True)
        if args.dump:
            args.dump.mkdir(parents=True, exist_ok=True)
            (args.dump / f"{name}.txt").write_text("\n".join(hashes))
    return 0


if __name__ == "__main__":
    sys.exit(main())
