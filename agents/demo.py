"""Demos: ``mavsoccer demo`` flies the guidance baseline on a seeded mission and draws the
flight; ``record_match`` films the scripted team against itself (the README's GIF)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from mavsoccer.baselines.mav_guidance import GuidanceAgent
from mavsoccer.baselines.rollout import play_episode
from mavsoccer.envs.mav.render import draw_flight, save_figure
from mavsoccer.envs.mav.waypoint_env import MAVWaypointEnv

__all__ = ["TeamPolicyFn", "fly_demo", "record_match", "record_match_gif"]

# A team's policy in the parallel game: (observations, infos) of its agents -> their actions.
TeamPolicyFn = Callable[[dict[str, np.ndarray], dict[str, dict]], dict[str, np.ndarray]]


def fly_demo(out: Path, seed: int = 0) -> Path:
    """Fly ``MAVWaypoint-v0`` (EKF, light wind, attitude mode) with the guidance baseline from
    ``reset(seed=seed)``; write a PNG of the map (path, waypoints, truth vs estimate), the
    attitude and the altitude to ``out``; return its path."""
    env = MAVWaypointEnv()
    episode = play_episode(env, GuidanceAgent(env), seed)
    m = episode.metrics
    outcome = "completed" if m["completed"] else (episode.final_info["failure"] or "time limit")
    title = (f"seed {seed}: {outcome} in {m['time_s']:.0f} s, cross-track {m['cross_track_m']:.1f}"
             f" m, EKF roll/pitch RMS {m['roll_rms_deg']:.2f}°/{m['pitch_rms_deg']:.2f}°")
    active = None if m["completed"] else env.active
    fig = draw_flight(env.history, env.mission.path, active, title=title, size=(11, 7),
                      dpi=100)
    env.close()
    return save_figure(fig, out)


def record_match_gif(
    path: str | Path,
    blue: Callable[[Any], TeamPolicyFn],
    yellow: Callable[[Any], TeamPolicyFn],
    seconds: float = 8.0,
    seed: int = 0,
    fps: int = 15,
    pixels_per_m: float = 60.0,
    **env_kwargs: Any,
) -> Path:
    """Play the 5v5 parallel env for ``seconds`` from ``reset(seed=seed)`` and write a GIF of it.

    ``blue(env)`` and ``yellow(env)`` build each team's policy on the game itself (its config,
    layout and spaces): the policy receives its own agents' observation and info dicts and
    returns their actions (e.g. ``ScriptedTeamAgent.act_parallel``). Frames are kept every
    ``30 / fps`` steps; Pillow (a matplotlib dependency) writes the file.
    """
    from PIL import Image

    from mavsoccer.envs.soccer.parallel import SoccerParallelEnv

    env = SoccerParallelEnv(render_mode="rgb_array", render_pixels_per_m=pixels_per_m,
                            **env_kwargs)
    try:
        m = env.config.n_per_team
        teams = ((env.possible_agents[:m], blue(env)), (env.possible_agents[m:], yellow(env)))
        observations, infos = env.reset(seed=seed)
        every = max(int(round(env.metadata["render_fps"] / fps)), 1)
        frames = []
        steps = int(round(seconds * env.metadata["render_fps"]))
        for step in range(steps):
            if step % every == 0:
                frames.append(Image.fromarray(env.render()))
            actions = {}
            for agents, policy in teams:
                team_actions = policy({a: observations[a] for a in agents},
                                      {a: infos[a] for a in agents})
                actions.update({a: team_actions[a] for a in agents})
            observations, _, _, _, infos = env.step(actions)
            if not env.agents:
                break
    finally:
        env.close()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # A shared palette keeps the file small; the field colours are few.
    palette = frames[0].quantize(colors=32, method=Image.Quantize.MEDIANCUT)
    quantised = [f.quantize(palette=palette, dither=Image.Dither.NONE) for f in frames]
    quantised[0].save(path, save_all=True, append_images=quantised[1:],
                      duration=int(1000 / fps), loop=0, optimize=True)
    return path


def record_match(out: Path, seconds: float = 12.0, seed: int = 0) -> Path:
    """A GIF of ``seconds`` of the 5v5 game, the scripted team on both sides."""
    from mavsoccer.baselines.scripted_team import ScriptedTeamAgent

    def scripted(team_seed: int) -> Callable[[Any], TeamPolicyFn]:
        def build(env: Any) -> TeamPolicyFn:
            team = ScriptedTeamAgent(env)
            team.reset(seed=team_seed)
            return team.act_parallel

        return build

    return record_match_gif(out, scripted(seed), scripted(seed + 1), seconds=seconds, seed=seed)
