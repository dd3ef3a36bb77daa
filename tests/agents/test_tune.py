"""Smoke tests of the Ray Tune paths on tiny budgets: seeds as trials, and an Optuna search."""

from __future__ import annotations

import pytest
import yaml

ray = pytest.importorskip("ray")
pytest.importorskip("optuna")

from mavsoccer.agents.train import load_train_config  # noqa: E402
from mavsoccer.agents.tune import parse_seeds, train_seeds, tune_hyperparams  # noqa: E402

GOTO = "mavsoccer/OmniGoTo-v0"
# An RL Zoo3 entry (ppo.yml layout) and our protocol keys for it.
TINY = {GOTO: {"policy": "MlpPolicy", "n_timesteps": 64, "n_envs": 1, "n_steps": 32,
               "batch_size": 32, "n_epochs": 1, "policy_kwargs": "dict(net_arch=[8])",
               "env_kwargs": {"time_limit_s": 0.5}}}
PROTOCOL = {"ppo": {GOTO: {"eval_freq": 32, "eval_episodes": 1}}}


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


@pytest.fixture
def tiny_config(tmp_path):
    path = tmp_path / "configs" / "ppo.yml"
    path.parent.mkdir()
    path.write_text(yaml.safe_dump(TINY))
    (path.parent / "protocol.yml").write_text(yaml.safe_dump(PROTOCOL))
    return path


def test_parse_seeds_reads_ranges_and_lists_and_refuses_the_rest():
    assert parse_seeds("0-4") == [0, 1, 2, 3, 4]
    assert parse_seeds("0,3,7-8") == [0, 3, 7, 8]
    for bad in ("4-0", "a", "1,1", ""):
        with pytest.raises(ValueError, match="seeds"):
            parse_seeds(bad)


@pytest.mark.slow
def test_train_seeds_runs_one_trial_per_seed_into_the_runs_layout(tmp_path, tiny_config,
                                                                 local_ray):
    out = train_seeds(GOTO, "ppo", [0, 1], runs_dir=tmp_path / "runs", config_path=tiny_config,
                      protocol_path=tiny_config.with_name("protocol.yml"))
    assert out["errors"] == {}
    algo_dir = tmp_path / "runs" / "OmniGoTo-v0" / "ppo"
    assert sorted(out["runs"]) == [0, 1]
    for seed in (0, 1):
        assert (algo_dir / str(seed) / "model.zip").is_file()
        assert (algo_dir / str(seed) / "evaluations.npz").is_file()
    assert out["curves"] == algo_dir / "learning_curves.png"
    assert out["curves"].read_bytes()[:4] == b"\x89PNG"


@pytest.mark.slow
def test_tune_writes_the_best_config_beside_the_yaml(tmp_path, tiny_config, local_ray):
    protocol = tiny_config.with_name("protocol.yml")
    out = tune_hyperparams(GOTO, "ppo", trials=2, config_path=tiny_config,
                           runs_dir=tmp_path / "runs", eval_episodes=1, protocol_path=protocol)
    assert out["trials"] == 2 and out["metric"] == "final_error_m"
    assert out["path"] == tiny_config.with_name("ppo.OmniGoTo-v0.tuned.yml")
    assert out["score"] == max(t["score"] for t in out["all"])
    tuned = load_train_config(GOTO, "ppo", out["path"], protocol)
    assert tuned.hyperparams["learning_rate"] == out["best_config"]["learning_rate"]
    assert tuned.hyperparams["n_steps"] == 32  # the knobs not searched are kept
