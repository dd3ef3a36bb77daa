"""Sweeps: parameters parse against the env, every entry is played at every value."""

from __future__ import annotations

import json

import pytest

from mavsoccer.agents.cli import main
from mavsoccer.agents.executor import ProcessExecutor, SerialExecutor
from mavsoccer.agents.sweep import parse_param, run_sweep

GOTO = "mavsoccer/OmniGoTo-v0"


def test_parse_param_checks_the_name_against_the_env_and_the_values_against_its_configs():
    param, values = parse_param("latency_frames=0,2,7", "OmniGoTo")
    assert param.name == "latency_frames" and values == [0, 2, 7]
    assert param.to_kwargs(7)["latency"].vision_frames == 7
    assert parse_param("wind=none,moderate", "MAVWaypoint")[1] == ["none", "moderate"]
    with pytest.raises(ValueError, match="not a sweep parameter of mavsoccer/OmniGoTo-v0"):
        parse_param("wind=none", "OmniGoTo")
    with pytest.raises(ValueError, match="name=v1,v2"):
        parse_param("latency_frames", "OmniGoTo")
    with pytest.raises(ValueError, match="bad value"):
        parse_param("variation_scale=-1", "OmniGoTo")


def test_a_sweep_plays_every_entry_at_every_value_the_same_on_any_executor(tmp_path):
    param, values = parse_param("latency_frames=0,7", GOTO)
    reports = [run_sweep(GOTO, param, values, tmp_path / name, agents=["naive_goto",
                         "odometry_goto"], episodes=2, executor=executor, progress=False)
               for name, executor in (("serial", SerialExecutor()),
                                      ("workers", ProcessExecutor(2)))]
    assert reports[0]["entries"] == reports[1]["entries"]
    curves = reports[0]["entries"]
    assert set(curves) == {"naive_goto", "odometry_goto"}
    for curve in curves.values():
        assert curve["values"] == [0, 7]
        assert all(m["final_error_m"]["n"] == 2 for m in curve["metrics"])
    # the delay matters to the latency-blind controller: its two points differ
    naive = curves["naive_goto"]["metrics"]
    assert naive[0]["final_error_m"]["estimate"] != naive[1]["final_error_m"]["estimate"]
    png = tmp_path / "serial" / "sweep_OmniGoTo-v0_latency_frames.png"
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_the_sweep_command_writes_json_markdown_and_png(tmp_path, capsys):
    code = main(["sweep", "MAVWaypoint", "--param", "estimator=truth,ekf", "--episodes", "1",
                 "--only", "guidance", "--out", str(tmp_path), "--workers", "1",
                 "--no-progress"])
    assert code == 0
    report = json.loads((tmp_path / "sweep_MAVWaypoint-v0_estimator.json").read_text())
    assert report["values"] == ["truth", "ekf"] and list(report["entries"]) == ["guidance"]
    assert "estimator=truth" in capsys.readouterr().out
    assert main(["sweep", "MAVWaypoint", "--param", "latency_frames=1"]) == 2
