"""The OmniGoTo agents on the pose predictors (Pruter et al. 2007, Sects. 3.3, 4.1)."""

from __future__ import annotations

import numpy as np

from mavsoccer.baselines import make_agent
from mavsoccer.baselines.latency import OdometryGoToAgent
from mavsoccer.baselines.mlp_training import MLPGoToAgent
from mavsoccer.baselines.naive import NaiveGoToAgent


def test_predicting_goto_agents_cut_the_overshoot_of_the_naive_one(goto_env, play):
    # The MLP agent's overshoot is bimodal (none on most seeds, 6 to 26 cm on about a third of
    # them), so a 4-seed mean is a poor estimate: 8 seeds.
    seeds = tuple(range(1_000_000, 1_000_008))
    agents = {"naive": NaiveGoToAgent(goto_env), "odometry": OdometryGoToAgent(goto_env),
              "mlp": MLPGoToAgent(goto_env)}
    results = {name: [play(goto_env, agent, s) for s in seeds] for name, agent in agents.items()}
    overshoot = {k: np.mean([m["overshoot_m"] for m in v]) for k, v in results.items()}
    settle = {k: np.mean([m["settle_time_s"] for m in v]) for k, v in results.items()}
    assert overshoot["naive"] > 0.15  # the stopping problem
    for name in ("odometry", "mlp"):
        assert all(m["settled"] == 1.0 for m in results[name])
        assert overshoot[name] < 0.35 * overshoot["naive"], overshoot
        assert settle[name] < settle["naive"], settle


def test_registered_latency_agents_act_in_the_action_space(goto_env):
    for name in ("odometry_goto", "mlp_goto"):
        kwargs = {"episodes": 3} if name == "mlp_goto" else {}
        agent = make_agent(name, goto_env, **kwargs)
        obs, info = goto_env.reset(seed=5)
        agent.reset(5)
        action = agent.act(obs, {k: v for k, v in info.items() if k != "truth"})
        assert goto_env.action_space.contains(action)
