"""Cost of the soccer world's physics substep, and its ratio to pybullet's own floor.

A 5v5 game on the paper's field with every effect on: default robot variation, wheel slip,
firmware ramps, dribblers, kicks, collisions; physics at 120 Hz, 4 substeps per 30 Hz frame.
Each robot chases a point near the ball with a noisy proportional controller, dribbles when
close and kicks now and then, so that robots meet the ball, each other and the walls.

Keys:

* ``soccer_world_substep_us``: one substep of ``SoccerWorld.step_frame`` (frame time / 4).
* ``soccer_floor_substep_us``: the floor -- pybullet stepping the same bodies along the same
  trajectory with one state read (getBasePositionAndOrientation + getBaseVelocity) and one
  velocity write (resetBaseVelocity) per robot per substep, and nothing else. The floor
  replays the robot velocities the world wrote, so that pybullet resolves the same contacts;
  only the ball differs (no rolling resistance, kicks or dribbling in the floor run).
* ``soccer5v5_ratio_to_floor``: world / floor, the median of the ratios of paired world and
  floor blocks (each world block is followed by the floor's replay of it). Target <= 1.3
  (issue 9). ``soccer5v5_ratio_to_floor_best``: the fastest world block over the fastest floor
  block.
* ``soccer5v5_ratio_to_floor_ball_replayed``: the same against a floor that also writes the
  ball's velocity wherever the world wrote it (friction, kicks, dribbling), so that pybullet
  resolves the world's ball contacts too (``soccer_floor_ball_replayed_substep_us``; its
  ``stepSimulation`` alone: ``soccer_stepsimulation_ball_replayed_us``). The world's own
  ``stepSimulation`` still costs more than either floor's: between its steps the world's
  Python and compiled code run, which the floor's tight loop of pybullet calls does not.
* ``soccer_world_step_substep_us``: one ``step_substep`` call (inputs checked every call), and
  ``soccer5v5_ratio_to_floor_step_substep`` its ratio to the floor of its own trajectory
  (``soccer_floor_step_substep_us``; it differs a little from step_frame's).
* ``soccer_world_step_substeps_us``: per substep of ``step_substeps`` (a frame's commands per
  substep, checked once).
* ``soccer_stepsimulation_us``: ``stepSimulation`` alone, along the floor's trajectory.
* ``soccer_world_reset_ms``: one ``reset`` (the world is rebuilt from scratch).
* ``soccer_drive_compile_s``: the first world (built and stepped once) in a fresh process
  with an empty numba cache (numba compiles the drive; once per machine, then cached), and
  ``soccer_drive_cached_first_step_s`` the same with the cache filled (loading it). Both are
  kept out of every rate: the timed blocks follow a warm-up.

Times are the process's CPU time (``time.process_time``), which the other processes of a
shared machine disturb less than the wall clock does. Each time is the fastest of nine timed
blocks (300 frames each); the headline ratio is the paired median.
``bench/run_all.py`` pins the process to one core; run standalone with ``taskset -c 0``.

The world skips pybullet in a substep in which no two bodies can touch (world.py, free
substeps), about 2-4 % of this game's, where the robots crowd the ball; the floor steps every
substep (it replays the velocities of free ones too), with the same keyword calls as the world.

Where the time goes. The world makes fewer pybullet calls per substep than the floor (10
velocity writes, the step, and read back the robots near another body or a wall, about 4 of 10,
and the ball unless it lay still, against the floor's 30 reads and writes); its own work is one
compiled drive step for the team (traction.py), one for which bodies are near
(``traction.near_bodies``), one for the poses, and the Python of the kicker and the dribbler.
The rest of the ratio is in ``stepSimulation`` itself, which costs the world more than the floor
(see the ball-replayed floor above). On a shared machine both times grow with the load, the
world's more: read the paired median with the best-of ratio. """

from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import pybullet as p

from mavsoccer.envs.soccer.drive import body_to_wheel_speeds
from mavsoccer.envs.soccer.field import field_preset, line_up_poses
from mavsoccer.envs.soccer.world import SoccerWorld

SEED = 7
BLOCKS = 9


def _commands(world: SoccerWorld, rng: np.random.Generator, noise: np.ndarray,
              home: np.ndarray):
    """A crude team play: every robot keeps near a point between its home and the ball, the
    robot of each team nearest the ball chases it, faces it, dribbles when near it and kicks
    now and then."""
    poses = world.robot_poses
    ball = world.ball_position[:2]
    n, half = world.n_robots, world.n_per_team
    target = home[:, :2] + 0.5 * (ball - home[:, :2]) + noise
    to_ball = np.hypot(*(ball - poses[:, :2]).T)
    for team in (slice(0, half), slice(half, n)):
        chaser = int(np.argmin(to_ball[team])) + team.start
        target[chaser] = ball
    delta = target - poses[:, :2]
    distance = np.hypot(delta[:, 0], delta[:, 1])
    speed = np.minimum(2.0, 2.0 * distance)[:, None]
    world_v = delta / np.maximum(distance, 1e-6)[:, None] * speed
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    body = np.empty((n, 3))
    body[:, 0] = c * world_v[:, 0] + s * world_v[:, 1]
    body[:, 1] = -s * world_v[:, 0] + c * world_v[:, 1]
    facing = np.arctan2(ball[1] - poses[:, 1], ball[0] - poses[:, 0]) - poses[:, 2]
    body[:, 2] = 3.0 * np.arctan2(np.sin(facing), np.cos(facing))
    setpoints = body_to_wheel_speeds(body, world.robot)
    near = to_ball < 0.3
    kick = np.where(near & (rng.random(n) < 0.05), 4.0, 0.0)
    return setpoints, kick, near


def _scenario(world: SoccerWorld, frames: int, seed: int, record: bool = False,
              mode: str = "frame"):
    """Play ``frames`` frames from the seeded start, commanding through ``step_frame``
    (``mode="frame"``), S ``step_substep`` calls per frame (``"substep"``) or one
    ``step_substeps`` call per frame (``"substeps"``). Returns the CPU seconds spent in the
    world's calls and, with ``record``, the robot velocities written at every substep."""
    rng = np.random.default_rng(seed)
    home = line_up_poses(world.field, world.n_per_team)
    world.reset(rng, home, np.zeros(2))
    spent = 0.0
    written = []
    s = world.substeps_per_frame
    if record:
        world.recorder = []
    for frame in range(frames):
        if frame % 30 == 0:
            noise = rng.normal(0.0, 0.4, (world.n_robots, 2))
        setpoints, kick, dribble = _commands(world, rng, noise, home)
        if mode == "frame":
            start = time.process_time()
            world.step_frame(setpoints, kick, dribble)
        elif mode == "substep":
            start = time.process_time()
            for _ in range(s):
                world.step_substep(setpoints, kick, dribble)
        else:
            many = np.broadcast_to(setpoints, (s, *setpoints.shape))
            kicks = np.broadcast_to(kick, (s, *kick.shape))
            dribbles = np.broadcast_to(dribble, (s, *dribble.shape))
            start = time.process_time()
            world.step_substeps(many, kicks, dribbles)
        spent += time.process_time() - start
    if record:
        for vxs, vys, wzs, ball in world.recorder:
            written.append(([((vx, vy, 0.0), (0.0, 0.0, wz))
                             for vx, vy, wz in zip(vxs, vys, wzs, strict=True)], ball))
        world.recorder = None
    return spent, written


def _floor(world: SoccerWorld, written: list, seed: int, ball: bool = True
           ) -> tuple[float, float]:
    """Replay the written velocities with the floor's calls (with ``ball``, the ball's too, so
    that its contacts are the world's). Returns (seconds for the whole floor loop, seconds
    inside stepSimulation alone, from a second replay)."""
    rng = np.random.default_rng(seed)
    world.reset(rng, line_up_poses(world.field, world.n_per_team), np.zeros(2))
    ids, cid, ball_id = world._robot_ids, world.client_id, world._ball_id
    get_pose, get_velocity = p.getBasePositionAndOrientation, p.getBaseVelocity
    reset_velocity, step = p.resetBaseVelocity, p.stepSimulation
    still = (0.0, 0.0, 0.0)
    start = time.process_time()
    for velocities, ball_velocity in written:
        states = []
        for body in ids:
            pose = get_pose(body, physicsClientId=cid)
            velocity = get_velocity(body, physicsClientId=cid)
            states.append((pose, velocity))
        for body, (linear, angular) in zip(ids, velocities, strict=True):
            reset_velocity(body, linear, angular, physicsClientId=cid)
        if ball and ball_velocity is not None:
            reset_velocity(ball_id, ball_velocity, still, physicsClientId=cid)
        step(physicsClientId=cid)
    floor = time.process_time() - start
    world.reset(rng, line_up_poses(world.field, world.n_per_team), np.zeros(2))
    stepping = 0.0
    for velocities, ball_velocity in written:
        for body, (linear, angular) in zip(ids, velocities, strict=True):
            reset_velocity(body, linear, angular, physicsClientId=cid)
        if ball and ball_velocity is not None:
            reset_velocity(ball_id, ball_velocity, still, physicsClientId=cid)
        start = time.process_time()
        step(physicsClientId=cid)
        stepping += time.process_time() - start
    return floor, stepping


_FIRST_STEP = """
import time
import numpy as np
from mavsoccer.envs.soccer.field import field_preset
from mavsoccer.envs.soccer.world import SoccerWorld
start = time.perf_counter()
world = SoccerWorld(field_preset("paper"))
world.step_substep(np.zeros((world.n_robots, 3)))
print(time.perf_counter() - start)
"""


def first_step_seconds(cache_dir: str) -> float:
    """Seconds of a fresh process's first world, built and stepped once, with numba's cache in
    ``cache_dir``."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    out = subprocess.run([sys.executable, "-c", _FIRST_STEP], capture_output=True, text=True,
                         env=env, timeout=600, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def run(quick: bool = False) -> dict[str, float]:
    frames = 60 if quick else 300
    world = SoccerWorld(field_preset("paper"), n_per_team=5)
    try:
        substeps = frames * world.substeps_per_frame
        _scenario(world, 30, SEED)  # warm-up
        times: dict[str, list[float]] = {}
        for mode in ("frame", "substep", "substeps"):
            _, written = _scenario(world, frames, SEED, record=True, mode=mode)
            for _ in range(BLOCKS):
                spent, _ = _scenario(world, frames, SEED, mode=mode)
                times.setdefault(mode, []).append(spent / substeps * 1e6)
                if mode == "substeps":
                    continue  # the same trajectory as "substep"
                floor, stepping = _floor(world, written, SEED, ball=False)
                times.setdefault(f"floor_{mode}", []).append(floor / substeps * 1e6)
                times.setdefault(f"stepping_{mode}", []).append(stepping / substeps * 1e6)
                if mode == "frame":
                    floor, stepping = _floor(world, written, SEED, ball=True)
                    times.setdefault("floor_ball", []).append(floor / substeps * 1e6)
                    times.setdefault("stepping_ball", []).append(stepping / substeps * 1e6)
        reset_ms = []
        for _ in range(BLOCKS):
            start = time.process_time()
            for _ in range(10):
                world.reset(np.random.default_rng(SEED),
                            line_up_poses(world.field, world.n_per_team), np.zeros(2))
            reset_ms.append((time.process_time() - start) / 10 * 1e3)
        best = {key: float(np.min(value)) for key, value in times.items()}
        paired = np.array(times["frame"]) / np.array(times["floor_frame"])
        paired_ball = np.array(times["frame"]) / np.array(times["floor_ball"])
        with tempfile.TemporaryDirectory() as cache:
            compile_s = first_step_seconds(cache)
            cached_s = first_step_seconds(cache)
        return {
            "soccer5v5_ratio_to_floor": float(np.median(paired)),
            "soccer5v5_ratio_to_floor_best": best["frame"] / best["floor_frame"],
            "soccer5v5_ratio_to_floor_ball_replayed": float(np.median(paired_ball)),
            "soccer_floor_ball_replayed_substep_us": best["floor_ball"],
            "soccer_stepsimulation_ball_replayed_us": best["stepping_ball"],
            "soccer_drive_compile_s": compile_s,
            "soccer_drive_cached_first_step_s": cached_s,
            "soccer_world_substep_us": best["frame"],
            "soccer_floor_substep_us": best["floor_frame"],
            "soccer_stepsimulation_us": best["stepping_frame"],
            "soccer_world_step_substep_us": best["substep"],
            "soccer_floor_step_substep_us": best["floor_substep"],
            "soccer5v5_ratio_to_floor_step_substep": best["substep"] / best["floor_substep"],
            "soccer_world_step_substeps_us": best["substeps"],
            "soccer_world_reset_ms": float(np.min(reset_ms)),
            "soccer_world_frames_per_s": 1e6 / (best["frame"] * world.substeps_per_frame),
        }
    finally:
        world.close()


if __name__ == "__main__":
    for key, value in run().items():
        print(f"{key:<36} {value:.4g}" if math.isfinite(value) else f"{key:<36} {value}")
