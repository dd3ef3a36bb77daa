"""The shipped checkpoints: each loads safely, plays its env and says how it was made."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import mavsoccer.envs  # noqa: F401  (registers the ids)
from mavsoccer.agents.checkpoints import read_checkpoint_meta
from mavsoccer.agents.leaderboard import TASKS
from mavsoccer.agents.policy_agent import checkpoint_agent
from mavsoccer.agents.zoo import install_run, zoo_entries

# What the SB3 issue asks the zoo to hold (agents/configs/<algo>.yml has their budgets).
REQUIRED = {
    "ppo-MAVWaypoint": "mavsoccer/MAVWaypoint-v0",
    "sac-MAVWaypoint": "mavsoccer/MAVWaypoint-v0",
    "ppo-OmniDrive": "mavsoccer/OmniDrive-v0",
    "ppo-OmniGoTo": "mavsoccer/OmniGoTo-v0",
    "ppo-OmniNavigate": "mavsoccer/OmniNavigate-v0",
    "ppo-team-OmniSoccer5v5": "mavsoccer/OmniSoccer5v5-v0",
}
ENTRIES = zoo_entries()


def test_the_zoo_holds_every_required_agent():
    missing = sorted(set(REQUIRED) - set(ENTRIES))
    assert not missing, f"agents/zoo lacks {missing}"
    for name, env_id in REQUIRED.items():
        assert ENTRIES[name].env_id == env_id


# Entries learnt by imitation (agents/imitation.py) record an ImitationConfig, not an RL Zoo3 run.
TRAINED = sorted(n for n, e in ENTRIES.items() if "imitation" not in e.meta)
IMITATED = sorted(n for n, e in ENTRIES.items() if "imitation" in e.meta)


@pytest.mark.parametrize("name", sorted(ENTRIES))
def test_an_entry_records_how_it_was_made(name):
    entry = ENTRIES[name]
    record = "imitation" if name in IMITATED else "config"
    for key in ("env_id", "seed", "timesteps", "wall_time_s", "command", record):
        assert key in entry.meta, f"{name}/meta.json lacks {key}"
    assert entry.meta["timesteps"] > 0 and entry.meta["wall_time_s"] > 0
    assert (entry.folder / "learning_curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # The model is one of ours: its description is plain data inside the zip.
    algo = entry.meta["algo"] if name in IMITATED else entry.meta["config"]["algo"]
    assert read_checkpoint_meta(entry.checkpoint)["algo"] == algo
    if name not in IMITATED:
        assert (entry.folder / "config.yaml").is_file()


@pytest.mark.parametrize("name", IMITATED)
def test_an_imitated_entry_records_the_config_and_command_that_remake_it(name):
    from mavsoccer.agents.imitation import ImitationConfig, imitation_command

    meta = ENTRIES[name].meta
    record = dict(meta["imitation"])
    record["opponents"], record["net_arch"] = tuple(record["opponents"]), tuple(record["net_arch"])
    config = ImitationConfig(**record)
    assert meta["command"] == imitation_command(config)
    # The command is one the CLI takes, with this config's values.
    from mavsoccer.agents.cli import build_parser

    args = build_parser().parse_args(meta["command"].split()[1:])
    assert (args.seed, args.demo_matches, args.dagger_rounds, args.dagger_matches, args.epochs,
            tuple(args.net_arch)) == (config.seed, config.demo_matches, config.dagger_rounds,
                                      config.dagger_matches, config.epochs, config.net_arch)
    assert meta["timesteps"] == meta["rounds"][-1]["rows"]
    assert len(meta["rounds"]) == config.dagger_rounds + 1


@pytest.mark.parametrize("name", TRAINED)
def test_an_entry_names_its_config_and_its_record_loads_as_an_rl_zoo3_file(name):
    from mavsoccer.agents.recipe import CONFIG_DIR, load_train_config

    entry = ENTRIES[name]
    recorded = entry.meta["config"]
    assert (CONFIG_DIR.parent.parent / recorded["config_file"]).is_file()
    config = load_train_config(entry.env_id, recorded["algo"], entry.folder / "config.yaml")
    for key in ("n_timesteps", "policy", "n_envs", "normalize", "env_kwargs", "hyperparams",
                "policy_kwargs"):
        assert getattr(config, key) == recorded[key], (name, key)


@pytest.mark.parametrize("name", sorted(ENTRIES))
def test_an_entry_plays_the_task_the_leaderboard_scores(name):
    entry = ENTRIES[name]
    if entry.kind == "team":
        # A team plays the round robin's matches: the per-robot policy on all five robots.
        env = gym.make(entry.env_id, opponent="idle")
    else:
        task = next(t for t in TASKS.values() if t.env_id == entry.env_id)
        # A kwargs mismatch would make the leaderboard skip the entry.
        assert entry.env_kwargs == dict(task.env_kwargs)
        env = gym.make(entry.env_id, **entry.env_kwargs)
    try:
        agent = checkpoint_agent(env, entry.checkpoint)  # as the leaderboard plays it
        obs, info = env.reset(seed=3)
        agent.reset(seed=3)
        for _ in range(5):
            action = agent.act(obs, info)
            assert env.action_space.contains(action)
            obs, reward, terminated, truncated, info = env.step(action)
            assert np.isfinite(reward) and np.all(np.isfinite(obs))
            if terminated or truncated:
                break
    finally:
        env.close()


def test_install_run_copies_a_run_and_refuses_one_without_a_model(tmp_path):
    source = ENTRIES[TRAINED[0]] if TRAINED else pytest.skip("no trained entry")
    run = tmp_path / "run"
    run.mkdir()
    for file in ("model.zip", "meta.json", "config.yaml", "learning_curve.png"):
        (run / file).write_bytes((source.folder / file).read_bytes())
    installed = install_run(run, "copy", zoo_dir=tmp_path / "zoo")
    assert installed.meta == source.meta
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ValueError, match="no model.zip"):
        install_run(empty, "nothing", zoo_dir=tmp_path / "zoo")
