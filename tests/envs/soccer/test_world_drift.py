"""The chapter's drift experiment (Pruter et al. 2007, Sect. 2.2, Figs. 5-6): robots driven
open loop 1 m in 12 directions drift by a few degrees, systematically -- each robot its own
curve, the same from wherever it starts, growing with speed -- and an ideal robot's drift is
no robot's own: it has the drive's symmetries."""

from __future__ import annotations

import numpy as np
import pytest

from mavsoccer.agents.reproduce.soccer_drift import REPEAT_STARTS, drift_tables
from mavsoccer.envs.soccer.drive import VariationConfig
from mavsoccer.envs.soccer.open_loop import drift_directions


@pytest.fixture(scope="module")
def held():
    """Stage 2 (orientation held by the rear wheel) for robots 0-2 at 0.5 and 1 m/s."""
    return drift_tables(range(3), speeds=(0.5, 1.0))["compensated"]


def test_default_robots_drift_a_few_degrees_depending_on_direction(held):
    peaks = np.abs(held[:, 0]).max(axis=1)  # 0.5 m/s, per robot
    assert np.all((1.0 <= peaks) & (peaks <= 8.0)), peaks  # Fig. 6: a few degrees
    assert np.all(held[:, 0].std(axis=1) > 0.4)  # direction-dependent


def test_the_drift_grows_with_speed(held):
    slow, fast = np.abs(held[:, 0]).max(axis=1), np.abs(held[:, 1]).max(axis=1)
    assert np.all(fast > 1.3 * slow), (slow, fast)


def test_robots_differ_in_their_drift(held):
    for a in range(3):
        for b in range(a):
            assert np.abs(held[a, 0] - held[b, 0]).max() > 1.0


def test_a_robots_drift_repeats_from_other_start_poses(held):
    """The same robot, started elsewhere on the field and turned: the same curve."""
    for start in REPEAT_STARTS[1:]:
        again = drift_tables((1,), speeds=(0.5,), start=start)["compensated"][0, 0]
        assert np.abs(again - held[1, 0]).max() < 0.1 * np.abs(held[1, 0]).max()


def test_an_ideal_robot_drifts_with_the_drives_symmetry():
    """Three identical wheels 120 degrees apart: the drift repeats every 120 degrees, and the
    layout's mirror symmetry about the x axis (wheels at +-60 and 180 degrees) makes it odd
    in phi; the robot seed changes nothing. (An ideal robot still drifts a little where one
    wheel must carry a start that slips.)"""
    ideal = VariationConfig.none()
    drift = np.array([r.drift_deg for r in drift_directions(0, variation=ideal)])
    np.testing.assert_allclose(drift, np.roll(drift, 4), atol=0.05)  # +120 degrees
    np.testing.assert_allclose(drift, -np.roll(drift[::-1], 1), atol=0.05)  # phi -> -phi
    assert np.abs(drift[[0, 2, 4]]).max() < 0.05  # along a wheel's axis or between two
    other = np.array([r.drift_deg for r in drift_directions(5, variation=ideal)])
    np.testing.assert_array_equal(drift, other)


def test_the_soccer_drift_reproduction_writes_its_figure_and_rows(tmp_path):
    from mavsoccer.agents.reproduce import load_reproduction

    rep = load_reproduction("soccer-drift")(tmp_path, quick=True)
    assert [f.name for f in rep.figures] == ["soccer_drift.png"]
    assert (tmp_path / "soccer_drift.png").stat().st_size > 10_000
    quantities = " ".join(row.quantity for row in rep.rows)
    assert "open loop" in quantities and "delta alpha" in quantities
    assert "repeat" in quantities
    assert any("Fig. 6" in row.paper for row in rep.rows)
    for row in rep.rows:  # the Markdown table has no stray column separators
        assert "|" not in row.quantity + row.ours + row.paper + row.note


@pytest.mark.parametrize("speed, offset_deg", [(0.3, 10.0), (0.5, -8.0)])
def test_circle_drift_reads_a_commanded_direction_error(speed, offset_deg):
    """OmniDrive's ``circle_drift_deg`` (the chapter's Fig. 5 measurement, where the run
    crosses a circle around its start): an ideal robot driven open loop off the commanded
    direction by a known angle, gently enough not to slip, reads that angle; a slow run whose
    3 s cover less than 2 m still crosses its (smaller) circle."""
    import math

    import gymnasium as gym

    import mavsoccer.envs  # noqa: F401

    env = gym.make("mavsoccer/OmniDrive-v0", variation="none", latency="ideal",
                   vision="ideal")
    try:
        phi = 0.3
        env.reset(seed=1, options={"direction": phi, "speed": speed})
        aim = phi + math.radians(offset_deg)
        max_speed = env.unwrapped.config.robot.max_speed
        action = np.array([math.cos(aim), math.sin(aim), 0.0], dtype=np.float32) * (
            speed / max_speed)
        while True:
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                break
        metrics = env.unwrapped.episode_metrics()
    finally:
        env.close()
    assert abs(metrics["circle_drift_deg"] - abs(offset_deg)) < 1.0, metrics
