"""``--resume``: a run stopped at a checkpoint continues with its timestep count, learning-rate
schedule, optimizer, normalisation statistics and (5v5) opponent pool, as if never stopped."""

from __future__ import annotations

import io
import json
import zipfile

import pytest
import yaml

pytest.importorskip("stable_baselines3")
import torch  # noqa: E402

from mavsoccer.agents.cli import main  # noqa: E402
from mavsoccer.agents.resume import RESUME_DIR, load_state  # noqa: E402
from mavsoccer.agents.train import train  # noqa: E402

MAV = "mavsoccer/MAVWaypoint-v0"
N_ENVS, N_STEPS, ROLLOUTS = 2, 64, 4
ROLLOUT = N_ENVS * N_STEPS
BUDGET = ROLLOUT * ROLLOUTS
LR0 = 1e-3


@pytest.fixture()
def mav_ppo(tmp_path):
    zoo = tmp_path / "ppo.yml"
    zoo.write_text(yaml.safe_dump({MAV: {
        "n_timesteps": BUDGET, "policy": "MlpPolicy", "n_envs": N_ENVS,
        "normalize": {"norm_obs": True, "norm_reward": True}, "n_steps": N_STEPS,
        "batch_size": 64, "n_epochs": 2, "learning_rate": f"lin_{LR0}",
        "env_kwargs": {"time_limit_s": 10.0}, "policy_kwargs": "dict(net_arch=[16])"}}))
    protocol = tmp_path / "protocol.yml"
    protocol.write_text(yaml.safe_dump({"ppo": {MAV: {"eval_freq": 2 * ROLLOUT,
                                                      "eval_episodes": 1}}}))
    return zoo, protocol


def _adam_steps(run_dir) -> list[float]:
    with zipfile.ZipFile(run_dir / RESUME_DIR / "model.zip") as archive:
        state = torch.load(io.BytesIO(archive.read("policy.optimizer.pth")), weights_only=True)
    return [float(s["step"]) for s in state["state"].values()]


def test_a_stopped_and_resumed_run_carries_every_quantity_over(mav_ppo, tmp_path):
    zoo, protocol = mav_ppo
    common = dict(config_path=zoo, protocol_path=protocol, progress=False,
                  checkpoint_every=ROLLOUT)
    whole = train(MAV, "ppo", runs_dir=tmp_path / "a", **common)
    first = train(MAV, "ppo", runs_dir=tmp_path / "b", stop_after=2 * ROLLOUT, **common)
    assert first.timesteps == 2 * ROLLOUT
    stage1 = load_state(first.run_dir)
    assert stage1["timesteps"] == 2 * ROLLOUT and not stage1["stages"][-1]["finished"]
    assert json.loads((first.run_dir / "meta.json").read_text())["finished"] is False

    code = main(["train", MAV, "--algo", "ppo", "--resume", str(first.run_dir),
                 "--checkpoint-every", str(ROLLOUT), "--no-progress"])
    assert code == 0
    full, resumed = load_state(whole.run_dir), load_state(first.run_dir)

    # Timestep count: the resumed run ends at the same budget, in two recorded stages.
    assert full["timesteps"] == resumed["timesteps"] == BUDGET
    assert [(s["from"], s["to"]) for s in resumed["stages"]] == [(0, 2 * ROLLOUT),
                                                                   (2 * ROLLOUT, BUDGET)]
    meta = json.loads((first.run_dir / "meta.json").read_text())
    assert meta["timesteps"] == BUDGET and meta["finished"] and meta["budget_timesteps"] == BUDGET
    assert meta["wall_time_s"] == pytest.approx(sum(s["wall_time_s"] for s in meta["stages"]),
                                                abs=0.11)
    # Learning-rate schedule: at every checkpoint the rate is lin(1 - t / budget); a schedule
    # restarted by the resume would be back at its start after 2 rollouts.
    for log in (full["log"], resumed["log"]):
        assert [e["timesteps"] for e in log] == [ROLLOUT * k for k in range(1, ROLLOUTS + 1)]
        for entry in log:
            assert entry["learning_rate"] == pytest.approx(LR0 * (1 - entry["timesteps"]
                                                                  / BUDGET), abs=1e-12)
    # Optimizer: Adam's step counts of the two runs agree (a fresh optimizer would have half).
    assert _adam_steps(first.run_dir) == _adam_steps(whole.run_dir)
    assert min(_adam_steps(whole.run_dir)) > 0
    # Normalisation statistics: every step of both stages is counted; the resumed training env
    # counts one more reset's observations (N_ENVS), the returns' statistics exactly the same.
    obs_full, obs_res = full["vecnormalize"]["obs_rms"], resumed["vecnormalize"]["obs_rms"]
    assert obs_res["count"] == pytest.approx(obs_full["count"] + N_ENVS)
    assert resumed["vecnormalize"]["ret_rms"]["count"] == pytest.approx(
        full["vecnormalize"]["ret_rms"]["count"])
    # The validation curve continues: the first stage's evaluation is kept, the second's added.
    import numpy as np

    steps = np.load(first.run_dir / "evaluations.npz")["timesteps"].tolist()
    assert steps == np.load(whole.run_dir / "evaluations.npz")["timesteps"].tolist()
    assert len(steps) == 2


def test_resume_refuses_a_different_run_or_budget_and_a_finished_run(mav_ppo, tmp_path, capsys):
    zoo, protocol = mav_ppo
    run = train(MAV, "ppo", config_path=zoo, protocol_path=protocol, progress=False,
                runs_dir=tmp_path / "r", checkpoint_every=ROLLOUT, stop_after=ROLLOUT)
    for argv, message in (
        (["OmniGoTo-v0", "--algo", "ppo"], "is a run of mavsoccer/MAVWaypoint-v0"),
        ([MAV, "--algo", "sac"], "is a run of"),
        ([MAV, "--algo", "ppo", "--timesteps", "99"], "cannot change a resumed run's budget"),
        ([MAV, "--algo", "ppo", "--config", str(zoo)], "keeps its recorded config"),
    ):
        assert main(["train", *argv, "--resume", str(run.run_dir), "--no-progress"]) == 2
        assert message in capsys.readouterr().err
    assert main(["train", MAV, "--algo", "ppo", "--resume", str(tmp_path), "--no-progress"]) == 2
    assert "no checkpoint to resume from" in capsys.readouterr().err
    train(MAV, "ppo", resume=run.run_dir, progress=False, checkpoint_every=ROLLOUT)
    assert main(["train", MAV, "--algo", "ppo", "--resume", str(run.run_dir)]) == 2
    assert "already ran its budget" in capsys.readouterr().err


SOCCER = "mavsoccer/OmniSoccer5v5-v0"


def test_self_play_resumes_its_pool_clocks_and_curve(tmp_path):
    zoo = tmp_path / "ppo.yml"
    zoo.write_text(yaml.safe_dump({SOCCER: {
        "n_timesteps": 1280, "policy": "MlpPolicy",
        "normalize": {"norm_obs": True, "norm_reward": False},
        "env_kwargs": {"match_seconds": 2.0, "reward": {"ball_progress": 1.0}},
        "n_steps": 64, "batch_size": 160, "n_epochs": 1, "learning_rate": "lin_1e-3",
        "policy_kwargs": "dict(net_arch=[16])"}}))
    protocol = tmp_path / "protocol.yml"
    protocol.write_text(yaml.safe_dump({"ppo": {SOCCER: {
        "eval_freq": 640,
        "selfplay": {"n_games": 2, "warmup_opponent": "random", "warmup_timesteps": 640,
                     "snapshot_every": 320, "pool_size": 2, "eval_matches": 1}}}}))
    # 2 games x 5 robots x 64 steps: a rollout is 640 robot steps; stop after the first.
    first = train(SOCCER, "ppo", config_path=zoo, protocol_path=protocol, progress=False,
                  runs_dir=tmp_path / "runs", checkpoint_every=640, stop_after=640)
    stage1 = load_state(first.run_dir)
    assert stage1["timesteps"] == 640
    assert [s["label"] for s in stage1["pool"]["snapshots"]] == ["self@640"]
    assert stage1["selfplay"]["next_snapshot"] == 960
    curve1 = stage1["selfplay"]["learning_curve"]
    assert [t for t, _ in curve1] == [640]
    served1 = stage1["pool"]["served"]

    # The restored pool holds the snapshot's own weights and normaliser.
    from mavsoccer.agents.selfplay import _load_snapshots

    folder = first.run_dir / RESUME_DIR
    [snapshot] = _load_snapshots(folder, stage1["pool"])
    saved = torch.load(folder / "pool_self_640.pth", weights_only=True)
    assert snapshot.label == "self@640" and set(snapshot.weights) == set(saved)
    assert all(torch.equal(saved[k], snapshot.weights[k]) for k in saved)
    assert snapshot.normalizer is not None and stage1["pool"]["timesteps"] == 640

    train(SOCCER, "ppo", resume=first.run_dir, progress=False, checkpoint_every=640)
    final = load_state(first.run_dir)
    meta = json.loads((first.run_dir / "meta.json").read_text())
    assert final["timesteps"] == meta["timesteps"] == 1280 and len(meta["stages"]) == 2
    # The snapshot clock went on from 960 (a restarted clock would snapshot at once, self@650).
    assert [s["label"] for s in final["pool"]["snapshots"]] == ["self@960", "self@1280"]
    assert sorted(p.name for p in folder.glob("pool_*.pth")) == ["pool_self_1280.pth",
                                                                 "pool_self_960.pth"]
    assert meta["learning_curve"][0] == curve1[0] and [t for t, _ in meta["learning_curve"]] \
        == [640, 1280]
    assert all(meta["opponents_served"][k] >= v for k, v in served1.items())


def test_a_killed_run_resumes_from_its_last_checkpoint(mav_ppo, tmp_path):
    """SIGKILL after the first checkpoints (no clean-up runs), then ``--resume``."""
    import os
    import signal
    import subprocess
    import sys
    import time

    zoo, protocol = mav_ppo
    runs = tmp_path / "runs"
    # A budget long enough that the kill lands mid-run; checkpoints every rollout.
    big = zoo.parent / "big.yml"
    entry = yaml.safe_load(zoo.read_text())
    entry[MAV]["n_timesteps"] = 100 * ROLLOUT
    big.write_text(yaml.safe_dump(entry))
    command = [sys.executable, "-m", "mavsoccer.agents.cli", "train", MAV, "--algo", "ppo",
               "--config", str(big), "--protocol", str(protocol), "--runs-dir", str(runs),
               "--checkpoint-every", str(ROLLOUT), "--no-progress"]
    run_dir = runs / "MAVWaypoint-v0" / "ppo" / "0"
    state_path = run_dir / RESUME_DIR / "state.json"
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and process.poll() is None:
            if state_path.is_file() and json.loads(state_path.read_text())["timesteps"] \
                    >= 2 * ROLLOUT:
                break
            time.sleep(0.2)
        assert process.poll() is None, process.stderr.read().decode()[-2000:]
        os.kill(process.pid, signal.SIGKILL)
    finally:
        process.wait()
    assert not (run_dir / "meta.json").exists()  # it never finished
    killed_at = load_state(run_dir)["timesteps"]
    assert killed_at >= 2 * ROLLOUT and killed_at % ROLLOUT == 0
    result = train(MAV, "ppo", resume=run_dir, progress=False, checkpoint_every=ROLLOUT,
                   stop_after=2 * ROLLOUT)
    state = load_state(run_dir)
    assert state["stages"][0]["to"] == killed_at and state["stages"][1]["from"] == killed_at
    assert result.timesteps == state["timesteps"] == killed_at + 2 * ROLLOUT
    assert state["log"][-1]["learning_rate"] == pytest.approx(
        LR0 * (1 - state["timesteps"] / (100 * ROLLOUT)), abs=1e-12)


def test_a_cut_short_evaluation_file_does_not_stop_a_resume(tmp_path):
    """A kill while SB3's EvalCallback writes evaluations.npz leaves it cut short: the resume
    warns and starts the curve afresh; a whole file is carried into the callback."""
    import numpy as np
    from stable_baselines3.common.callbacks import EvalCallback

    from mavsoccer.agents.train import _restore_evaluations

    class _Experiment:
        def __init__(self) -> None:
            self.callbacks = [EvalCallback.__new__(EvalCallback)]
            self.callbacks[0].evaluations_timesteps = []

    path = tmp_path / "evaluations.npz"
    np.savez(path, timesteps=np.array([64, 128]), results=np.array([[1.0, 2.0], [3.0, 5.0]]),
             ep_lengths=np.array([[10, 10], [12, 12]]))
    whole = _Experiment()
    _restore_evaluations(whole, tmp_path)
    assert whole.callbacks[0].evaluations_timesteps == [64, 128]
    assert whole.callbacks[0].best_mean_reward == 4.0
    path.write_bytes(path.read_bytes()[:40])  # cut short
    cut = _Experiment()
    with pytest.warns(RuntimeWarning, match="unreadable"):
        _restore_evaluations(cut, tmp_path)
    assert cut.callbacks[0].evaluations_timesteps == []
