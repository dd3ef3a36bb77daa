"""Imitation of the scripted team: the data are the teacher's actions, the fit learns them, and
the result is a checkpoint the leaderboard plays as a team."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch

import mavsoccer.envs  # noqa: F401
from mavsoccer.agents.checkpoints import load_checkpoint
from mavsoccer.agents.imitation import ImitationConfig, collect_match, train_imitation
from mavsoccer.agents.policy_agent import checkpoint_agent
from mavsoccer.baselines.rollout import play_episode

SHORT = ImitationConfig(demo_matches=2, dagger_rounds=1, dagger_matches=1, epochs=30,
                        match_seconds=3.0, net_arch=(64, 64))


def test_demonstrations_are_the_teachers_own_match():
    rows, labels, metrics = collect_match("random", "yellow", seed=21, config=SHORT)
    assert rows.shape == (90 * 5, 103) and labels.shape == (90 * 5, 5)
    assert np.all(np.isfinite(rows)) and np.all(np.abs(labels) <= 1.0)
    # The same seed again gives the same frames: the labels are the actions that were played.
    again, again_labels, _ = collect_match("random", "yellow", seed=21, config=SHORT)
    np.testing.assert_array_equal(rows, again)
    np.testing.assert_array_equal(labels, again_labels)
    assert set(metrics) >= {"goal_diff", "goals_for", "goals_against"}


def test_a_student_is_labelled_by_the_teacher_on_the_states_it_reaches():
    def stand_still(rows):
        return np.zeros((rows.shape[0], 5), np.float32)

    rows, labels, _ = collect_match("idle", "blue", seed=5, config=SHORT, student=stand_still)
    teacher_rows, _, _ = collect_match("idle", "blue", seed=5, config=SHORT)
    # The student stood still, so it saw other states than the teacher's, and the teacher
    # still asked for motion there.
    assert not np.array_equal(rows, teacher_rows)
    assert np.abs(labels[:, 0:3]).max() > 0.1


def test_imitation_fits_the_teacher_and_saves_a_team_checkpoint(tmp_path):
    path, history = train_imitation(SHORT, tmp_path, progress=False)
    assert (tmp_path / "meta.json").is_file() and (tmp_path / "learning_curve.png").is_file()
    assert [h["round"] for h in history] == [0, 1]
    assert history[1]["rows"] > history[0]["rows"]
    # Every round's student is a run folder of its own; the last one is the run's checkpoint.
    for k in (0, 1):
        meta = json.loads((tmp_path / "rounds" / str(k) / "meta.json").read_text())
        assert [h["round"] for h in meta["rounds"]] == list(range(k + 1))
    last = load_checkpoint(tmp_path / "rounds" / "1" / "model.zip").policy.state_dict()
    for name, value in load_checkpoint(path).policy.state_dict().items():
        assert torch.equal(value, last[name]), name
    _, labels, _ = collect_match("idle", "blue", seed=20_000, config=SHORT)
    # The fit explains most of the teacher's action variance on its own data.
    assert history[0]["loss"] < 0.5 * float(np.mean(labels.var(axis=0)))
    env = gym.make("mavsoccer/OmniSoccer5v5-v0", opponent="idle", match_seconds=2.0)
    try:
        agent = checkpoint_agent(env, path)
        episode = play_episode(env, agent, seed=1_000_000)
        assert np.isfinite(episode.metrics["goal_diff"])
    finally:
        env.close()


def test_a_student_on_egocentric_features_plays_from_the_plain_observation(tmp_path):
    from dataclasses import replace

    from mavsoccer.agents.checkpoints import load_checkpoint
    from mavsoccer.agents.team_features import FEATURE_NAMES

    config = replace(SHORT, features="egocentric", dagger_rounds=0)
    path, _ = train_imitation(config, tmp_path, progress=False)
    checkpoint = load_checkpoint(path)
    assert checkpoint.meta["observation_features"] == "egocentric"
    assert "--features egocentric" in checkpoint.meta["command"]
    assert checkpoint.observation_space.shape == (103 + len(FEATURE_NAMES) + 5,)
    env = gym.make("mavsoccer/OmniSoccer5v5-v0", opponent="idle", match_seconds=2.0)
    try:
        agent = checkpoint_agent(env, path)  # the env's own 5 x 103 observation
        observation, info = env.reset(seed=1_000_001)
        action = agent.act(observation, info)
        assert action.shape == env.action_space.shape and np.all(np.isfinite(action))
    finally:
        env.close()
    from mavsoccer.agents.policy_agent import PolicyAgent

    # The same game seen as one robot's spaces (a PettingZoo agent's): no slot to compute from.
    team = gym.make("mavsoccer/OmniSoccer5v5-v0", match_seconds=2.0)
    one_robot = type("OneRobot", (), {
        "observation_space": gym.spaces.Box(-2.0, 2.0, (103,), np.float32),
        "action_space": gym.spaces.Box(-1.0, 1.0, (5,), np.float32),
        "unwrapped": team.unwrapped})()
    with pytest.raises(ValueError, match="slot"):
        PolicyAgent(one_robot, checkpoint)
    team.close()


def test_switch_targets_and_balanced_weights():
    from mavsoccer.agents.imitation import _loss_weights, switch_targets

    labels = np.zeros((10, 5), np.float32)
    labels[:, 0] = 0.5
    labels[0, 3] = 1.0  # one full kick, one soft kick; the dribbler on in one row
    labels[1, 3] = 0.15
    labels[2, 4] = 1.0
    targets = switch_targets(labels, -1.0)
    np.testing.assert_array_equal(targets[:, 0], labels[:, 0])  # motion untouched
    np.testing.assert_allclose(targets[:, 3], [1.0, 0.15] + [-1.0] * 8)
    np.testing.assert_array_equal(targets[:, 4], [-1.0, -1.0, 1.0] + [-1.0] * 7)
    assert labels[3, 3] == 0.0  # the teacher's labels are kept as they were
    weights = _loss_weights(targets, balance_switches=True)
    np.testing.assert_array_equal(weights[:, 0:3], 1.0)
    for column in (3, 4):
        on = targets[:, column] > 0
        assert weights[on, column].sum() == pytest.approx(weights[~on, column].sum())
        assert weights[:, column].mean() == pytest.approx(1.0)
    np.testing.assert_array_equal(_loss_weights(targets, balance_switches=False), 1.0)


def test_bad_configs_are_refused():
    with pytest.raises(ValueError, match="off_label"):
        ImitationConfig(off_label=0.5)
    with pytest.raises(ValueError, match="features"):
        ImitationConfig(features="allocentric")
    with pytest.raises(ValueError, match="opponents"):
        ImitationConfig(opponents=("nobody",))
    with pytest.raises(ValueError, match="demo_matches"):
        ImitationConfig(demo_matches=0)
    with pytest.raises(ValueError, match="net_arch"):
        ImitationConfig(net_arch=())
    with pytest.raises(ValueError, match="net_arch"):
        ImitationConfig(net_arch=(256, 0))
    with pytest.raises(ValueError, match="select_matches"):
        ImitationConfig(select_matches=-1)


def test_the_recorded_command_reruns_the_config():
    from mavsoccer.agents.cli import build_parser
    from mavsoccer.agents.imitation import imitation_command

    config = ImitationConfig(opponents=("idle", "random"), features="egocentric",
                             off_label=-1.0, balance_switches=True, net_arch=(64, 32),
                             lr_schedule="cosine")
    command = imitation_command(config)
    assert "--opponents idle random" in command
    assert "--opponents" not in imitation_command(ImitationConfig())
    args = build_parser().parse_args(command.split()[1:])
    assert tuple(args.opponents) == config.opponents and tuple(args.net_arch) == (64, 32)
    assert args.features == "egocentric" and args.off_label == -1.0 and args.balance_switches
    assert args.lr_schedule == "cosine"


def test_the_cosine_step_size_falls_from_the_full_rate_to_zero():
    from mavsoccer.agents.imitation import step_size_scale

    steps = 200
    scales = [step_size_scale(t, steps, "cosine") for t in range(steps + 1)]
    assert scales[0] == 1.0 and scales[-1] == pytest.approx(0.0, abs=1e-12)
    assert scales[100] == pytest.approx(0.5)
    assert np.all(np.diff(scales) <= 0.0)  # never rises
    assert {step_size_scale(t, steps, "constant") for t in (0, 100, 200)} == {1.0}
    with pytest.raises(ValueError, match="lr_schedule"):
        ImitationConfig(lr_schedule="linear")


def test_selection_keeps_the_round_that_plays_best_on_validation(tmp_path, monkeypatch):
    from dataclasses import replace

    from mavsoccer.agents import imitation

    played = []

    def fake_scores(checkpoint, config, progress=False):
        played.append(Path(checkpoint).parent.name)
        # Round 0 (behaviour cloning alone) is made the best on validation.
        return {"idle": 1.0 if Path(checkpoint).parent.name == "0" else 0.0, "random": 0.5}

    monkeypatch.setattr(imitation, "validation_goal_diff", fake_scores)
    config = replace(SHORT, select_matches=2)
    path, _ = train_imitation(config, tmp_path, progress=False)
    assert played == ["0", "1"]
    meta = json.loads((tmp_path / "meta.json").read_text())
    assert meta["selection"]["round"] == 0 and set(meta["selection"]["goal_diff"]) == {"0", "1"}
    assert "--select-matches 2" in meta["command"]
    chosen = load_checkpoint(tmp_path / "rounds" / "0" / "model.zip").policy.state_dict()
    last = load_checkpoint(tmp_path / "rounds" / "1" / "model.zip").policy.state_dict()
    final = load_checkpoint(path).policy.state_dict()
    assert all(torch.equal(value, chosen[name]) for name, value in final.items())
    assert not all(torch.equal(value, last[name]) for name, value in final.items())

    # Choosing again on a finished run (mavsoccer imitate --reselect) with other scores.
    from mavsoccer.agents.cli import main

    monkeypatch.setattr(imitation, "validation_goal_diff",
                        lambda checkpoint, config, progress=False:
                        {"idle": float(Path(checkpoint).parent.name), "random": 0.0})
    assert main(["imitate", "--reselect", str(tmp_path), "--select-matches", "3",
                 "--no-progress"]) == 0
    meta = json.loads((tmp_path / "meta.json").read_text())
    assert meta["selection"]["round"] == 1 and "--select-matches 3" in meta["command"]
    final = load_checkpoint(path).policy.state_dict()
    assert all(torch.equal(value, last[name]) for name, value in final.items())
    with pytest.raises(ValueError, match="no rounds"):
        imitation.select_round(tmp_path / "rounds" / "0", 3)


def test_validation_matches_play_the_checkpoint_on_both_sides(tmp_path, monkeypatch):
    from dataclasses import replace

    from mavsoccer.agents import imitation

    config = replace(SHORT, dagger_rounds=0, match_seconds=1.0, opponents=("idle", "random"))
    path, _ = train_imitation(config, tmp_path, progress=False)
    matches = []
    match_env = imitation._match_env

    def recording(opponent, side, *args):
        matches.append((opponent, side))
        return match_env(opponent, side, *args)

    monkeypatch.setattr(imitation, "_match_env", recording)
    scores = imitation.validation_goal_diff(path, replace(config, select_matches=2))
    assert set(scores) == {"idle", "random"} and all(np.isfinite(list(scores.values())))
    assert sorted(matches) == [("idle", "blue"), ("idle", "yellow"), ("random", "blue"),
                               ("random", "yellow")]
