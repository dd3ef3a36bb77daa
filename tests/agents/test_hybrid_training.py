"""A hybrid trains through ``mavsoccer train --hybrid``, installs in a zoo and plays as the
residual on its baseline, in ``mavsoccer evaluate`` and on the leaderboard."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")
import mavsoccer.envs  # noqa: E402, F401
from mavsoccer.agents import zoo  # noqa: E402
from mavsoccer.agents.checkpoints import load_checkpoint  # noqa: E402
from mavsoccer.agents.cli import _checkpoint_entries, main  # noqa: E402
from mavsoccer.agents.hybrids import HYBRIDS, ResidualWrapper  # noqa: E402
from mavsoccer.agents.policy_agent import HybridPolicyAgent, PolicyAgent  # noqa: E402
from mavsoccer.agents.zoo import Provenance  # noqa: E402

MAV = "mavsoccer/MAVWaypoint-v0"
ENV_KWARGS = {"time_limit_s": 10.0}


@pytest.fixture(scope="module")
def hybrid_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("hybrid")
    conf = tmp / "ppo.yml"
    conf.write_text(yaml.safe_dump({MAV: {
        "n_timesteps": 256, "policy": "MlpPolicy", "n_envs": 2, "n_steps": 64,
        "batch_size": 64, "n_epochs": 1, "normalize": {"norm_obs": True, "norm_reward": True},
        "env_kwargs": ENV_KWARGS, "policy_kwargs": "dict(net_arch=[16])"}}))
    protocol = tmp / "protocol.yml"
    protocol.write_text(yaml.safe_dump({"ppo": {MAV: {"eval_freq": 128, "eval_episodes": 1}}}))
    code = main(["train", MAV, "--algo", "ppo", "--hybrid", "residual_guidance", "--config",
                 str(conf), "--protocol", str(protocol), "--runs-dir", str(tmp / "runs"),
                 "--no-progress"])
    assert code == 0
    return tmp / "runs" / "MAVWaypoint-v0" / "ppo-residual_guidance" / "0"


def test_the_hybrid_run_records_what_it_is_and_learns_on_the_residual_observation(hybrid_run):
    meta = json.loads((hybrid_run / "meta.json").read_text())
    assert meta["hybrid"] == "residual_guidance" and meta["base"] == "guidance"
    assert meta["config"]["hybrid"] == "residual_guidance"
    checkpoint = load_checkpoint(hybrid_run / "model.zip")
    env = gym.make(MAV, **ENV_KWARGS)
    # The policy's spaces are the wrapper's: the env's observation plus the base action.
    wrapped = ResidualWrapper(env, "residual_guidance", shaping=False)
    assert checkpoint.observation_space.shape == wrapped.observation_space.shape
    assert checkpoint.observation_space.shape[0] == env.observation_space.shape[0] + 3
    assert checkpoint.action_space.shape == (3,) and checkpoint.normalizer is not None
    assert zoo.checkpoint_provenance(meta) == Provenance("hybrid", "ppo residual on guidance")
    with pytest.raises(ValueError, match="checkpoint_agent"):
        PolicyAgent(env, checkpoint)  # a hybrid's policy alone does not play the env


def test_an_installed_hybrid_plays_as_the_residual_on_its_baseline(hybrid_run, tmp_path,
                                                                   monkeypatch):
    monkeypatch.setattr(zoo, "ZOO_DIR", tmp_path / "zoo")
    entry = zoo.install_run(hybrid_run, "ppo-residual_guidance-MAVWaypoint")
    assert entry.provenance.label == "hybrid (ppo residual on guidance)"
    out = tmp_path / "eval.json"
    assert main(["evaluate", MAV, "--agent", entry.name, "--episodes", "1", "--no-progress",
                 "--json", str(out), "--env-kwargs", json.dumps(ENV_KWARGS)]) == 0
    episode = json.loads(out.read_text())["episodes"][0]
    assert np.isfinite(episode["cross_track_m"]) and episode["length"] > 0

    # The leaderboard's entry is marked and plays the same agent.
    [board] = [e for e in _checkpoint_entries([]) if e.name == entry.name]
    assert (board.origin, board.built_on) == ("hybrid", "ppo residual on guidance")
    env = gym.make(MAV, **ENV_KWARGS)
    agent = board.factory()(env)
    assert isinstance(agent, HybridPolicyAgent)

    # Step for step: the player's action is base action + scale * policy(normalised wrapper
    # observation), the wrapper the policy was trained through.
    checkpoint = load_checkpoint(entry.checkpoint)
    twin_env = gym.make(MAV, **ENV_KWARGS)
    wrapped = ResidualWrapper(twin_env, "residual_guidance", shaping=False)
    obs, info = env.reset(seed=5)
    agent.reset(seed=5)
    wobs, _ = wrapped.reset(seed=5)
    scale = np.asarray(HYBRIDS["residual_guidance"].scale)
    moved = 0.0
    for _ in range(30):
        action = agent.act(obs, info)
        residual, _ = checkpoint.policy.predict(checkpoint.normalizer(wobs[None, :]),
                                                deterministic=True)
        base = wobs[-3:]
        expected = np.clip(base + scale * np.clip(residual[0], -1, 1), env.action_space.low,
                           env.action_space.high)
        np.testing.assert_allclose(action, expected, rtol=0, atol=1e-6)
        moved = max(moved, float(np.max(np.abs(action - base))))
        obs, _, term, trunc, info = env.step(action)
        wobs, _, wterm, wtrunc, _ = wrapped.step(residual[0])
        if term or trunc:
            break
    assert moved > 0.0  # the residual acts: the hybrid is not its baseline


def test_baselines_are_hand_built_and_a_bad_kind_is_refused():
    assert zoo.agent_provenance("guidance") == Provenance("hand-built")
    assert zoo.checkpoint_provenance({"algo": "ppo"}).label == "learned (ppo)"
    assert zoo.checkpoint_provenance({"algo": "ppo", "kind": "team"}).built_on == "ppo self-play"
    with pytest.raises(ValueError, match="kind must be one of"):
        Provenance("magic")
    shipped = {name: e.provenance.label for name, e in zoo.zoo_entries().items()}
    assert shipped["ppo-team-OmniSoccer5v5"] == "learned (ppo self-play)"
    assert shipped["sac-MAVWaypoint"] == "learned (sac)"


DRIVE = "mavsoccer/OmniDrive-v0"


def _train_run_residual(tmp_path, runs: int, *extra: str):
    """``mavsoccer train`` of ``run_residual_som`` with a tiny SAC budget of ``runs`` runs (one
    evaluation halfway); ``extra`` CLI flags. Returns the run's folder."""
    conf = tmp_path / "sac.yml"
    conf.write_text(yaml.safe_dump({DRIVE: {
        "n_timesteps": runs, "policy": "MlpPolicy", "learning_starts": 8, "batch_size": 8,
        "buffer_size": 64, "gamma": 0.0, "policy_kwargs": "dict(net_arch=[8])"}}))
    protocol = tmp_path / "protocol.yml"
    protocol.write_text(yaml.safe_dump({"sac": {DRIVE: {"eval_freq": runs // 2,
                                                        "eval_episodes": 1}}}))
    assert main(["train", DRIVE, "--algo", "sac", "--hybrid", "run_residual_som", "--config",
                 str(conf), "--protocol", str(protocol), "--runs-dir", str(tmp_path / "runs"),
                 "--no-progress", *extra]) == 0
    return tmp_path / "runs" / "OmniDrive-v0" / "sac-run_residual_som" / "0"


def test_a_run_residual_trains_with_sac_one_step_per_run_and_plays_its_first_choice(tmp_path):
    run = _train_run_residual(tmp_path, 24)
    meta = json.loads((run / "meta.json").read_text())
    assert meta["hybrid"] == "run_residual_som" and meta["timesteps"] == 24
    # One training step per run: the monitor (inside the wrapper) saw 24 whole runs of 90 frames.
    lengths = [int(line.split(",")[1]) for line in (run / "0.monitor.csv").read_text()
               .splitlines()[2:]]
    assert lengths == [90] * 24

    checkpoint = load_checkpoint(run / "model.zip")
    env = gym.make(DRIVE)
    agent = HybridPolicyAgent(env, checkpoint)
    wrapped = ResidualWrapper(gym.make(DRIVE), "run_residual_som", shaping=False)
    wrapped.core.base = agent.residual.core.base  # the same calibrated map
    obs, info = env.reset(seed=7)
    agent.reset(seed=7)
    wobs, _ = wrapped.reset(seed=7)
    residual, _ = checkpoint.policy.predict(wobs[None, :], deterministic=True)
    assert np.abs(residual[0, :2]).max() > 1e-3  # a correction to see held
    scale = np.asarray(HYBRIDS["run_residual_som"].scale)
    for _ in range(30):
        action = agent.act(obs, info)
        base = np.asarray(agent.residual.core._base_action)
        np.testing.assert_allclose(action, np.clip(base + scale * np.clip(residual[0], -1, 1),
                                                   -1, 1), rtol=0, atol=1e-6)
        obs, _, _, _, info = env.step(action)


def test_a_stopped_sac_run_residual_resumes_with_its_replay_buffer_and_step_count(tmp_path):
    import pickle

    run = _train_run_residual(tmp_path, 40, "--checkpoint-every", "10", "--stop-after", "20")
    assert main(["train", DRIVE, "--algo", "sac", "--hybrid", "run_residual_som",
                 "--resume", str(run), "--no-progress"]) == 0
    meta = json.loads((run / "meta.json").read_text())
    assert meta["timesteps"] == 40 and meta["hybrid"] == "run_residual_som"
    with open(run / "resume" / "replay_buffer.pkl", "rb") as file:
        replay = pickle.load(file)
    assert replay.size() == 40  # the first stage's 20 runs and the second's: nothing dropped
