"""Registration: every id makes, the 5v5 game is in PettingZoo's registry, the import is light."""

from __future__ import annotations

import subprocess
import sys

import gymnasium as gym
import pytest

import mavsoccer.envs


@pytest.mark.parametrize("env_id", mavsoccer.envs.ENV_IDS)
def test_every_registered_id_makes_and_resets(env_id):
    env = gym.make(env_id)
    try:
        observation, info = env.reset(seed=0)
        assert env.observation_space.contains(observation)
        assert callable(env.unwrapped.episode_metrics)
    finally:
        env.close()


def test_the_parallel_game_is_in_pettingzoos_registry():
    import pettingzoo

    if not hasattr(pettingzoo, "make"):
        pytest.skip("this PettingZoo has no registry (< 1.27)")
    env = pettingzoo.make("parallel", mavsoccer.envs.PARALLEL_ENV_ID)
    try:
        observations, _ = env.reset(seed=0)
        assert sorted(observations) == sorted(env.possible_agents)
        assert len(env.possible_agents) == 10
    finally:
        env.close()


def test_importing_the_envs_loads_neither_pybullet_nor_torch():
    code = ("import sys, mavsoccer.envs; "
            "print(sorted(m for m in ('pybullet', 'torch', 'stable_baselines3', 'filterpy')"
            " if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                         text=True).stdout.strip()
    assert out == "[]"


def test_the_ids_are_defined_once_and_the_agent_registry_uses_them():
    import mavsoccer.baselines

    assert mavsoccer.envs.ENV_IDS == (
        mavsoccer.envs.MAV_WAYPOINT,
        *mavsoccer.envs.SOCCER_ENV_IDS,
    )
    assert mavsoccer.baselines.ALL_ENVS == mavsoccer.envs.ENV_IDS
    for spec in mavsoccer.baselines.AGENTS.values():
        assert set(spec.env_ids) <= set(mavsoccer.envs.ENV_IDS), spec.name
