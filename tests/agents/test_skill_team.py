"""The hybrid skill team: its skills, its 5 Hz decision process and its checkpoint player."""

from __future__ import annotations

import numpy as np
import pytest

from mavsoccer.agents.policy_agent import SkillTeamPlayer
from mavsoccer.agents.round_robin import match_env
from mavsoccer.agents.skill_team import FRAMES_PER_DECISION, SkillTeamWrapper
from mavsoccer.baselines import make_agent
from mavsoccer.baselines.team_skills import KEEP, MARK, SKILLS, SkillTeamAgent
from mavsoccer.envs import OMNI_SOCCER_5V5


def _scripted_env(seconds: float = 2.0):
    return match_env(lambda env: make_agent("scripted_team", env), "blue", match_seconds=seconds)


def _play(agent, env, seed: int, frames: int) -> list[np.ndarray]:
    obs, info = env.reset(seed=seed)
    agent.reset(seed=seed)
    actions = []
    for _ in range(frames):
        action = agent.act(obs, info)
        actions.append(action)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    return actions


def test_all_scripted_skills_play_the_scripted_team_exactly() -> None:
    env = _scripted_env()
    try:
        reference = _play(make_agent("scripted_team", env), env, seed=11, frames=45)
        skilled = _play(SkillTeamAgent(env), env, seed=11, frames=45)
    finally:
        env.close()
    assert len(reference) == len(skilled) == 45
    for a, b in zip(reference, skilled, strict=True):
        np.testing.assert_array_equal(a, b)


def test_keep_sends_every_robot_to_the_own_goal_line_and_mark_to_the_opponents() -> None:
    env = _scripted_env()
    try:
        agent = SkillTeamAgent(env, skills=[KEEP] * 5)
        _play(agent, env, seed=3, frames=2)
        half_l = env.unwrapped.config.field.length / 2
        assert np.all(agent._targets[:, 0] < -half_l + 0.4)  # on the own goal line
        assert agent.roles == ["keep"] * 5
        agent.set_skills([MARK] * 5)
        _play(agent, env, seed=3, frames=2)
        gaps = np.hypot(*(agent._targets[:, None, :] - agent._targets[None, :, :]).T)
        assert np.all(gaps[~np.eye(5, dtype=bool)] > 0.05)  # five different opponents marked
    finally:
        env.close()


def test_bad_skills_are_refused() -> None:
    env = _scripted_env()
    try:
        agent = SkillTeamAgent(env)
        with pytest.raises(ValueError, match="skills must be 5"):
            agent.set_skills([0, 1, 2])
        with pytest.raises(ValueError, match="skills must be 5"):
            agent.set_skills([0, 0, 0, 0, len(SKILLS)])
    finally:
        env.close()


def _wrapper(seconds: float = 2.0) -> SkillTeamWrapper:
    import gymnasium as gym

    return SkillTeamWrapper(gym.make(OMNI_SOCCER_5V5, match_seconds=seconds))


def test_the_wrapper_decides_at_5_hz_and_a_zero_action_is_the_scripted_team() -> None:
    env = _wrapper()
    try:
        obs, _ = env.reset(seed=5)
        assert env.observation_space.contains(obs)
        assert env.action_space.shape == (5 * len(SKILLS),)
        steps = 0
        while True:
            obs, reward, terminated, truncated, info = env.step(np.zeros(30, np.float32))
            assert np.all(np.isfinite(obs)) and env.observation_space.contains(obs)
            steps += 1
            if terminated or truncated:
                break
            assert list(env.agent.skills) == [0] * 5
        # a 2 s match of 60 frames is 10 decisions of 6 frames
        assert steps == int(2.0 * 30) // FRAMES_PER_DECISION
        with pytest.raises(ValueError, match="not finite"):
            env.reset(seed=5)
            env.step(np.full(30, np.nan, np.float32))
    finally:
        env.close()


@pytest.mark.parametrize("hybrid", ["skill_team", "skill_formation"])
def test_the_player_of_a_checkpoint_plays_as_trained(tmp_path, hybrid: str) -> None:
    """A skill-team checkpoint loads into the leaderboard's player, with its hybrid's action
    (skill scores, or a formation); with the policy's weights zeroed its deterministic action is
    0 (every score 0; every formation equally likely, the first taken), so it plays the scripted
    team exactly."""
    import gymnasium as gym
    import torch
    from stable_baselines3 import PPO

    from mavsoccer.agents.checkpoints import save_checkpoint
    from mavsoccer.agents.policy_agent import checkpoint_agent

    wrapper = SkillTeamWrapper(gym.make(OMNI_SOCCER_5V5, match_seconds=2.0), name=hybrid)
    model = PPO("MlpPolicy", wrapper, n_steps=16, batch_size=16, device="cpu")
    with torch.no_grad():
        for p in model.policy.action_net.parameters():
            p.zero_()
    path = save_checkpoint(model, tmp_path / "model.zip", "ppo", "MlpPolicy", {}, None,
                           {"env_id": OMNI_SOCCER_5V5, "hybrid": hybrid,
                            "base": "scripted_team", "algo": "ppo"})
    wrapper.close()
    env = _scripted_env()
    try:
        player = checkpoint_agent(env, path)
        assert isinstance(player, SkillTeamPlayer)
        assert player.chooser.action_space == wrapper.action_space
        reference = _play(make_agent("scripted_team", env), env, seed=2, frames=20)
        played = _play(player, env, seed=2, frames=20)
    finally:
        env.close()
    for a, b in zip(reference, played, strict=True):
        np.testing.assert_array_equal(a, b)


def test_a_formation_names_every_robots_skill_and_formation_0_is_the_scripted_team() -> None:
    import gymnasium as gym

    from mavsoccer.agents.skill_team import FORMATIONS

    env = SkillTeamWrapper(gym.make(OMNI_SOCCER_5V5, match_seconds=2.0), name="skill_formation")
    try:
        env.reset(seed=4)
        assert env.action_space == gym.spaces.Discrete(len(FORMATIONS))
        for k, formation in enumerate(FORMATIONS):
            env.step(k)
            assert [SKILLS[i] for i in env.agent.skills] == list(formation)
        env.step(np.int64(0))
        assert list(env.agent.skills) == [0] * 5  # formation 0: the scripted team's rules
        for bad in (len(FORMATIONS), -1, 1.5, float("nan"), [0, 1]):
            with pytest.raises(ValueError, match="a formation is one of"):
                env.step(bad)
    finally:
        env.close()


def test_a_formation_that_does_not_name_five_known_skills_is_refused() -> None:
    from mavsoccer.agents.skill_team import SkillTeamSpec

    with pytest.raises(ValueError, match="a formation names 5"):
        SkillTeamSpec("bad", OMNI_SOCCER_5V5, "scripted_team", formations=(("keep",) * 4,))
    with pytest.raises(ValueError, match="a formation names 5"):
        SkillTeamSpec("bad", OMNI_SOCCER_5V5, "scripted_team",
                      formations=(("keep", "chase", "chase", "chase", "dance"),))


def test_a_formation_checkpoint_refuses_an_env_with_other_actions(tmp_path) -> None:
    import gymnasium as gym
    from stable_baselines3 import PPO

    from mavsoccer.agents.checkpoints import save_checkpoint
    from mavsoccer.agents.policy_agent import PolicyAgent, _Spaces

    wrapper = SkillTeamWrapper(gym.make(OMNI_SOCCER_5V5, match_seconds=2.0),
                               name="skill_formation")
    model = PPO("MlpPolicy", wrapper, n_steps=16, batch_size=16, device="cpu")
    path = save_checkpoint(model, tmp_path / "model.zip", "ppo", "MlpPolicy", {}, None,
                           {"env_id": OMNI_SOCCER_5V5, "hybrid": "skill_formation",
                            "base": "scripted_team", "algo": "ppo"})
    observations = wrapper.observation_space
    wrapper.close()
    choice = PolicyAgent(_Spaces(observations, gym.spaces.Discrete(8)), path).act(
        np.zeros(observations.shape, np.float32), {})
    assert isinstance(choice, int) and 0 <= choice < 8
    for other in (gym.spaces.Discrete(7), gym.spaces.Box(-1.0, 1.0, (8,), np.float32)):
        with pytest.raises(ValueError, match="play it with policy_agent.checkpoint_agent"):
            PolicyAgent(_Spaces(observations, other), path)
