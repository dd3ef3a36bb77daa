"""5v5 self-play with its games in Ray actors learns exactly what it learns with local games: the
games of a run may be split into groups (one per actor) without changing a single match."""

from __future__ import annotations

import json
from functools import partial

import numpy as np
import pytest
import yaml

torch = pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")

from mavsoccer.agents.cli import main  # noqa: E402
from mavsoccer.agents.selfplay import SelfPlayConfig  # noqa: E402
from mavsoccer.agents.selfplay_games import (  # noqa: E402
    SelfPlayGames,
    game_groups,
    on_games,
    snapshot_of,
)

SOCCER = "mavsoccer/OmniSoccer5v5-v0"
SHORT = {"match_seconds": 0.3}  # 9 steps a match: several matches, hence opponent draws


def test_games_are_split_into_contiguous_groups_of_near_equal_size():
    assert game_groups(5, 2) == [(0, 3), (3, 2)]
    assert game_groups(2, 2) == [(0, 1), (1, 1)]
    assert game_groups(3, 1) == [(0, 3)]
    with pytest.raises(ValueError, match="cannot split 2 games into 3"):
        game_groups(2, 3)


def _policy(observation_space):
    from gymnasium import spaces
    from stable_baselines3.common.policies import ActorCriticPolicy

    torch.manual_seed(0)
    return ActorCriticPolicy(observation_space, spaces.Box(-1, 1, (5,), np.float32),
                             lambda _: 1e-3, net_arch=[8])


def _play(groups: list[SelfPlayGames], policy, steps: int) -> list[np.ndarray]:
    """Random actions on the groups side by side; a snapshot goes to every group at step 3.
    Each group is seeded as PPO seeds its env (``seed(3)``, the run's seed)."""
    for games in groups:
        games.seed(3)
        on_games(games, "install_policy", type(policy), policy._get_constructor_parameters())
    rng = np.random.default_rng(0)
    out = [np.concatenate([g.reset() for g in groups])]
    rows = [g.num_envs for g in groups]
    for step in range(steps):
        actions = rng.uniform(-1, 1, (sum(rows), 5)).astype(np.float32)
        parts = np.split(actions, np.cumsum(rows)[:-1])
        results = [g.step(a) for g, a in zip(groups, parts, strict=True)]
        out += [np.concatenate([r[k] for r in results]) for k in range(3)]
        if step == 3:
            for games in groups:
                on_games(games, "add_snapshot", snapshot_of(policy, None, False, "self@40"))
    return out


def test_two_groups_of_games_play_the_matches_of_one_group():
    sp = SelfPlayConfig(n_games=2, warmup_opponent="random", warmup_timesteps=40,
                        anchor_prob=0.0)
    whole = SelfPlayGames(SOCCER, SHORT, sp, 3, 2)
    split = [SelfPlayGames(SOCCER, SHORT, sp, 3, 1, first_game=g, run_games=2) for g in (0, 1)]
    policy = _policy(whole.observation_space)
    try:
        a, b = _play([whole], policy, 30), _play(split, policy, 30)
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)
        # The snapshot played (anchor_prob 0: every match after the warm-up), and so did the
        # warm-up team, in both layouts alike.
        served = whole.served()
        assert served.get("self@40", 0) >= 2 and served.get("random", 0) >= 2
        total = {k: sum(g.served().get(k, 0) for g in split) for k in served}
        assert total == served
    finally:
        whole.close()
        for games in split:
            games.close()


@pytest.fixture(scope="module")
def local_ray():
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def test_self_play_games_in_two_actors_play_the_matches_of_local_games(local_ray):
    """The 5v5 games in actors (seeded as PPO seeds them, a snapshot sent mid-run through
    ``apply``) give the arrays of the same games in this process."""
    from mavsoccer.agents.ray_vec_env import RayVecEnv
    from mavsoccer.agents.selfplay import _sum_counts

    sp = SelfPlayConfig(n_games=2, warmup_opponent="random", warmup_timesteps=40,
                        anchor_prob=0.5)
    local = SelfPlayGames(SOCCER, SHORT, sp, 3, 2)
    remote = RayVecEnv(vec_env_fns=[partial(SelfPlayGames, SOCCER, SHORT, sp, 3, 1, g, 2)
                                    for g in (0, 1)], seed_offsets=False)
    try:
        policy = _policy(local.observation_space)
        a, b = _play([local], policy, 30), _play([remote], policy, 30)
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)
        assert _sum_counts(on_games(remote, "served")) == local.served()
        assert on_games(remote, "labels") == [["self@40"], ["self@40"]]
    finally:
        local.close()
        remote.close()


def test_the_cli_refuses_env_actors_it_cannot_place(capsys):
    for argv, message in (
        ([SOCCER, "--env-actors", "2"], "--env-actors needs --ray"),
        ([SOCCER, "--ray", "--env-actors", "3"], "at most one actor per game"),
        ([SOCCER, "--ray", "--env-actors", "0"], "--env-actors must be >= 1"),
        ([SOCCER, "--seeds", "0-1", "--ray", "--env-actors", "2"], "not with --seeds"),
        (["mavsoccer/OmniGoTo-v0", "--ray"], "trains through RL Zoo3"),
    ):
        assert main(["train", *argv, "--algo", "ppo", "--no-progress"]) == 2, argv
        assert message in capsys.readouterr().err


# -------------------------------------------------------------------------------- on Ray
def _configs(tmp_path):
    zoo = tmp_path / "ppo.yml"
    zoo.write_text(yaml.safe_dump({SOCCER: {
        "n_timesteps": 360, "policy": "MlpPolicy",
        "normalize": {"norm_obs": True, "norm_reward": True},
        "env_kwargs": {**SHORT, "reward": {"goal": 1.0, "ball_progress": 1.0}},
        "n_steps": 18, "batch_size": 60, "n_epochs": 2, "learning_rate": 1e-3,
        "policy_kwargs": "dict(net_arch=[16])"}}))
    protocol = tmp_path / "protocol.yml"
    protocol.write_text(yaml.safe_dump({"ppo": {SOCCER: {
        "eval_freq": 10**6,
        "selfplay": {"n_games": 2, "warmup_opponent": "random", "warmup_timesteps": 60,
                     "snapshot_every": 60, "pool_size": 2, "anchor_prob": 0.3}}}}))
    return zoo, protocol


def _train(tmp_path, name, monkeypatch, **kwargs):
    from mavsoccer.agents import selfplay
    from mavsoccer.agents.train import train

    models = []
    make_model = selfplay.make_model

    def keep(*args, **kw):
        models.append(make_model(*args, **kw))
        return models[-1]

    monkeypatch.setattr(selfplay, "make_model", keep)
    zoo, protocol = _configs(tmp_path)
    result = train(SOCCER, "ppo", config_path=zoo, protocol_path=protocol, progress=False,
                   runs_dir=tmp_path / name, seed=1, checkpoint_every=10**6, **kwargs)
    meta = json.loads((result.run_dir / "meta.json").read_text())
    return models[0], meta


@pytest.mark.slow  # two short PPO runs, one of them on 2 actors: about 60 s on 2 loaded cores
def test_self_play_on_ray_actors_learns_what_it_learns_on_local_games(tmp_path, monkeypatch,
                                                                      local_ray):
    local, local_meta = _train(tmp_path, "local", monkeypatch)
    remote, remote_meta = _train(tmp_path, "ray", monkeypatch, env_actors=2)
    assert remote_meta["timesteps"] == local_meta["timesteps"] == 360
    # Snapshots were served on both (the warm-up ended at 60, matches start every 9 steps).
    assert remote_meta["opponents_served"] == local_meta["opponents_served"]
    assert any(k.startswith("self@") for k in local_meta["opponents_served"])
    for p, q in zip(local.policy.parameters(), remote.policy.parameters(), strict=True):
        assert torch.equal(p, q)
    buffers = local.rollout_buffer, remote.rollout_buffer
    for field in ("observations", "actions", "rewards", "episode_starts", "values",
                  "log_probs", "advantages", "returns"):
        np.testing.assert_array_equal(getattr(buffers[0], field), getattr(buffers[1], field),
                                      err_msg=field)
    norms = local.get_env(), remote.get_env()
    np.testing.assert_array_equal(norms[0].obs_rms.mean, norms[1].obs_rms.mean)
    np.testing.assert_array_equal(norms[0].ret_rms.var, norms[1].ret_rms.var)
