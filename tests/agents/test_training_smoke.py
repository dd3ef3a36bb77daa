"""Every algorithm trains for a few thousand steps, saves a safe checkpoint and plays the task;
the shipped configs are RL Zoo3's own format and train through ``rl_zoo3.train`` as they are."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")
from mavsoccer.agents.cli import main  # noqa: E402
from mavsoccer.agents.recipe import (  # noqa: E402
    CONFIG_DIR,
    ZOO_ALGOS,
    format_policy_kwargs,
    load_train_config,
    parse_policy_kwargs,
)
from mavsoccer.agents.train import train  # noqa: E402

MAV = "mavsoccer/MAVWaypoint-v0"
# RL Zoo3 entries (one file per algorithm) for a short MAV mission.
MAV_SMOKE = {
    "ppo": {"n_timesteps": 1024, "n_envs": 2, "normalize": {"norm_obs": True, "norm_reward": True},
            "n_steps": 256, "batch_size": 128, "n_epochs": 2,
            "policy_kwargs": "dict(net_arch=[16, 16], activation_fn=nn.Tanh)"},
    "sac": {"n_timesteps": 600, "normalize": {"norm_obs": True, "norm_reward": False},
            "learning_starts": 200, "buffer_size": 5000, "batch_size": 32,
            "policy_kwargs": "dict(net_arch=[16, 16])"},
    "td3": {"n_timesteps": 600, "learning_starts": 200, "buffer_size": 5000, "batch_size": 32,
            "policy_kwargs": "dict(net_arch=[16, 16])"},
    "recurrent_ppo": {"policy": "MlpLstmPolicy", "n_timesteps": 256, "n_steps": 128,
                      "batch_size": 64, "n_epochs": 1,
                      "policy_kwargs": "dict(lstm_hidden_size=8, net_arch=[8])"},
}

EVAL_FREQ = {"ppo": 512, "sac": 300, "td3": 300, "recurrent_ppo": 128}


@pytest.fixture()
def mav_configs(tmp_path):
    """(zoo file per algorithm, our protocol file) for the smoke runs."""
    paths = {}
    for algo, entry in MAV_SMOKE.items():
        path = tmp_path / f"{ZOO_ALGOS[algo]}.yml"
        entry = {"policy": "MlpPolicy", **entry, "env_kwargs": {"time_limit_s": 10.0}}
        path.write_text(yaml.safe_dump({MAV: entry}))
        paths[algo] = path
    protocol = tmp_path / "protocol.yml"
    protocol.write_text(yaml.safe_dump({algo: {MAV: {"eval_freq": EVAL_FREQ[algo],
                                                     "eval_episodes": 1}}
                                        for algo in MAV_SMOKE}))
    return paths, protocol


@pytest.mark.parametrize("algo", list(MAV_SMOKE))
def test_train_then_evaluate_the_checkpoint(algo, mav_configs, tmp_path):
    paths, protocol = mav_configs
    result = train("MAVWaypoint-v0", algo, config_path=paths[algo], protocol_path=protocol,
                   runs_dir=tmp_path / "runs", progress=False)
    assert result.timesteps >= MAV_SMOKE[algo]["n_timesteps"]
    meta = json.loads((result.run_dir / "meta.json").read_text())
    assert meta["seed"] == 0 and meta["timesteps"] == result.timesteps
    assert meta["config"]["eval_freq"] == EVAL_FREQ[algo]  # ours, from the protocol file
    assert (result.run_dir / "learning_curve.png").is_file()
    assert (result.run_dir / "evaluations.npz").is_file()  # the zoo's EvalCallback ran
    # The run's config record is itself a loadable zoo file.
    again = load_train_config(MAV, algo, result.run_dir / "config.yaml", protocol)
    assert again.hyperparams == load_train_config(MAV, algo, paths[algo], protocol).hyperparams
    out = tmp_path / "eval.json"
    code = main(["evaluate", "MAVWaypoint-v0", "--agent", str(result.checkpoint), "--episodes",
                 "1", "--json", str(out), "--no-progress",
                 "--env-kwargs", json.dumps({"time_limit_s": 10.0})])
    assert code == 0
    episode = json.loads(out.read_text())["episodes"][0]
    assert np.isfinite(episode["return"]) and episode["length"] > 0


def test_team_self_play_trains_and_plays_a_match(tmp_path):
    env = "mavsoccer/OmniSoccer5v5-v0"
    zoo = tmp_path / "ppo.yml"
    zoo.write_text(yaml.safe_dump({env: {
        "n_timesteps": 1280, "policy": "MlpPolicy",
        "normalize": {"norm_obs": True, "norm_reward": False},
        "env_kwargs": {"match_seconds": 4.0, "reward": {"ball_progress": 1.0}},
        "n_steps": 64, "batch_size": 160, "n_epochs": 1,
        "policy_kwargs": "dict(net_arch=[16])"}}))
    protocol = tmp_path / "protocol.yml"
    protocol.write_text(yaml.safe_dump({"ppo": {env: {
        "eval_freq": 1280,
        "selfplay": {"n_games": 2, "warmup_opponent": "random", "warmup_timesteps": 640,
                     "snapshot_every": 320, "pool_size": 2, "eval_matches": 1}}}}))
    result = train("OmniSoccer5v5-v0", "ppo", config_path=zoo, protocol_path=protocol,
                   runs_dir=tmp_path / "runs", progress=False)
    meta = json.loads((result.run_dir / "meta.json").read_text())
    assert meta["kind"] == "team" and meta["robots"] == 5
    assert any(label.startswith("self@") for label in meta["opponents_served"])
    assert meta["learning_curve"]
    code = main(["evaluate", "OmniSoccer5v5-v0", "--agent", str(result.checkpoint),
                 "--episodes", "1", "--no-progress",
                 "--env-kwargs", json.dumps({"match_seconds": 2.0})])
    assert code == 0


def test_shipped_configs_are_zoo_files_that_parse_for_every_env_they_name():
    protocol = yaml.safe_load((CONFIG_DIR / "protocol.yml").read_text())
    for algo, zoo_algo in ZOO_ALGOS.items():
        path = CONFIG_DIR / f"{zoo_algo}.yml"
        for env_id in yaml.safe_load(path.read_text()):
            config = load_train_config(env_id, algo)
            assert config.n_timesteps > 0 and config.algo == algo
            assert config.config_file == f"agents/configs/{zoo_algo}.yml"
            assert env_id in protocol[algo], f"protocol.yml lacks {algo} {env_id}"
    assert load_train_config("OmniSoccer5v5-v0", "ppo").selfplay["warmup_opponent"] == "idle"


def test_keys_the_zoo_would_choke_on_are_refused(tmp_path):
    path = tmp_path / "ppo.yml"
    base = {"n_timesteps": 10, "policy": "MlpPolicy"}
    path.write_text(yaml.safe_dump({MAV: {**base, "eval_freq": 100}}))
    with pytest.raises(ValueError, match="protocol.yml"):
        load_train_config("MAVWaypoint-v0", "ppo", path)
    path.write_text(yaml.safe_dump({MAV: {**base, "frame_stack": 4}}))
    with pytest.raises(ValueError, match="not supported"):
        load_train_config("MAVWaypoint-v0", "ppo", path)
    path.write_text(yaml.safe_dump({"mavsoccer/OmniGoTo-v0": {"n_timesteps": 10}}))
    with pytest.raises(ValueError, match="no entry for 'mavsoccer/MAVWaypoint-v0'"):
        load_train_config("MAVWaypoint-v0", "ppo", path)


def test_policy_kwargs_strings_are_parsed_never_evaluated():
    text = "dict(net_arch=dict(pi=[64], vf=[64]), activation_fn=nn.ReLU, log_std_init=-2)"
    plain = parse_policy_kwargs(text)
    assert plain == {"net_arch": {"pi": [64], "vf": [64]}, "activation_fn": "relu",
                     "log_std_init": -2}
    assert parse_policy_kwargs(format_policy_kwargs(plain)) == plain
    for bad in ("dict(x=__import__('os').system('true'))", "dict(activation_fn=nn.Module)",
                "print(1)"):
        with pytest.raises(ValueError):
            parse_policy_kwargs(bad)


def test_rl_zoo3_trains_the_shipped_config_as_it_is(tmp_path):
    """RL Zoo3's own command line on our env and our YAML: one PPO rollout (8 envs x 512)."""
    command = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo",
               "--env", "mavsoccer/OmniGoTo-v0", "--gym-packages", "mavsoccer.envs",
               "--conf-file", str(CONFIG_DIR / "ppo.yml"), "-n", "4096", "--seed", "0",
               "--num-threads", "1", "--eval-freq", "-1", "-f", str(tmp_path)]
    result = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    run = tmp_path / "ppo" / "mavsoccer-OmniGoTo-v0_1"
    assert (run / "mavsoccer-OmniGoTo-v0" / "config.yml").is_file()
    from stable_baselines3 import PPO

    model = PPO.load(run / "mavsoccer-OmniGoTo-v0.zip", device="cpu")
    assert model.num_timesteps == 4096 and model.n_envs == 8


def test_the_learning_curve_plots_the_return_and_the_episode_length_beside_it(tmp_path):
    import matplotlib.image as mpimg

    from mavsoccer.agents.train import plot_learning_curve

    steps = np.array([1000, 2000, 3000])
    results = np.array([[1.0, 1.2], [1.5, 1.7], [2.0, 2.1]])
    lengths = np.array([[60, 62], [55, 57], [50, 52]])
    both = tmp_path / "both.npz"
    np.savez(both, timesteps=steps, results=results, ep_lengths=lengths)
    alone = tmp_path / "alone.npz"
    np.savez(alone, timesteps=steps, results=results)
    wide = mpimg.imread(plot_learning_curve(both, tmp_path / "both.png", "run"))
    narrow = mpimg.imread(plot_learning_curve(alone, tmp_path / "alone.png", "run"))
    # Two panels side by side with the lengths, one without: twice as wide, as tall.
    assert wide.shape[0] == narrow.shape[0] and wide.shape[1] == 2 * narrow.shape[1]
    assert plot_learning_curve(tmp_path / "missing.npz", tmp_path / "x.png", "run") is None
