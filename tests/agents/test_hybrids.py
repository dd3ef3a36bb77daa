"""Residual hybrids: a zero residual plays exactly as the base agent; corrections are bounded."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import mavsoccer.envs  # noqa: F401
from mavsoccer.agents.hybrids import (
    HYBRIDS,
    DriveDriftShaping,
    ResidualAgent,
    ResidualSpec,
    ResidualWrapper,
)
from mavsoccer.baselines import make_agent
from mavsoccer.envs.mav.mission import segment_distance

MAV = "mavsoccer/MAVWaypoint-v0"
STEPS = 150


def _play(env, agent, seed, steps=STEPS):
    obs, info = env.reset(seed=seed)
    agent.reset(seed=seed)
    trace = []
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(agent.act(obs, info))
        trace.append((info["truth"]["pn"], info["truth"]["pe"], info["truth"]["h"], reward))
        if terminated or truncated:
            break
    return np.array(trace)


def test_zero_residual_flies_exactly_as_the_guidance_law():
    env = gym.make(MAV)
    hybrid = ResidualAgent(env, "residual_guidance", lambda obs: np.zeros(3, np.float32))
    with_hybrid = _play(env, hybrid, seed=7)
    alone = _play(env, make_agent("guidance", env), seed=7)
    np.testing.assert_array_equal(with_hybrid, alone)


def test_corrections_are_bounded_by_the_scale_and_the_action_space():
    env = gym.make(MAV)
    spec = HYBRIDS["residual_guidance"]
    agent = ResidualAgent(env, "residual_guidance", lambda obs: np.full(3, 5.0, np.float32))
    base = make_agent("guidance", env)
    obs, info = env.reset(seed=3)
    agent.reset(seed=3)
    base.reset(seed=3)
    expected = np.clip(np.asarray(base.act(obs, info)) + np.asarray(spec.scale), -1.0, 1.0)
    np.testing.assert_allclose(agent.act(obs, info), expected, rtol=0, atol=1e-6)


def test_a_bad_residual_is_refused_with_the_expected_shape():
    env = gym.make(MAV)
    agent = ResidualAgent(env, "residual_guidance", lambda obs: np.zeros(2, np.float32))
    obs, info = env.reset(seed=0)
    agent.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        agent.act(obs, info)
    nan_agent = ResidualAgent(env, "residual_guidance", lambda obs: np.full(3, np.nan))
    with pytest.raises(ValueError, match="finite"):
        nan_agent.act(obs, info)


def test_training_wrapper_sees_the_base_action_and_pays_minus_the_cross_track():
    env = gym.make(MAV)
    wrapped = ResidualWrapper(gym.make(MAV))
    plain_reward_env = ResidualWrapper(gym.make(MAV), shaping=False)
    obs, info = wrapped.reset(seed=11)
    plain_reward_env.reset(seed=11)
    assert wrapped.observation_space.contains(obs)
    assert obs.shape[0] == env.observation_space.shape[0] + env.action_space.shape[0]
    for _ in range(40):
        action = np.array([0.5, -0.2, 0.1], np.float32)
        obs, reward, *_, info = wrapped.step(action)
        _, plain, *_ = plain_reward_env.step(action)
        mission = info["mission"]
        path = np.vstack([np.asarray(mission["start"])[None, :], mission["waypoints"]])
        k = int(mission["active_index"])
        distance = segment_distance(info["truth"]["pn"], info["truth"]["pe"], path[k],
                                    path[k + 1])
        assert reward == pytest.approx(plain - distance / 100.0, abs=1e-9)


def _soccer_trace(env, agent, seed, steps=60):
    obs, info = env.reset(seed=seed)
    agent.reset(seed=seed)
    trace = []
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(agent.act(obs, info))
        trace.append(np.concatenate([info["truth"]["pose"], [reward]]))
        if terminated or truncated:
            break
    return np.array(trace)


# The som base with a small calibration (one speed, 8 directions, one run each): the default
# one drives 432 calibration runs, which this equality does not need.
CHEAP_BASE = {"residual_som": {"n_directions": 8, "iterations": 1,
                               "calibration_speeds": (0.75,)}}


@pytest.mark.parametrize("name", ["residual_som", "residual_odometry", "residual_ga"])
def test_zero_residual_drives_exactly_as_the_soccer_baseline(name):
    spec = HYBRIDS[name]
    env = gym.make(spec.env_id)
    kwargs = CHEAP_BASE.get(name, {})
    hybrid = ResidualAgent(env, name, lambda obs: np.zeros(3, np.float32),
                           base_agent=make_agent(spec.base, env, **kwargs))
    with_hybrid = _soccer_trace(env, hybrid, seed=1_000_003)
    alone = _soccer_trace(env, make_agent(spec.base, env, **kwargs), seed=1_000_003)
    assert len(alone) > 10
    np.testing.assert_array_equal(with_hybrid, alone)


def test_goto_shaping_charges_time_outside_the_tolerance_and_new_overshoot():
    goto = "mavsoccer/OmniGoTo-v0"
    wrapped = ResidualWrapper(gym.make(goto), "residual_odometry")
    plain = ResidualWrapper(gym.make(goto), "residual_odometry", shaping=False)
    # The target 1.2 m straight ahead; the largest stretch (1.6x the controller's speed)
    # carries the robot past it.
    poses = {"start": (0.0, 0.0, 0.0), "target": (1.2, 0.0, 0.0)}
    wrapped.reset(seed=4, options=poses)
    plain.reset(seed=4, options=poses)
    env = wrapped.unwrapped
    overshoot_before = 0.0
    full_speed_past = np.array([0.0, 1.0, 0.0], np.float32)
    saw_overshoot = False
    for _ in range(120):
        _, reward, terminated, truncated, _ = wrapped.step(full_speed_past)
        _, plain_reward, *_ = plain.step(full_speed_past)
        grew = max(env._overshoot - overshoot_before, 0.0)
        overshoot_before = env._overshoot
        saw_overshoot |= grew > 0
        outside = env._inside == 0
        assert reward == pytest.approx(plain_reward - outside / 60.0 - 10.0 * grew, abs=1e-9)
        if terminated or truncated:
            break
    assert saw_overshoot  # the run tested both terms


def test_navigate_shaping_charges_every_new_contact_once():
    from types import SimpleNamespace

    from mavsoccer.agents.hybrids import NavigateCollisionShaping

    shaping = NavigateCollisionShaping(weight=1.0)
    counts = [0, 0, 1, 1, 3, 3]  # the env's running contact count after each step
    terms = [shaping(SimpleNamespace(_collisions=c), {}) for c in counts]
    assert terms == [0.0, 0.0, -1.0, 0.0, -2.0, 0.0]
    # The wrapper adds exactly that term to the env's reward, on a crowded field.
    nav = "mavsoccer/OmniNavigate-v0"
    wrapped = ResidualWrapper(gym.make(nav), "residual_ga")
    plain = ResidualWrapper(gym.make(nav), "residual_ga", shaping=False)
    wrapped.reset(seed=2)
    plain.reset(seed=2)
    env = wrapped.unwrapped
    before = 0
    sidestep = np.array([0.0, 1.0, 0.0], np.float32)
    for _ in range(150):
        _, reward, terminated, truncated, _ = wrapped.step(sidestep)
        _, plain_reward, *_ = plain.step(sidestep)
        new, before = env._collisions - before, env._collisions
        assert reward == pytest.approx(plain_reward - new, abs=1e-9)
        if terminated or truncated:
            break


class _FixedBase:
    """A base agent that always sends the same action."""

    def __init__(self, action):
        self.action = np.asarray(action, np.float32)

    def reset(self, seed=None):
        pass

    def act(self, observation, info):
        return self.action


def _core_on_fixed_base(spec, base):
    """``spec``'s core on a base agent that always sends ``base``."""
    from mavsoccer.agents.hybrids import ResidualCore

    env = gym.make(spec.env_id)
    obs, info = env.reset(seed=0)
    core = ResidualCore(env, spec, base_agent=_FixedBase(base))
    core.observe(obs, info)
    return core


# A turning residual on OmniDrive's command: at most 4 deg of turn, 5 % of stretch, and an
# additive omega (the planar "rotate" recipe tried for residual_som, agents/configs).
TURNING = ResidualSpec("turning", "mavsoccer/OmniDrive-v0", "som", (0.07, 0.05, 0.02),
                       planar="rotate")


def test_a_rotating_residual_turns_the_planar_command_by_at_most_its_angle_at_any_speed():
    max_turn, max_stretch, max_omega = TURNING.scale
    for base in ([0.1, 0.0, 0.0], [0.0, -0.4, 0.1], [0.2, 0.2, -0.05]):
        core = _core_on_fixed_base(TURNING, base)
        for residual in ([1.0, 0.0, 0.0], [-3.0, 1.0, 1.0], [0.5, -0.5, -1.0]):
            action = core.action(np.array(residual, np.float32)).astype(np.float64)
            r = np.clip(residual, -1.0, 1.0)
            turn = np.arctan2(action[1], action[0]) - np.arctan2(base[1], base[0])
            turn = (turn + np.pi) % (2 * np.pi) - np.pi
            stretch = np.hypot(action[0], action[1]) / np.hypot(base[0], base[1])
            # The same angle for a slow and a fast command: slip drift is a direction error.
            assert turn == pytest.approx(max_turn * r[0], abs=1e-6)
            assert abs(turn) <= max_turn + 1e-6
            assert stretch == pytest.approx(1.0 + max_stretch * r[1], abs=1e-6)
            assert action[2] == pytest.approx(base[2] + max_omega * r[2], abs=1e-6)


def test_an_unknown_planar_mode_is_refused():
    with pytest.raises(ValueError, match="planar"):
        ResidualSpec("bad", "mavsoccer/OmniDrive-v0", "som", (0.1, 0.1, 0.1), planar="spin")


def test_drive_shaping_charges_exactly_the_scored_drift_angles():
    drive = "mavsoccer/OmniDrive-v0"
    spec = HYBRIDS["residual_som"]
    wrapped = ResidualWrapper(gym.make(drive), "residual_som")
    plain = ResidualWrapper(gym.make(drive), "residual_som", shaping=False)
    for env in (wrapped, plain):  # a cheap map: this checks the reward, not the map
        env.core.base = make_agent("som", env.unwrapped, **CHEAP_BASE["residual_som"])
    options = {"direction": 1.0, "speed": 0.9}
    wrapped.reset(seed=5, options=options)
    plain.reset(seed=5, options=options)
    env = wrapped.unwrapped
    veer = np.array([1.0, -1.0, -1.0], np.float32)  # the largest sidestep: a drift to charge
    total = 0.0
    for _ in range(env.max_steps):
        counted = len(env._errors)
        _, reward, terminated, truncated, _ = wrapped.step(veer)
        _, plain_reward, *_ = plain.step(veer)
        charged = sum(env._errors[counted:]) / env.max_steps
        assert reward == pytest.approx(plain_reward - spec.shaping_weight * charged, abs=1e-9)
        total += charged
        if terminated or truncated:
            break
    # Over the episode the charges add up to the scored drift_deg (in radians) times the share
    # of frames it counts.
    metrics = env.episode_metrics()
    share = len(env._errors) / env.max_steps
    assert np.degrees(total) == pytest.approx(metrics["drift_deg"] * share, rel=1e-9)
    assert metrics["drift_deg"] > 2.0  # the turned run drifted


def test_a_stretching_residual_stops_where_its_base_stops_and_scales_what_it_sends():
    spec = HYBRIDS["residual_odometry"]
    assert spec.planar == "stretch"
    stopped = _core_on_fixed_base(spec, [0.0, 0.0, 0.0])
    max_turn, max_stretch, max_omega_stretch = spec.scale
    for residual in ([1.0, 1.0, 1.0], [-1.0, -1.0, -1.0], [0.3, -0.7, 0.9]):
        np.testing.assert_array_equal(stopped.action(np.array(residual, np.float32)), 0.0)
    base = np.array([0.3, -0.1, 0.2])
    moving = _core_on_fixed_base(spec, base)
    action = moving.action(np.array([-0.5, 1.0, -1.0], np.float32)).astype(np.float64)
    turn = np.arctan2(action[1], action[0]) - np.arctan2(base[1], base[0])
    assert turn == pytest.approx(-0.5 * max_turn, abs=1e-6)
    assert np.hypot(*action[:2]) == pytest.approx((1 + max_stretch) * np.hypot(*base[:2]),
                                                  abs=1e-6)
    assert action[2] == pytest.approx(base[2] * (1 - max_omega_stretch), abs=1e-6)


# ---------------------------------------------------------------- gain-scheduling hybrids
GOTO = "mavsoccer/OmniGoTo-v0"


def _goto_trace(env, agent, seed):
    obs, info = env.reset(seed=seed)
    agent.reset(seed=seed)
    actions = []
    while True:
        action = agent.act(obs, info)
        actions.append(np.asarray(action, dtype=np.float64))
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            return np.array(actions), env.unwrapped.episode_metrics()


def test_a_zero_gain_schedule_drives_exactly_as_the_odometry_controller():
    env = gym.make(GOTO)
    hybrid = ResidualAgent(env, "gains_odometry", lambda obs: np.zeros(3, np.float32))
    for seed in (4, 11):
        scheduled, scheduled_metrics = _goto_trace(env, hybrid, seed)
        alone, alone_metrics = _goto_trace(env, make_agent("odometry_goto", env), seed)
        np.testing.assert_array_equal(scheduled, alone)
        assert scheduled_metrics == alone_metrics


def test_a_held_gain_schedule_is_the_controller_with_those_gains():
    from mavsoccer.baselines.latency import OdometryGoToAgent
    from mavsoccer.baselines.naive import GoToGains

    env = gym.make(GOTO)
    spec = HYBRIDS["gains_odometry"]
    assert spec.acts_on == "gains" and spec.built_on("ppo") == "ppo gain schedule on odometry_goto"
    # Outputs of 1, -1 and 0.5 multiply the gain groups by 2^scale, 2^-scale, 2^(scale / 2).
    outputs = np.array([1.0, -1.0, 0.5], np.float32)
    k, a, h = 2.0 ** (np.asarray(spec.scale) * outputs)
    own = GoToGains()
    gains = GoToGains(position_gain=own.position_gain * k, deceleration=own.deceleration * a,
                      heading_gain=own.heading_gain * h,
                      max_angular_speed=own.max_angular_speed * h)
    held = ResidualAgent(env, "gains_odometry", lambda obs: outputs)
    scheduled, _ = _goto_trace(env, held, seed=6)
    tuned, _ = _goto_trace(env, OdometryGoToAgent(env, gains), seed=6)
    np.testing.assert_allclose(scheduled, tuned, rtol=0, atol=1e-6)
    # The schedule's outputs are clipped to [-1, 1] like a residual's.
    beyond = ResidualAgent(env, "gains_odometry",
                           lambda obs: np.array([3.0, -3.0, 0.5], np.float32))
    np.testing.assert_array_equal(_goto_trace(env, beyond, seed=6)[0], scheduled)


def test_the_gain_schedule_sees_the_target_from_the_predicted_pose():
    env = ResidualWrapper(gym.make(GOTO), "gains_odometry", shaping=False)
    assert env.action_space.shape == (3,)
    obs, info = env.reset(seed=2)
    n = env.unwrapped.observation_space.shape[0]
    assert obs.shape == (n + 3,) and env.observation_space.contains(obs)
    base = env.core.base
    # On the first frame the prediction is the camera pose (nothing sent yet, the robot at rest).
    pose = np.asarray(info["vision"]["pose"], dtype=float)
    target = np.asarray(info["target"]["pose"], dtype=float)
    c, s = np.cos(pose[2]), np.sin(pose[2])
    dx, dy = target[0] - pose[0], target[1] - pose[1]
    heading = (target[2] - pose[2] + np.pi) % (2 * np.pi) - np.pi
    np.testing.assert_allclose(obs[n:], [(c * dx + s * dy) / 2, (-s * dx + c * dy) / 2,
                                         heading / np.pi], atol=1e-5)
    assert base.schedule_features().shape == (3,)


def test_gain_scheduling_needs_a_base_with_gains():
    spec = ResidualSpec("bad", "mavsoccer/OmniDrive-v0", "naive_drive", (1.0, 1.0, 1.0),
                        acts_on="gains")
    from mavsoccer.agents.hybrids import ResidualCore

    with pytest.raises(ValueError, match="no gains to schedule"):
        ResidualCore(gym.make(spec.env_id), spec)
    with pytest.raises(ValueError, match="acts_on"):
        ResidualSpec("bad", GOTO, "odometry_goto", (1.0,), acts_on="policy")
    with pytest.raises(ValueError, match="gain groups"):
        ResidualCore(gym.make(GOTO), ResidualSpec("bad", GOTO, "odometry_goto", (1.0,),
                                                  acts_on="gains"))


def test_a_hybrid_builds_its_base_with_the_settings_it_was_trained_on():
    """``base_kwargs`` reach the base's constructor; the per-frame som residual keeps the map
    it was trained on (chord calibration, neighbourhood held) after som's defaults changed."""
    from mavsoccer.agents.hybrids import SOM_TRAINED_ON, ResidualCore

    spec = ResidualSpec("filtered", "mavsoccer/OmniDrive-v0", "naive_drive", (0.1, 0.1, 0.1),
                        base_kwargs=(("heading", "filtered"),))
    env = gym.make(spec.env_id)
    try:
        assert ResidualCore(env, spec).base.heading_source == "filtered"
        plain = ResidualSpec("plain", spec.env_id, "naive_drive", (0.1, 0.1, 0.1))
        assert ResidualCore(env, plain).base.heading_source == "camera"
    finally:
        env.close()
    assert HYBRIDS["residual_som"].base_kwargs == SOM_TRAINED_ON
    assert dict(SOM_TRAINED_ON) == {"measure": "circle", "shrink_neighbourhood": False}
    assert HYBRIDS["residual_som"].built_on("ppo") == (
        "ppo residual on som with measure='circle', shrink_neighbourhood=False")


NAVIGATE = "mavsoccer/OmniNavigate-v0"


def _navigate_metrics(env, agent, seed):
    from mavsoccer.baselines.rollout import play_episode

    return play_episode(env, agent, seed).metrics


def test_the_planner_gain_schedule_is_the_planner_when_zero_and_its_tuning_when_held():
    from mavsoccer.baselines.ga_planner import GANavigateAgent

    env = gym.make(NAVIGATE)
    spec = HYBRIDS["gains_ga"]
    zero = ResidualAgent(env, "gains_ga", lambda obs: np.zeros(3, np.float32))
    assert _navigate_metrics(env, zero, 5) == _navigate_metrics(env, make_agent("ga_navigate",
                                                                                env), 5)
    # Outputs -1, 1, 0.5: half the cruise speed, the clearance x 2^0.5, the look-ahead x 2^0.5.
    outputs = np.array([-1.0, 1.0, 0.5], np.float32)
    speed, clearance, lookahead = 2.0 ** (np.asarray(spec.scale) * outputs)
    held = ResidualAgent(env, "gains_ga", lambda obs: outputs)
    tuned = GANavigateAgent(env, cruise_speed=1.5 * speed, clearance_m=0.30 * clearance,
                            lookahead_s=0.4 * lookahead)
    assert _navigate_metrics(env, held, 5) == _navigate_metrics(env, tuned, 5)
    # The scaled gains hold for one frame: the agent's own are back after every command.
    base = held.core.base
    assert (base.cruise_speed, base.clearance_m, base.lookahead_s) == (1.5, 0.30, 0.4)


def test_the_planner_gain_schedule_sees_the_goal_and_the_nearest_obstacles():
    env = ResidualWrapper(gym.make(NAVIGATE), "gains_ga", shaping=False)
    obs, info = env.reset(seed=3)
    n = env.unwrapped.observation_space.shape[0]
    assert obs.shape == (n + 6,) and env.observation_space.contains(obs)
    base = env.core.base
    position = base.last_pose[0:2]
    np.testing.assert_allclose(obs[n:n + 2], (info["target"]["goal"] - position) / 4, atol=1e-5)
    gaps = np.hypot(*(base.last_obstacles - position).T)
    nearest = base.last_obstacles[np.argsort(gaps)[:2]]
    np.testing.assert_allclose(obs[n + 2:], ((nearest - position) / 4).reshape(-1), atol=1e-5)


def test_the_near_miss_charge_grows_as_an_obstacle_comes_closer_and_vanishes_beyond_its_gap():
    from mavsoccer.agents.hybrids import NavigateCollisionShaping

    env = gym.make(NAVIGATE, n_obstacles=1)
    u = env.unwrapped
    diameter = 2.0 * u.config.robot.radius
    charges = []
    for gap in (0.5, 0.15, 0.05):
        env.reset(seed=0, options={"start": (0.0, 0.0, 0.0), "goal": (-2.0, 0.0),
                                   "obstacles": [(diameter + gap, 0.0, 0.0)],
                                   "obstacle_speeds": [0.0]})
        shaping = NavigateCollisionShaping(weight=0.0, near_weight=0.1, near_gap_m=0.2)
        charges.append(-shaping(u, {}))
    assert charges[0] == 0.0
    assert 0.0 < charges[1] < charges[2] <= 0.1
    # Without a near weight only contacts cost.
    assert NavigateCollisionShaping(weight=1.0)(u, {}) == 0.0


DRIVE = "mavsoccer/OmniDrive-v0"


def _cheap_run_wrapper(**kwargs):
    wrapper = ResidualWrapper(gym.make(DRIVE), "run_residual_som", **kwargs)
    wrapper.core.base = make_agent("som", wrapper.unwrapped, **CHEAP_BASE["residual_som"])
    return wrapper


def test_a_run_residual_is_one_decision_held_for_the_whole_run():
    """Training sees one step per episode: the held correction over the env's whole run, its
    return (shaping included) as the reward, and a terminated one-step episode."""
    from mavsoccer.baselines.rollout import play_episode

    spec = HYBRIDS["run_residual_som"]
    wrapper = _cheap_run_wrapper()
    options = {"direction": 2.0, "speed": 0.8}
    residual = np.array([0.7, -0.4, 0.9], np.float32)
    wrapper.reset(seed=9, options=options)
    _, reward, terminated, truncated, info = wrapper.step(residual)
    assert terminated and not truncated
    wrapped_metrics = wrapper.unwrapped.episode_metrics()
    assert info["episode_metrics"] == wrapped_metrics

    # The same run frame by frame: the base's action plus the held correction on every frame.
    env = gym.make(DRIVE)
    base = make_agent("som", env.unwrapped, **CHEAP_BASE["residual_som"])
    player = ResidualAgent(env, "run_residual_som", lambda obs: residual, base_agent=base)
    shaping = DriveDriftShaping()
    returns = []

    def record(t, obs, info_):
        if t:
            returns.append(shaping(env.unwrapped, info_))

    episode = play_episode(env, player, seed=9, options=options, on_step=record)
    returns.append(shaping(env.unwrapped, episode.final_info))
    assert episode.metrics == wrapped_metrics
    assert episode.length == env.unwrapped.max_steps
    expected = episode.episode_return + spec.shaping_weight * sum(returns)
    assert reward == pytest.approx(expected, rel=1e-9)


def test_a_run_residual_asks_its_policy_once_per_episode_and_corrects_only_the_velocity():
    env = gym.make(DRIVE)
    base = make_agent("som", env.unwrapped, **CHEAP_BASE["residual_som"])
    asked = []

    def policy(obs):
        asked.append(obs)
        return np.array([1.0, -1.0, 1.0], np.float32) * len(asked)  # a second ask would differ

    player = ResidualAgent(env, "run_residual_som", policy, base_agent=base)
    alone = make_agent("som", env.unwrapped, **CHEAP_BASE["residual_som"])  # the same map
    scale = np.asarray(HYBRIDS["run_residual_som"].scale)
    for seed in (3, 4):
        obs, info = env.reset(seed=seed)
        player.reset(seed=seed)
        alone.reset(seed=seed)
        asked.clear()
        for _ in range(20):
            base_action = np.asarray(alone.act(obs, info), dtype=np.float64)
            action = player.act(obs, info)
            np.testing.assert_allclose(action, np.clip(base_action + scale * [1, -1, 1], -1, 1),
                                       atol=1e-6)
            obs, _, _, _, info = env.step(action)
        assert len(asked) == 1
    assert scale[2] == 0.0  # the turn is left to the map


def test_an_unknown_decision_rate_is_refused_and_a_run_hybrid_says_what_it_is():
    with pytest.raises(ValueError, match="decides"):
        ResidualSpec("bad", DRIVE, "som", (0.1, 0.1, 0.1), decides="episode")
    assert HYBRIDS["run_residual_som"].built_on("sac") == "sac residual per run on som"
    gains = ResidualSpec("g", GOTO, "odometry_goto", (1.0, 1.0, 1.0), acts_on="gains",
                         decides="run")
    assert gains.built_on("sac") == "sac gains per run on odometry_goto"


def test_planner_gains_per_run_are_the_planner_tuned_for_the_whole_run():
    from mavsoccer.baselines.ga_planner import GANavigateAgent

    env = gym.make(NAVIGATE)
    spec = HYBRIDS["run_gains_ga"]
    outputs = np.array([-0.5, 1.0, 0.25], np.float32)
    asked = []

    def policy(obs):
        asked.append(obs)
        return outputs if len(asked) == 1 else -outputs  # a second ask would change the run

    speed, clearance, lookahead = 2.0 ** (np.asarray(spec.scale) * outputs)
    held = ResidualAgent(env, "run_gains_ga", policy)
    tuned = GANavigateAgent(env, cruise_speed=1.5 * speed, clearance_m=0.30 * clearance,
                            lookahead_s=0.4 * lookahead)
    metrics = _navigate_metrics(env, held, 6)
    assert metrics == _navigate_metrics(env, tuned, 6)
    assert metrics != _navigate_metrics(env, make_agent("ga_navigate", env), 6)
    assert len(asked) == 1
