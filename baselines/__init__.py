"""Hand-built agents: the chapters' own methods and the naive agents they improve on.

Every entry is registered here by name with the env ids it can play, so that
``mavsoccer evaluate ENV --agent NAME`` and the leaderboard find it. Entry points are strings;
a baseline's module loads only when the agent is made.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any

from mavsoccer.baselines.base import Agent, AsOpponent, IdleAgent, RandomAgent
from mavsoccer.envs import MAV_WAYPOINT as MAV
from mavsoccer.envs import OMNI_DRIVE as DRIVE
from mavsoccer.envs import OMNI_GOTO as GOTO
from mavsoccer.envs import OMNI_NAVIGATE as NAVIGATE
from mavsoccer.envs import OMNI_SOCCER_5V5 as SOCCER

__all__ = ["AGENTS", "Agent", "AgentSpec", "AsOpponent", "IdleAgent", "RandomAgent",
           "agents_for_env", "make_agent"]

ALL_ENVS = (MAV, DRIVE, GOTO, NAVIGATE, SOCCER)


@dataclass(frozen=True)
class AgentSpec:
    """A named agent: ``entry_point`` is ``"module:callable"``; the callable takes the env."""

    name: str
    entry_point: str
    env_ids: tuple[str, ...]
    description: str
    kind: str = "hand-built"  # the leaderboard's entry kind (agents/zoo.py Provenance)


_SPECS = (
    AgentSpec("random", "mavsoccer.baselines.base:RandomAgent", ALL_ENVS,
              "uniform random actions"),
    AgentSpec("idle", "mavsoccer.baselines.base:IdleAgent", (SOCCER,),
              "a team that stands still"),
    AgentSpec("guidance", "mavsoccer.baselines.mav_guidance:GuidanceAgent", (MAV,),
              "fillet path manager + vector-field follower + autopilot, on the estimate"),
    AgentSpec("naive_drive", "mavsoccer.baselines.naive:NaiveDriveAgent", (DRIVE,),
              "inverse kinematics only"),
    AgentSpec("som", "mavsoccer.baselines.som:SOMDriveAgent", (DRIVE,),
              "Kohonen-map slip compensation (Pruter et al. Sect. 2)"),
    AgentSpec("naive_goto", "mavsoccer.baselines.naive:NaiveGoToAgent", (GOTO,),
              "position controller that trusts the delayed pose"),
    AgentSpec("odometry_goto", "mavsoccer.baselines.latency:OdometryGoToAgent", (GOTO,),
              "position controller on the wheel-odometry dead-reckoned pose"),
    AgentSpec("mlp_goto", "mavsoccer.baselines.mlp_training:MLPGoToAgent", (GOTO,),
              "position controller on the MLP-predicted pose (Pruter et al. Sect. 3)"),
    AgentSpec("straight_navigate", "mavsoccer.baselines.naive:StraightNavigateAgent", (NAVIGATE,),
              "drive straight at the goal"),
    AgentSpec("potential_navigate", "mavsoccer.baselines.potential_field:PotentialNavigateAgent",
              (NAVIGATE,), "attractive/repulsive potential field"),
    AgentSpec("ga_navigate", "mavsoccer.baselines.ga_planner:GANavigateAgent", (NAVIGATE,),
              "genetic-algorithm path planner (Pruter et al. Sect. 5)"),
    AgentSpec("scripted_team", "mavsoccer.baselines.scripted_team:ScriptedTeamAgent", (SOCCER,),
              "goalie, defenders, attackers on GA planner + predictor + SOM"),
)

AGENTS: dict[str, AgentSpec] = {spec.name: spec for spec in _SPECS}


def _load(entry_point: str) -> Any:
    module_name, _, attr = entry_point.partition(":")
    return getattr(importlib.import_module(module_name), attr)


def make_agent(name: str, env: Any, **kwargs: Any) -> Agent:
    """Build the registered agent ``name`` for ``env`` (a Gymnasium env, wrapped or not)."""
    if name not in AGENTS:
        known = ", ".join(sorted(AGENTS))
        raise ValueError(f"unknown agent {name!r}; registered agents: {known}")
    return _load(AGENTS[name].entry_point)(env, **kwargs)


def agents_for_env(env_id: str) -> list[str]:
    """Names of the registered agents that can play ``env_id``."""
    return [name for name, spec in AGENTS.items() if env_id in spec.env_ids]
