"""MAVWaypoint-v0 speed: simulated seconds per wall-clock second, side by side with PyFlyt, and
where the time of a physics step goes.

- ``mav_sim_seconds_per_s``: the single env (compiled engine), EKF and sensors on, light wind,
  attitude mode, the guidance baseline choosing the actions; only ``env.step`` is timed (the
  agent's time is ``mav_guidance_us_per_agent_step``). ``mav_reference_sim_seconds_per_s`` is
  the same flight on the pure-Python engine (``engine="reference"``, the code before the
  compiled loop), measured in the same run.
- ``mav_vec64_sim_seconds_per_s``: the batched VectorEnv at N = 64, all aircraft's simulated
  seconds summed, actions drawn ahead from a pool as the peer harness does.
- ``mav_pyflyt_sim_seconds_per_s``: PyFlyt's ``Fixedwing-Waypoints-v3`` by
  /work/shared/peers/peer_rates.py in the peers' interpreter, alternated with ours on the same
  core; ``mav_speedup_vs_pyflyt`` and ``mav_vec64_speedup_vs_pyflyt`` are the ratios.
- The split per physics step: each compiled stage timed alone in a compiled loop on a state
  from a real flight — dynamics (gusts, air data, forces, RK4), sensors, estimator (low-pass
  filters, both EKFs' propagation and updates), autopilot — and the rest of the env's step
  (observation, reward, info, Python glue, per physics step) as the difference. The EKF's
  accelerometer update by filterpy and by the compiled code are timed too
  (``mav_filterpy_accel_update_us``, ``mav_compiled_accel_update_us``): the reason the update
  moved into the compiled loop.
Run pinned to one core by bench/run_all.py.
"""

from __future__ import annotations

import os
import subprocess
import time
from pathlib import Path

import numba
import numpy as np

from mavsoccer.baselines.mav_guidance import GuidanceAgent
from mavsoccer.envs.mav import compiled as C
from mavsoccer.envs.mav.vector_env import MAVWaypointVectorEnv
from mavsoccer.envs.mav.waypoint_env import PHYSICS_HZ, MAVWaypointEnv
from mavsoccer.estimators import compiled as E
from mavsoccer.estimators.attitude_ekf import AttitudeEKF

PEER_PYTHON = Path.home() / ".cache/mavsoccer-peers/bin/python"
PEER_SCRIPT = Path("/work/shared/peers/peer_rates.py")
_STAGES = ("dynamics", "sensors", "estimator", "autopilot")


def _fly(env: MAVWaypointEnv, agent: GuidanceAgent, n_steps: int, seed: int):
    """n_steps agent steps from reset(seed) (next seeds after an episode ends)."""
    env_time = agent_time = 0.0
    physics = 0
    obs, info = env.reset(seed=seed)
    agent.reset(seed)
    for _ in range(n_steps):
        t0 = time.perf_counter()
        action = agent.act(obs, info)
        t1 = time.perf_counter()
        obs, _, term, trunc, info = env.step(action)
        t2 = time.perf_counter()
        agent_time += t1 - t0
        env_time += t2 - t1
        physics += env.substeps
        if term or trunc:
            seed += 1
            obs, info = env.reset(seed=seed)
            agent.reset(seed)
    return env_time, agent_time, physics


def _single_rate(engine: str, n_steps: int) -> tuple[float, float]:
    env = MAVWaypointEnv(estimator="ekf", wind="light", control_mode="attitude", engine=engine)
    agent = GuidanceAgent(env)
    _fly(env, agent, 20, seed=99)  # warm-up
    env_time, agent_time, physics = _fly(env, agent, n_steps, seed=0)
    return physics / PHYSICS_HZ / env_time, agent_time / n_steps * 1e6


def _vector_rate(n_envs: int, n_steps: int) -> float:
    env = MAVWaypointVectorEnv(num_envs=n_envs, estimator="ekf", wind="light")
    rng = np.random.default_rng(0)
    pool = rng.uniform(-1, 1, (256, n_envs, 3)).astype(np.float32)
    env.reset(seed=0)
    for k in range(10):
        env.step(pool[k])
    t0 = time.perf_counter()
    for k in range(n_steps):
        env.step(pool[k % 256])
    wall = time.perf_counter() - t0
    return n_envs * n_steps * env.agent_dt / wall


def _pyflyt_rate(seconds: float) -> float | None:
    if not (PEER_PYTHON.exists() and PEER_SCRIPT.exists()):
        return None
    out = subprocess.run([str(PEER_PYTHON), str(PEER_SCRIPT), "pyflyt", str(seconds)],
                         capture_output=True, text=True, check=False)
    try:
        return float(out.stdout.strip().splitlines()[-1])
    except (ValueError, IndexError):
        return None


# --- stage timings, compiled loops -------------------------------------------------------------


@numba.njit(cache=False)
def _time_dynamics(x0, wind, gust0, G, delta, P, n):
    k1 = np.empty(13)
    x = x0.copy()
    g = gust0.copy()
    noise = np.zeros(5)
    for _ in range(n):
        x[:] = x0
        C.gust_step(g, G, noise)
        C.state_derivative(x, delta, wind, P, k1)
        C.rk4_step(x, delta, wind, 0.01, P, k1)
    return x[0]


@numba.njit(cache=False)
def _time_sensors(x, wind, delta, sens0, S, P, n):
    k1 = np.empty(13)
    y = np.empty(C.N_READING)
    Va, fx, fy, fz = C.state_derivative(x, delta, wind, P, k1)
    sens = sens0.copy()
    noise = np.zeros(8)
    gnoise = np.zeros(5)
    for k in range(n):
        C.sense(x, Va, fx, fy, fz, k1, k, sens, noise, gnoise, S, y)
    return y[0]


@numba.njit(cache=False)
def _time_estimator(mem0, y0, O, n):
    mem = mem0.copy()
    est = np.empty(16)
    y = y0.copy()
    for k in range(n):
        mem[:] = mem0
        y[13] = 1.0 if k % 100 == 0 else 0.0  # a GPS fix once a second, as in flight
        E.observer_update(mem, y, est, O, est)
    return est[0]


@numba.njit(cache=False)
def _time_autopilot(est, A, ap0, n):
    ap = ap0.copy()
    delta = np.empty(4)
    for _ in range(n):
        ap[:] = ap0
        C.autopilot_attitude(0.1, 0.05, 25.0, est, A, ap, delta)
    return delta[0]


@numba.njit(cache=False)
def _time_accel_update(mem0, O, n):
    mem = mem0.copy()
    for _ in range(n):
        mem[:] = mem0
        E._update_accel(mem, 0.5, 0.1, -9.7, 0.01, 0.02, 0.03, 25.0, O)
    return mem[0]


def _timed(fn, *args, n: int) -> float:
    fn(*args, 10)  # compile
    t0 = time.perf_counter()
    fn(*args, n)
    return (time.perf_counter() - t0) / n * 1e6


def _split(n: int) -> dict[str, float]:
    env = MAVWaypointEnv(estimator="ekf", wind="light")
    env.reset(seed=0)
    for _ in range(50):
        env.step(np.array([0.2, 0.05, 0.0]))
    f = env._batch.flight
    y = np.empty(C.N_READING)
    k1 = np.empty(13)
    Va, fx, fy, fz = C.state_derivative(f.x[0], f.delta[0], f.wind[0], f._P, k1)
    C.sense(f.x[0], Va, fx, fy, fz, k1, 1, f.sens[0].copy(), np.zeros(8), np.zeros(5), f._S, y)
    out = {
        "dynamics": _timed(_time_dynamics, f.x[0], f.wind[0], f.gust[0], f._G, f.delta[0], f._P,
                           n=n),
        "sensors": _timed(_time_sensors, f.x[0], f.wind[0], f.delta[0], f.sens[0], f._S, f._P,
                          n=n),
        "estimator": _timed(_time_estimator, f.obmem[0], y, f._O, n=n),
        "autopilot": _timed(_time_autopilot, f.est[0], f._A, f.apmem[0], n=n),
    }
    out["compiled_accel_update"] = _timed(_time_accel_update, f.obmem[0], f._O, n=n)
    ekf = AttitudeEKF(0.01, 0.002)
    m = max(n // 20, 200)
    t0 = time.perf_counter()
    for _ in range(m):
        ekf.x[:] = [[0.1], [0.05]]
        ekf.P[:] = np.eye(2) * 1e-3
        ekf.update_accel((0.5, 0.1, -9.7), 0.01, 0.02, 0.03, 25.0)
    out["filterpy_accel_update"] = (time.perf_counter() - t0) / m * 1e6
    return out


def run(quick: bool = False) -> dict[str, float]:
    n_single = 300 if quick else 3000
    n_ref = 100 if quick else 600
    n_vec = 30 if quick else 300
    peer_seconds = 2.0 if quick else 10.0
    rounds = 1 if quick else 2
    ours, ref, vec, peer, agent_us = [], [], [], [], []
    for _ in range(rounds):  # alternate the peer and ours on the same core
        p = _pyflyt_rate(peer_seconds)
        if p is not None:
            peer.append(p)
        rate, agent = _single_rate("compiled", n_single)
        ours.append(rate)
        agent_us.append(agent)
        vec.append(_vector_rate(64, n_vec))
        ref.append(_single_rate("reference", n_ref)[0])
    out = {
        "mav_sim_seconds_per_s": float(np.mean(ours)),
        "mav_env_steps_per_s": float(np.mean(ours)) * 10.0,
        "mav_us_per_physics_step": 1e6 / (float(np.mean(ours)) * 100.0),
        "mav_reference_sim_seconds_per_s": float(np.mean(ref)),
        "mav_compiled_vs_reference": float(np.mean(ours) / np.mean(ref)),
        "mav_vec64_sim_seconds_per_s": float(np.mean(vec)),
        "mav_vec64_us_per_aircraft_physics_step": 1e6 / (float(np.mean(vec)) * 100.0),
        "mav_guidance_us_per_agent_step": float(np.mean(agent_us)),
    }
    if peer:
        out["mav_pyflyt_sim_seconds_per_s"] = float(np.mean(peer))
        out["mav_speedup_vs_pyflyt"] = out["mav_sim_seconds_per_s"] / float(np.mean(peer))
        out["mav_vec64_speedup_vs_pyflyt"] = out["mav_vec64_sim_seconds_per_s"] / float(
            np.mean(peer))
    split = _split(20_000 if quick else 200_000)
    total = out["mav_us_per_physics_step"]
    for name in _STAGES:
        out[f"mav_split_{name}_us"] = split[name]
        out[f"mav_split_{name}_frac"] = split[name] / total
    rest = total - sum(split[name] for name in _STAGES)
    out["mav_split_observation_us"] = rest  # observation, reward, info, glue, per physics step
    out["mav_split_observation_frac"] = rest / total
    out["mav_filterpy_accel_update_us"] = split["filterpy_accel_update"]
    out["mav_compiled_accel_update_us"] = split["compiled_accel_update"]
    return out


if __name__ == "__main__":  # pragma: no cover
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    for key, value in run().items():
        print(f"{key:<44} {value:.4g}")
