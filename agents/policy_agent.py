"""A trained checkpoint as a leaderboard agent (the same ``reset``/``act`` as the baselines).

``checkpoint_agent`` is what plays a checkpoint: a ``PolicyAgent``, or for a hybrid's checkpoint
(its metadata names a ``hybrids.HYBRIDS`` spec) the ``ResidualAgent`` around the spec's baseline
whose residual is the checkpoint's policy (normaliser included) on the observation it was
trained on, ``ResidualWrapper(env, shaping=False)``'s; for a skill team's
(``skill_team.SKILL_TEAMS``) the ``SkillTeamPlayer``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from mavsoccer.agents.checkpoints import Checkpoint, load_checkpoint

__all__ = ["HybridPolicyAgent", "PolicyAgent", "SkillTeamPlayer", "checkpoint_agent"]


class PolicyAgent:
    """Deterministic actions of a checkpoint's policy.

    A policy trained per robot (the shared team policy of 5v5) also plays a gym env whose
    observation and action are the concatenation of ``k`` robots' (``OmniSoccer5v5-v0``): the
    observation is split into ``k`` rows, the policy acts on all rows as one batch and the actions
    are concatenated again. A team policy trained on extra features (checkpoint metadata
    ``observation_features``, ``team_features.FEATURE_SETS``) gets them appended to each row,
    from the row and the robot's slot, before its normaliser.
    """

    def __init__(self, env: gym.Env, checkpoint: Checkpoint | Path | str,
                 deterministic: bool = True) -> None:
        self.checkpoint = checkpoint if isinstance(checkpoint, Checkpoint) else load_checkpoint(
            checkpoint
        )
        self.deterministic = deterministic
        obs_shape = self.checkpoint.observation_space.shape
        act_shape = self.checkpoint.action_space.shape
        env_obs = env.observation_space.shape
        env_act = env.action_space.shape
        # A choice among options (a skill team's formation) plays only the env it was trained
        # on: the same observation and the same choices.
        self.discrete = isinstance(self.checkpoint.action_space, gym.spaces.Discrete)
        if len(obs_shape) != 1 or len(env_obs) != 1 or (
                not self.discrete and (len(act_shape) != 1 or len(env_act) != 1)):
            raise ValueError("PolicyAgent supports flat Box observations and flat Box or "
                             "Discrete actions only")
        hybrid = self.checkpoint.meta.get("hybrid")
        self.features = None
        feature_set = self.checkpoint.meta.get("observation_features", "none")
        if feature_set != "none":
            from mavsoccer.agents.team_features import feature_transform

            self.features = feature_transform(feature_set, env)
            obs_shape = (obs_shape[0] - self.features.width_change,)
        if env_obs == obs_shape and (env.action_space == self.checkpoint.action_space
                                     if self.discrete else env_act == act_shape):
            self.robots = 0  # plays the env as trained
        elif hybrid:
            raise ValueError(f"checkpoint {self.checkpoint.path} is the policy of hybrid "
                             f"{hybrid!r} and plays on its own spaces: play it with "
                             f"policy_agent.checkpoint_agent")
        elif not self.discrete and env_obs[0] % obs_shape[0] == 0 and (
            env_act[0] == env_obs[0] // obs_shape[0] * act_shape[0]
        ):
            self.robots = env_obs[0] // obs_shape[0]
        else:
            raise ValueError(
                f"checkpoint {self.checkpoint.path} was trained on observations {obs_shape} and "
                f"actions {self.checkpoint.action_space}; this env has {env_obs} and "
                f"{env.action_space}"
            )
        if self.features is not None and not self.robots:
            raise ValueError(f"checkpoint {self.checkpoint.path} acts on {feature_set!r} "
                             f"features, which need each robot's slot: it plays a whole team's "
                             f"observation (OmniSoccer5v5-v0), not one robot's")
        self._state: Any = None
        self._episode_start = np.ones((max(self.robots, 1),), dtype=bool)

    def reset(self, seed: int | None = None) -> None:
        self._state = None
        self._episode_start[:] = True

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        obs = np.asarray(observation, dtype=np.float32)
        batch = obs.reshape(self.robots, -1) if self.robots else obs[None, :]
        if self.features is not None:
            batch = self.features(batch, np.arange(len(batch)))
        if self.checkpoint.normalizer is not None:
            batch = self.checkpoint.normalizer(batch)
        policy = self.checkpoint.policy
        if self.checkpoint.recurrent:
            action, self._state = policy.predict(
                batch, state=self._state, episode_start=self._episode_start,
                deterministic=self.deterministic,
            )
            self._episode_start[:] = False
        else:
            action, _ = policy.predict(batch, deterministic=self.deterministic)
        if self.discrete:
            return int(np.asarray(action).reshape(-1)[0])
        return np.asarray(action, dtype=np.float32).reshape(-1)


class _Spaces:
    """What ``PolicyAgent`` reads of an env: its spaces (here the residual policy's)."""

    def __init__(self, observation_space: gym.Space, action_space: gym.Space) -> None:
        self.observation_space = observation_space
        self.action_space = action_space


class HybridPolicyAgent:
    """A hybrid checkpoint as a leaderboard player: ``ResidualAgent`` on the spec's baseline,
    the checkpoint's deterministic policy as the residual."""

    def __init__(self, env: gym.Env, checkpoint: Checkpoint) -> None:
        from mavsoccer.agents.hybrids import ResidualAgent

        self.name = str(checkpoint.meta["hybrid"])
        self.residual = ResidualAgent(env, self.name, self._residual)
        core = self.residual.core
        self.policy = PolicyAgent(_Spaces(core.observation_space, core.action_space), checkpoint)

    def _residual(self, observation: np.ndarray) -> np.ndarray:
        return self.policy.act(observation, {})

    def reset(self, seed: int | None = None) -> None:
        self.residual.reset(seed=seed)
        self.policy.reset(seed=seed)

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        return self.residual.act(observation, info)


class SkillTeamPlayer:
    """A skill-team checkpoint as a team agent of ``OmniSoccer5v5-v0`` (either side, or as an
    opponent): the policy chooses on every sixth frame, the skills act on every frame."""

    def __init__(self, env: gym.Env, checkpoint: Any) -> None:
        from mavsoccer.agents.skill_team import FRAMES_PER_DECISION, SKILL_TEAMS, SkillChooser
        from mavsoccer.baselines.team_skills import SkillTeamAgent

        if not isinstance(checkpoint, Checkpoint):
            checkpoint = load_checkpoint(checkpoint)
        self.frames_per_decision = FRAMES_PER_DECISION
        self.agent = SkillTeamAgent(env)
        self.chooser = SkillChooser(self.agent,
                                    SKILL_TEAMS[checkpoint.meta.get("hybrid", "skill_team")])
        self.policy = PolicyAgent(_Spaces(self.chooser.observation_space,
                                          self.chooser.action_space), checkpoint)
        self._frame = 0

    def reset(self, seed: int | None = None) -> None:
        self.agent.reset(seed=seed)
        self.policy.reset(seed=seed)
        self._frame = 0

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        if self._frame % self.frames_per_decision == 0:
            features = self.chooser.features(self.agent.perceive(info))
            self.agent.set_skills(self.chooser.skills(self.policy.act(features, {})))
        self._frame += 1
        return self.agent.act(observation, info)


def checkpoint_agent(env: gym.Env, checkpoint: Checkpoint | Path | str) -> Any:
    """The player of ``checkpoint`` on ``env``: its policy, or its hybrid around the baseline."""
    if not isinstance(checkpoint, Checkpoint):
        checkpoint = load_checkpoint(checkpoint)
    hybrid = checkpoint.meta.get("hybrid")
    if hybrid:
        from mavsoccer.agents.skill_team import SKILL_TEAMS

        if hybrid in SKILL_TEAMS:
            return SkillTeamPlayer(env, checkpoint)
        return HybridPolicyAgent(env, checkpoint)
    return PolicyAgent(env, checkpoint)
