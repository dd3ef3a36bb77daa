"""The ``mavsoccer`` command line does what the README says."""

from __future__ import annotations

import json

import pytest

from mavsoccer.agents.cli import main


def test_list_names_every_env_agent_and_reproduction(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    for name in ("mavsoccer/MAVWaypoint-v0", "mavsoccer/OmniSoccer5v5-v0", "guidance",
                 "scripted_team", "mav-ekf", "soccer-latency"):
        assert name in out


def test_evaluate_writes_the_documented_json(tmp_path, capsys):
    out = tmp_path / "eval.json"
    code = main(["evaluate", "MAVWaypoint-v0", "--agent", "guidance", "--episodes", "2",
                 "--seed", "7", "--json", str(out), "--no-progress",
                 "--env-kwargs", json.dumps({"time_limit_s": 20.0})])
    assert code == 0
    result = json.loads(out.read_text())
    assert result["env_id"] == "mavsoccer/MAVWaypoint-v0"
    assert result["agent"] == "guidance"
    assert [ep["seed"] for ep in result["episodes"]] == [7, 8]
    for key in ("return", "length", "completed", "time_s", "cross_track_m", "roll_rms_deg",
                "pitch_rms_deg", "course_rms_deg", "position_rms_m"):
        assert key in result["episodes"][0]
        assert key in result["summary"]
    assert result["summary"]["time_s"] == pytest.approx(20.0)  # truncated at the given limit
    assert "| **mean** |" in capsys.readouterr().out


def test_evaluate_is_reproducible_for_a_seed(tmp_path):
    paths = [tmp_path / "a.json", tmp_path / "b.json"]
    for path in paths:
        main(["evaluate", "MAVWaypoint-v0", "--agent", "random", "--episodes", "1", "--seed",
              "3", "--json", str(path), "--no-progress"])
    first, second = (json.loads(p.read_text()) for p in paths)
    assert first["episodes"] == second["episodes"]


@pytest.mark.parametrize("argv, message", [
    (["evaluate", "MAVWaypoint-v0", "--agent", "nobody"], "unknown agent 'nobody'"),
    (["evaluate", "NoSuchEnv-v9", "--agent", "random"], "unknown env id"),
    (["evaluate", "MAVWaypoint-v0", "--agent", "random", "--env-kwargs", "[1]"],
     "must be a JSON object"),
    (["evaluate", "MAVWaypoint-v0", "--agent", "random", "--episodes", "0"], "episodes must be"),
    (["evaluate", "MAVWaypoint-v0", "--agent", "random", "--env-kwargs",
      '{"estimator": "magic"}'], "estimator must be one of"),
    (["reproduce", "no-such-figure"], "unknown reproduction"),
])
def test_bad_input_gets_a_clear_error_and_exit_code_2(argv, message, capsys):
    assert main(argv) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("name", ["mav-ekf", "ga-planner", "soccer-drift", "soccer-latency",
                                  "som-drift", "mlp-latency", "navigate", "scripted-team"])
def test_quick_reproductions_write_pngs_and_rows(name, tmp_path, capsys):
    assert main(["reproduce", name, "--out", str(tmp_path), "--quick"]) == 0
    assert list(tmp_path.glob("*.png"))
    report = (tmp_path / f"{name}.md").read_text()
    assert "| quantity | ours | paper | note |" in report


def test_demo_writes_a_png(tmp_path):
    out = tmp_path / "demo.png"
    assert main(["demo", "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ------------------------------------------------------------------ input checked before work
@pytest.fixture()
def no_work(monkeypatch):
    """Every command's work function fails the test if it is reached."""
    import mavsoccer.agents.demo as demo
    import mavsoccer.agents.evaluate as evaluate
    import mavsoccer.agents.leaderboard as leaderboard
    import mavsoccer.agents.reproduce as reproduce
    import mavsoccer.agents.train as train

    def work(*args, **kwargs):
        raise AssertionError("work started before the input was checked")

    for module, name in ((evaluate, "evaluate_agent"), (train, "train"),
                         (leaderboard, "run_leaderboard"), (reproduce, "load_reproduction"),
                         (demo, "fly_demo")):
        monkeypatch.setattr(module, name, work)


def _blocked(tmp_path):
    """A path no one can write: its parent is a regular file (refused even for root)."""
    (tmp_path / "a-file").write_text("keep me")
    return tmp_path / "a-file" / "x"


@pytest.mark.parametrize("case, message", [
    ("env_kwarg", "takes no keyword argument 'latncy'; accepted: "),
    ("env_kwarg_value", "unknown latency profile 'papr'"),
    ("json_blocked", "--json"),
    ("json_proc", "--json /proc/mavsoccer-x.json: cannot write there"),
    ("json_dir", "is a directory"),
    ("negative_seed", "--seed must be >= 0"),
    ("huge_seed", "runs past the largest seed"),
    ("zero_episodes", "--episodes must be >= 1"),
    ("agent_env", "agent 'guidance' plays mavsoccer/MAVWaypoint-v0, not mavsoccer/OmniGoTo-v0"),
    ("train_seed", "--seed must be >= 0"),
    ("train_timesteps", "--timesteps must be >= 1"),
    ("train_no_entry", "has no entry for 'mavsoccer/OmniGoTo-v0'"),
    ("train_runs_dir", "--runs-dir"),
    ("leaderboard_workers", "--workers must be >= 1"),
    ("leaderboard_episodes", "--episodes must be >= 1"),
    ("leaderboard_out", "--out"),
    ("reproduce_out", "--out"),
    ("demo_out", "is a directory"),
    ("demo_seed", "--seed must be >= 0"),
])
def test_every_input_is_checked_before_any_work(case, message, tmp_path, no_work, capsys):
    blocked = str(_blocked(tmp_path))
    goto = ["evaluate", "OmniGoTo-v0", "--agent", "random", "--no-progress"]
    argv = {
        "env_kwarg": [*goto, "--env-kwargs", '{"latncy": "paper"}'],
        "env_kwarg_value": [*goto, "--env-kwargs", '{"latency": "papr"}'],
        "json_blocked": [*goto, "--json", blocked + ".json"],
        "json_proc": [*goto, "--json", "/proc/mavsoccer-x.json"],
        "json_dir": [*goto, "--json", str(tmp_path)],
        "negative_seed": [*goto, "--seed", "-1"],
        "huge_seed": [*goto, "--seed", str(2**32 - 1), "--episodes", "2"],
        "zero_episodes": [*goto, "--episodes", "0"],
        "agent_env": ["evaluate", "OmniGoTo-v0", "--agent", "guidance"],
        "train_seed": ["train", "OmniGoTo-v0", "--algo", "ppo", "--seed", "-3"],
        "train_timesteps": ["train", "OmniGoTo-v0", "--algo", "ppo", "--timesteps", "0"],
        "train_no_entry": ["train", "OmniGoTo-v0", "--algo", "td3"],
        "train_runs_dir": ["train", "OmniGoTo-v0", "--algo", "ppo", "--runs-dir", blocked],
        "leaderboard_workers": ["leaderboard", "--workers", "0", "--out", str(tmp_path)],
        "leaderboard_episodes": ["leaderboard", "--episodes", "0", "--out", str(tmp_path)],
        "leaderboard_out": ["leaderboard", "--out", blocked],
        "reproduce_out": ["reproduce", "mav-ekf", "--out", blocked],
        "demo_out": ["demo", "--out", str(tmp_path)],
        "demo_seed": ["demo", "--seed", "-1", "--out", str(tmp_path / "d.png")],
    }[case]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err
    assert err.count("\n") == 1 and err.startswith(f"mavsoccer {argv[0]}: error: ")
    assert (tmp_path / "a-file").read_text() == "keep me"  # nothing lost


def test_an_unknown_env_kwarg_names_every_accepted_one(capsys, no_work):
    assert main(["evaluate", "OmniSoccer5v5-v0", "--agent", "idle", "--env-kwargs",
                 '{"latncy": "paper"}']) == 2
    err = capsys.readouterr().err
    for name in ("latency", "match_seconds", "opponent", "team", "reward", "robot_seed"):
        assert name in err


def test_the_write_check_leaves_the_disk_as_it_was(tmp_path, no_work):
    from mavsoccer.agents.inputs import check_output_dir, check_output_file

    existing = tmp_path / "results.json"
    existing.write_text("old results")
    check_output_file(existing, "--json")  # writable: passes, and truncates nothing
    assert existing.read_text() == "old results"
    check_output_dir(tmp_path / "new" / "deep", "--out")  # creatable: passes, leaves nothing
    check_output_file(tmp_path / "other" / "x.json", "--json")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.json"]


def test_a_read_only_directory_is_refused(tmp_path, no_work, capsys):
    import os

    if os.geteuid() == 0:
        pytest.skip("root writes into read-only directories")
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        assert main(["evaluate", "OmniGoTo-v0", "--agent", "random", "--json",
                     str(folder / "x.json")]) == 2
        assert "cannot write there" in capsys.readouterr().err
    finally:
        folder.chmod(0o700)
