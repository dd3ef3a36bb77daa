"""The scripted 5v5 team: its batched planner, its online slip map, and its play from either
side, as the env's opponent and in the PettingZoo game."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import mavsoccer.envs  # noqa: F401  (registers the ids)
from mavsoccer.baselines import AsOpponent, make_agent
from mavsoccer.baselines.ga_planner import GAPlannerConfig, path_costs
from mavsoccer.baselines.scripted_team import (
    OnlineSlipMap,
    ScriptedTeamAgent,
    fit_track_velocity,
)
from mavsoccer.baselines.team_planner import (
    BallPlanner,
    CameraTracks,
    TeamPathPlanner,
    goal_openings,
    lane_clearances,
)
from mavsoccer.envs.soccer.drive import RobotConfig
from mavsoccer.envs.soccer.field import field_preset
from mavsoccer.envs.soccer.parallel import SoccerParallelEnv

SOCCER = "mavsoccer/OmniSoccer5v5-v0"


def test_team_planner_cost_is_the_cores_cost_per_robot() -> None:
    cfg = GAPlannerConfig()
    rng = np.random.default_rng(0)
    planner = TeamPathPlanner(3, cfg, rng)
    starts, goals = rng.uniform(-2, 2, (3, 2)), rng.uniform(-2, 2, (3, 2))
    obstacles = rng.uniform(-2, 2, (6, 2))
    clearance = rng.choice([0.0, 0.2, 0.35], size=(3, 6))
    pts = rng.uniform(-2, 2, (3, 7, cfg.max_waypoints, 2))
    n_way = rng.integers(0, cfg.max_waypoints + 1, size=(3, 7))
    cost, collides = planner.costs(starts, goals, pts, n_way, obstacles, clearance)
    for b in range(3):
        used = clearance[b] > 0
        expected, _, units = path_costs(starts[b], goals[b], pts[b], n_way[b], obstacles[used],
                                        clearance[b, used], cfg.penalty, cfg.resolution)
        np.testing.assert_allclose(cost[b], expected, rtol=1e-12)
        np.testing.assert_array_equal(collides[b], units.sum(axis=1) > 0)


def test_team_planner_routes_each_robot_around_its_own_obstacles() -> None:
    planner = TeamPathPlanner(2, GAPlannerConfig(), np.random.default_rng(1))
    starts = np.array([[-1.5, 0.0], [-1.5, 1.0]])
    goals = np.array([[1.5, 0.0], [1.5, 1.0]])
    obstacles = np.array([[0.0, 0.0], [0.0, 1.0]])
    clearance = np.array([[0.3, 0.0], [0.0, 0.0]])  # robot 1 ignores both
    for _ in range(40):
        paths = planner.step(starts, goals, obstacles, clearance)
    assert planner.best_free.all()
    around = np.hypot(*np.diff(paths[0], axis=0).T).sum()
    assert 3.0 < around < 3.3
    np.testing.assert_allclose(paths[1], [[-1.5, 1.0], [1.5, 1.0]])  # the straight line


def test_online_slip_map_learns_the_inverse_of_a_direction_drift() -> None:
    robot = RobotConfig()
    slip = OnlineSlipMap(robot, 1, eta=0.3)
    drift = math.radians(8.0)
    rotate = np.array([[math.cos(drift), -math.sin(drift)], [math.sin(drift), math.cos(drift)]])

    def driven(direction: float) -> np.ndarray:
        command = slip.body_command(0, direction, 1.0, 0.0, 0.0)
        return np.array([*(rotate @ command[0:2]), command[2]]), command

    # Untrained: the naive command, exactly.
    np.testing.assert_allclose(slip.body_command(0, 0.3, 1.2, 0.5, 0.1),
                               [1.2 * math.cos(0.2), 1.2 * math.sin(0.2), 0.5], atol=1e-12)
    errors_before = []
    for direction in np.linspace(0, 2 * math.pi, 24, endpoint=False):
        moved, _ = driven(direction)
        errors_before.append(abs(math.remainder(math.atan2(moved[1], moved[0]) - direction,
                                                2 * math.pi)))
    for _ in range(15):
        for direction in np.linspace(0, 2 * math.pi, 64, endpoint=False):
            moved, command = driven(direction)
            assert slip.learn(0, command, moved)
    errors_after = []
    for direction in np.linspace(0.05, 2 * math.pi, 24, endpoint=False):
        moved, _ = driven(direction)
        errors_after.append(abs(math.remainder(math.atan2(moved[1], moved[0]) - direction,
                                               2 * math.pi)))
    assert min(errors_before) == pytest.approx(drift)
    assert max(errors_after) < math.radians(1.0)
    # A sample that a contact made (a 45 degree "drift") is refused.
    assert not slip.learn(0, np.array([1.0, 0.0, 0.0]), np.array([0.7, 0.7, 0.0]))


def test_fit_track_velocity_recovers_a_body_velocity() -> None:
    t = np.arange(8) / 30.0
    heading = 0.4 + 0.5 * t
    world = np.array([1.0, -0.5])
    poses = np.stack([0.1 + world[0] * t, 0.2 + world[1] * t, heading], axis=1)
    mid = heading.mean()
    expected = [math.cos(mid) * world[0] + math.sin(mid) * world[1],
                math.cos(mid) * world[1] - math.sin(mid) * world[0], 0.5]
    np.testing.assert_allclose(fit_track_velocity(t, poses), expected, atol=1e-12)


def test_goal_opening_is_the_mouth_seen_past_the_posts_and_past_a_goalkeeper() -> None:
    half_l, mouth, radius, margin = 2.5, 0.35, 0.125, 0.03
    # Straight in front of an empty goal: the fan is the mouth, the ball's margin inside each
    # post, centred on the goal.
    (centre,), (half,) = goal_openings([[1.5, 0.0]], np.zeros((0, 2)), half_l, mouth, radius,
                                       margin, samples=401)
    expected = math.atan2(mouth, 1.0) - math.asin(margin / math.hypot(1.0, mouth))
    assert centre == pytest.approx(0.0, abs=1e-9)
    assert half == pytest.approx(expected, abs=2e-3)
    # A goalkeeper on the goal's middle, 0.25 m out, leaves the two sides; the fan lies on one
    # of them, clear of the keeper's disc and inside the posts.
    keeper = np.array([[2.25, 0.0]])
    (centre,), (half,) = goal_openings([[1.5, 0.0]], keeper, half_l, mouth, radius, margin,
                                       samples=401)
    blocked = math.asin(radius / 0.75)
    assert abs(centre) - half >= blocked - 2e-3
    assert abs(centre) + half <= expected + 2e-3
    # A robot touching the ball's lane to the goal blocks all of it.
    (_,), (half,) = goal_openings([[0.0, 0.0]], [[0.16, 0.0]], half_l, mouth, radius, margin)
    assert half == -1.0


def test_lane_clearance_is_the_distance_to_the_nearest_body() -> None:
    ends = np.array([[1.0, 0.0], [0.0, 1.0]])
    np.testing.assert_allclose(lane_clearances(np.zeros(2), ends, [[0.5, 0.2], [2.0, 0.0]]),
                               [0.2, 0.5], atol=1e-12)
    assert np.all(np.isinf(lane_clearances(np.zeros(2), ends, np.zeros((0, 2)))))


def test_camera_tracks_hold_a_still_ball_still_and_follow_a_kick_within_two_frames() -> None:
    rng = np.random.default_rng(0)
    tracks, dt = CameraTracks(1), 1.0 / 30.0
    still = np.array([0.4, -0.2])
    errors = []
    for k in range(60):
        tracks.push(np.array([k * dt]), still + rng.normal(0.0, 0.003, (1, 2)))
        if k >= 6:
            position, velocity = tracks.estimate(k * dt + 0.213)
            errors.append(float(np.hypot(*(position[0] - still))))
            assert np.all(velocity == 0.0)
    # The camera's frame-to-frame velocity would scatter it by 2.7 cm (0.13 m/s x 213 ms).
    assert max(errors) < 0.005
    # Kicked at 4 m/s: two frames later the track has the new velocity.
    kick = np.array([4.0, 0.0])
    for j in range(1, 4):
        t = (60 + j) * dt
        tracks.push(np.array([t]), (still + kick * j * dt)[None] + rng.normal(0.0, 0.003, (1, 2)))
        _, velocity = tracks.estimate(t)
        if j >= 2:
            assert np.hypot(*(velocity[0] - kick)) < 0.4


def test_ball_planner_shoots_past_the_goalkeeper_and_goes_round_a_robot_in_front() -> None:
    field = field_preset("paper")
    planner = BallPlanner(field, robot_radius=0.09, stage_m=0.19, push_speed=0.6,
                          max_kick_speed=6.5)
    # The idle team's kick-off formation, seen from the attacking side.
    goalkeeper = [2.25, 0.0]
    formation = np.array([goalkeeper, [1.5, 0.5], [1.5, -0.5], [0.75, 0.5], [0.75, -0.5]])
    # Off the goal's middle, 0.54 m from the goalkeeper: a full shot, and every heading inside
    # its tolerance passes the keeper's disc and enters between the posts.
    ball = np.array([1.8, 0.3])
    shot = planner.plan(ball, formation)
    assert shot.kind == "shot" and shot.kick == 1.0
    rel = np.array(goalkeeper) - ball
    to_keeper = math.atan2(rel[1], rel[0])
    assert abs(shot.direction - to_keeper) > math.asin(0.125 / np.hypot(*rel)) + shot.tolerance
    posts = [math.atan2(y - ball[1], 2.5 - ball[0]) for y in (-0.35, 0.35)]
    assert posts[0] < shot.direction - shot.tolerance < shot.direction + shot.tolerance < posts[1]
    # Their kicker 0.16 m in front of the ball on the centre spot: no shot, but a soft kick
    # along a lane that clears it.
    ball = np.zeros(2)
    blockers = np.vstack([formation, [[0.16, 0.0]]])
    advance = planner.plan(ball, blockers)
    assert advance.kind == "advance" and 0.0 < advance.kick < 0.5
    assert lane_clearances(ball, advance.end, blockers)[0] > planner.config.block_radius
    # The plan holds while nothing changes, and is remade once the ball has gone.
    assert planner.keep(advance, ball + 0.01, blockers) is advance
    assert planner.keep(advance, np.array([0.3, 0.3]), blockers) is not advance


class _Guarded(dict):
    """A dict whose ``truth`` raises (and whose ``game`` is guarded too)."""

    def __getitem__(self, key):
        if key == "truth":
            raise AssertionError("the agent read the truth")
        value = super().__getitem__(key)
        return _Guarded(value) if key == "game" else value

    def get(self, key, default=None):
        return self[key] if key in self else default


def _match(side: str, opponent, seed: int, seconds: float = 15.0,
           agent_name: str = "scripted_team") -> dict[str, float]:
    env = gym.make(SOCCER, opponent=opponent, team=side, match_seconds=seconds)
    try:
        agent = make_agent(agent_name, env)
        observation, info = env.reset(seed=seed)
        agent.reset(seed=seed)
        while True:
            action = agent.act(observation, _Guarded(info))
            assert action.shape == (25,) and np.all(np.abs(action) <= 1.0)
            assert np.all(np.isfinite(action))
            observation, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                return env.unwrapped.episode_metrics()
    finally:
        env.close()


@pytest.mark.parametrize("side", ["blue", "yellow"])
def test_team_scores_against_the_idle_team_from_either_side(side: str) -> None:
    result = _match(side, "idle", seed=2)
    assert result["goals_for"] >= 1 and result["goals_against"] == 0


@pytest.mark.parametrize("opponent", ["idle", "random"])
@pytest.mark.parametrize("side", ["blue", "yellow"])
def test_team_wins_every_match_against_idle_and_random_on_four_seeds(side: str,
                                                                      opponent: str) -> None:
    results = {seed: _match(side, opponent, seed=seed, seconds=20.0) for seed in range(4)}
    lost = {seed: (r["goals_for"], r["goals_against"]) for seed, r in results.items()
            if r["goals_for"] <= r["goals_against"]}
    assert not lost, f"not won (for, against) by seed: {lost}"


def test_team_plays_as_the_envs_opponent_and_the_opponent_info_is_complete() -> None:
    probe = gym.make(SOCCER)
    team = ScriptedTeamAgent(probe)
    probe.close()
    seen = []

    class Recording(AsOpponent):
        def act(self, observations, info):
            seen.append(info)
            return super().act(observations, _Guarded(info))

    result = _match("blue", Recording(team), seed=4, agent_name="idle")
    assert result["goals_against"] >= 1 and result["goals_for"] == 0
    first = seen[0]
    assert first["team"] == "yellow"
    np.testing.assert_array_equal(first["own"], np.arange(5, 10))
    assert {"vision", "encoders", "commands_in_flight", "score", "game"} <= set(first)
    assert first["encoders"]["wheel_speeds"].shape == (5, 3)
    assert len(first["commands_in_flight"]) == 5
    assert seen[-1]["score"][0] >= 1  # the opponent's own goals first


def _scene_info(team: str, robots: np.ndarray, ball: np.ndarray) -> dict:
    empty = {"body_velocity": np.zeros((0, 3)), "time_to_act_s": np.zeros(0)}
    own = np.arange(5) if team == "blue" else np.arange(5, 10)
    return {"team": team, "own": own,
            "vision": {"robots": robots, "robot_age_frames": np.full(10, 4), "ball": ball,
                       "ball_age_frames": 4, "time_s": 0.0},
            "encoders": {"wheel_speeds": np.zeros((5, 3))},
            "commands_in_flight": [empty] * 5}


def test_the_same_scene_seen_from_either_side_gives_the_same_plan() -> None:
    env = gym.make(SOCCER)
    try:
        rng = np.random.default_rng(3)
        robots = np.column_stack([rng.uniform(-2.2, 2.2, 10), rng.uniform(-1.8, 1.8, 10),
                                  rng.uniform(-math.pi, math.pi, 10)])
        ball = np.array([0.7, -0.4])
        # The same scene with the teams' places exchanged, turned by pi: yellow now sees what
        # blue saw.
        mirrored = np.vstack([robots[5:], robots[:5]])
        mirrored[:, 0:2] *= -1.0
        mirrored[:, 2] = np.array([math.remainder(h + math.pi, 2 * math.pi)
                                   for h in mirrored[:, 2]])
        obs = np.zeros(5 * env.unwrapped.obs_dim)
        plans = []
        for team, scene, spot in (("blue", robots, ball), ("yellow", mirrored, -ball)):
            agent = ScriptedTeamAgent(env)
            agent.reset(seed=0)
            agent.act(obs, _scene_info(team, scene, spot))
            plans.append((agent._targets.copy(), list(agent.roles), agent.last_poses.copy()))
    finally:
        env.close()
    np.testing.assert_allclose(plans[0][0], plans[1][0], atol=1e-9)
    assert plans[0][1] == plans[1][1] and "chaser" in plans[0][1]
    np.testing.assert_allclose(plans[0][2][:, 0:2], plans[1][2][:, 0:2], atol=1e-9)


def test_two_scripted_teams_play_the_parallel_game() -> None:
    env = SoccerParallelEnv(match_seconds=8.0)
    try:
        blue, yellow = ScriptedTeamAgent(env), ScriptedTeamAgent(env)
        observations, infos = env.reset(seed=5)
        blue.reset(seed=5)
        yellow.reset(seed=6)
        start_ball = infos["blue_0"]["game"]["vision"]["ball"].copy()
        travelled = 0.0
        while env.agents:
            guarded = {name: _Guarded(info) for name, info in infos.items()}
            actions = {**blue.act_parallel(observations, {n: guarded[n] for n in guarded
                                                          if n.startswith("blue")}),
                       **yellow.act_parallel(observations, {n: guarded[n] for n in guarded
                                                            if n.startswith("yellow")})}
            assert set(actions) == set(env.agents)
            observations, _, _, _, infos = env.step(actions)
            if infos:
                ball = infos["blue_0"]["game"]["vision"]["ball"]
                travelled = max(travelled, float(np.hypot(*(ball - start_ball))))
        assert travelled > 0.5  # somebody played the ball
        # The commands each team remembers sending are what the game says is in flight.
        assert len(blue._sent[0]) > 0 and len(yellow._sent[0]) > 0
    finally:
        env.close()


def test_same_seed_same_actions() -> None:
    env = gym.make(SOCCER, opponent="random")
    try:
        def actions(seed: int) -> np.ndarray:
            agent = ScriptedTeamAgent(env)
            observation, info = env.reset(seed=seed)
            agent.reset(seed=seed)
            out = []
            for _ in range(20):
                out.append(agent.act(observation, info))
                observation, *_, info = env.step(out[-1])
            return np.array(out)

        np.testing.assert_array_equal(actions(9), actions(9))
    finally:
        env.close()
