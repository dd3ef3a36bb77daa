"""SoccerWorld as an API: determinism, many worlds, closing, leaks, input checks, contacts,
placements, and that every pybullet call names its client."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import numpy as np
import pybullet as p
import pytest

import mavsoccer.envs.soccer.bodies as bodies_module
import mavsoccer.envs.soccer.world as world_module
import mavsoccer.envs.soccer.world_truth as world_truth_module
from mavsoccer.envs.soccer.drive import body_to_wheel_speeds
from mavsoccer.envs.soccer.field import (
    FIELD_PRESETS,
    field_preset,
    line_up_poses,
    wall_boxes,
)
from mavsoccer.envs.soccer.world import SoccerWorld


@pytest.fixture
def world():
    w = SoccerWorld(field_preset("paper"))
    yield w
    w.close()


def _random_play(world: SoccerWorld, seed: int, frames: int):
    """Random wheel set-points, kicks and dribbling for ``frames`` frames; the truth after
    every frame."""
    rng = np.random.default_rng(seed)
    n = world.n_robots
    trace = []
    for _ in range(frames):
        setpoints = rng.uniform(-80.0, 80.0, (n, 3))
        kick = np.where(rng.random(n) < 0.1, 5.0, 0.0)
        dribble = rng.random(n) < 0.5
        world.step_frame(setpoints, kick, dribble)
        trace.append(np.concatenate([world.robot_poses.ravel(), world.robot_velocities.ravel(),
                                     world.ball_position, world.ball_velocity,
                                     world.wheel_speeds.ravel(),
                                     world.encoder_ticks.ravel().astype(float)]))
    return np.array(trace)


def _assert_same_state(a: SoccerWorld, b: SoccerWorld) -> None:
    """Bit for bit: robot poses and velocities, the ball, the encoder ticks."""
    np.testing.assert_array_equal(a.robot_poses, b.robot_poses)
    np.testing.assert_array_equal(a.robot_velocities, b.robot_velocities)
    np.testing.assert_array_equal(a.ball_position, b.ball_position)
    np.testing.assert_array_equal(a.encoder_ticks, b.encoder_ticks)


def _reset(world: SoccerWorld, seed: int) -> None:
    world.reset(np.random.default_rng(seed), line_up_poses(world.field, world.n_per_team),
                np.array([0.05, -0.02]), np.array([0.4, 0.1]))


def test_field_presets_and_errors():
    paper, sslb = field_preset("paper"), field_preset("ssl-b")
    assert (paper.length, paper.width, paper.robots_per_team) == (5.0, 4.0, 5)
    assert (sslb.length, sslb.width, sslb.goal_width, sslb.robots_per_team) == (9.0, 6.0, 1.0, 6)
    with pytest.raises(ValueError, match="paper"):
        field_preset("div-c")
    for field in FIELD_PRESETS.values():
        boxes = wall_boxes(field)
        assert sum(b.goal for b in boxes) == 6 and len(boxes) == 10


def test_same_seed_gives_bit_identical_trajectories(world):
    _reset(world, 11)
    first = _random_play(world, 5, 30)
    _reset(world, 3)  # another episode in between
    _random_play(world, 9, 10)
    _reset(world, 11)
    again = _random_play(world, 5, 30)
    np.testing.assert_array_equal(first, again)
    other = SoccerWorld(field_preset("paper"))
    try:
        _reset(other, 11)
        np.testing.assert_array_equal(first, _random_play(other, 5, 30))
    finally:
        other.close()
    _reset(world, 12)  # a different robot draw drives differently
    assert not np.array_equal(first, _random_play(world, 5, 30))


def test_worlds_stepped_in_turn_do_not_disturb_each_other():
    a, b = SoccerWorld(field_preset("paper")), SoccerWorld(field_preset("ssl-b"), n_per_team=2)
    try:
        _reset(a, 1)
        _reset(b, 2)
        rng = np.random.default_rng(0)
        for _ in range(20):
            a.step_frame(rng.uniform(-50, 50, (a.n_robots, 3)))
            b.step_frame(rng.uniform(-50, 50, (b.n_robots, 3)))
        alone = SoccerWorld(field_preset("paper"))
        try:
            _reset(alone, 1)
            rng = np.random.default_rng(0)
            for _ in range(20):
                alone.step_frame(rng.uniform(-50, 50, (a.n_robots, 3)))
                rng.uniform(-50, 50, (b.n_robots, 3))
            np.testing.assert_array_equal(alone.robot_poses, a.robot_poses)
        finally:
            alone.close()
        assert a.client_id != b.client_id
    finally:
        a.close()
        b.close()


def test_two_hundred_worlds_leak_no_pybullet_connection():
    ids = []
    for _ in range(200):
        w = SoccerWorld(field_preset("paper"), n_per_team=1)
        ids.append(w.client_id)
        w.step_substep(np.zeros((2, 3)))
        w.close()
        w.close()  # twice is safe
    assert not any(p.isConnected(physicsClientId=i) for i in set(ids))
    # pybullet reuses the freed client slots: the ids stay few.
    assert len(set(ids)) <= 4


def test_closed_world_refuses_to_step(world):
    world.close()
    with pytest.raises(RuntimeError):
        world.step_substep(np.zeros((world.n_robots, 3)))


def test_bad_input_raises_value_error(world):
    n = world.n_robots
    with pytest.raises(ValueError, match="shape"):
        world.step_substep(np.zeros((n, 2)))
    with pytest.raises(ValueError, match="finite"):
        bad = np.zeros((n, 3))
        bad[2, 1] = np.nan
        world.step_frame(bad)
    with pytest.raises(ValueError):
        world.step_substep(np.zeros((n, 3)), kick_speed=np.full(n, np.inf))
    with pytest.raises(ValueError, match="shape"):
        world.step_substep(np.zeros((n, 3)), dribble=np.zeros(n + 1, dtype=bool))
    with pytest.raises(ValueError, match="shape"):
        world.step_substeps(np.zeros((4, n, 2)))
    with pytest.raises(ValueError):
        world.reset(np.random.default_rng(0), np.zeros((n - 1, 3)), np.zeros(2))
    with pytest.raises(ValueError):
        world.set_robot_pose(n, np.zeros(3))
    with pytest.raises(ValueError):
        SoccerWorld(field_preset("paper"), physics_hz=100)


def test_step_substeps_equals_repeated_step_substep():
    a, b = SoccerWorld(field_preset("paper")), SoccerWorld(field_preset("paper"))
    try:
        _reset(a, 4)
        _reset(b, 4)
        rng = np.random.default_rng(2)
        for _ in range(10):
            setpoints = rng.uniform(-60, 60, (4, a.n_robots, 3))
            kick = np.where(rng.random((4, a.n_robots)) < 0.2, 3.0, 0.0)
            dribble = rng.random((4, a.n_robots)) < 0.5
            a.step_substeps(setpoints, kick, dribble)
            for q in range(4):
                b.step_substep(setpoints[q], kick[q], dribble[q])
        np.testing.assert_array_equal(a.robot_poses, b.robot_poses)
        np.testing.assert_array_equal(a.ball_position, b.ball_position)
        np.testing.assert_array_equal(a.encoder_ticks, b.encoder_ticks)
    finally:
        a.close()
        b.close()


def test_reset_zeroes_motion_and_encoders(world):
    _reset(world, 0)
    world.step_frame(np.full((world.n_robots, 3), 40.0))
    assert np.abs(world.encoder_ticks).max() > 0
    poses = line_up_poses(world.field, world.n_per_team)
    world.reset(np.random.default_rng(0), poses, np.zeros(2))
    np.testing.assert_array_equal(world.encoder_ticks, 0)
    np.testing.assert_array_equal(world.wheel_speeds, 0.0)
    np.testing.assert_array_equal(world.robot_velocities, 0.0)
    np.testing.assert_allclose(world.robot_poses, poses, atol=1e-12)
    assert world.time == 0.0
    assert world.encoder_ticks.dtype == np.int64
    with pytest.raises(ValueError):
        world.robot_poses[0, 0] = 1.0  # truth is read-only


def test_placements_update_truth_at_once(world):
    _reset(world, 0)
    world.step_frame(np.full((world.n_robots, 3), 30.0))
    ticks = world.encoder_ticks.copy()
    world.set_robot_pose(3, np.array([0.5, 1.0, 2.0]))
    np.testing.assert_allclose(world.robot_poses[3], [0.5, 1.0, 2.0], atol=1e-12)
    np.testing.assert_array_equal(world.robot_velocities[3], 0.0)
    np.testing.assert_array_equal(world.wheel_speeds[3], 0.0)
    np.testing.assert_array_equal(world.encoder_ticks, ticks)  # encoders keep counting
    world.set_ball(np.array([-1.0, 0.5, 0.3]), np.array([0.2, 0.0, 0.0]))
    np.testing.assert_allclose(world.ball_position, [-1.0, 0.5, world.ball_config.radius])
    np.testing.assert_allclose(world.ball_velocity, [0.2, 0.0, 0.0])


def test_contacts_report_touching_robots_and_ball(world):
    poses = np.array([[x, 1.5, 0.0] for x in np.linspace(-2.0, 2.0, world.n_robots)])
    poses[1] = (poses[0, 0] + 2 * world.robot.radius - 1e-4, 1.5, 0.0)
    world.reset(np.random.default_rng(0), poses, np.array([poses[5, 0] + 0.1115, 1.5]))
    assert world.robot_contacts().tolist() == [[0, 1]]
    assert world.ball_contacts().tolist() == [5]
    world.set_robot_pose(1, np.array([0.0, -1.0, 0.0]))
    assert world.robot_contacts().shape == (0, 2)


def test_every_pybullet_call_names_its_client():
    """Static audit of the soccer world's modules: each call of a pybullet function -- p.<f>(...)
    or a local alias of one -- passes physicsClientId (p.connect creates the client)."""
    found = 0
    for module in (world_module, world_truth_module, bodies_module):
        tree = ast.parse(Path(inspect.getfile(module)).read_text())
        aliases = set()
        for node in ast.walk(tree):
            if not isinstance(node, ast.Assign):
                continue
            for target in node.targets:  # x = p.f and x, y = p.f, p.g
                pairs = (zip(target.elts, node.value.elts, strict=False)
                         if isinstance(target, ast.Tuple) and isinstance(node.value, ast.Tuple)
                         else [(target, node.value)])
                for name, value in pairs:
                    if (isinstance(name, ast.Name) and isinstance(value, ast.Attribute)
                            and isinstance(value.value, ast.Name) and value.value.id == "p"):
                        aliases.add(name.id)
        calls = []
        for node in ast.walk(tree):
            if not isinstance(node, ast.Call):
                continue
            func = node.func
            direct = (isinstance(func, ast.Attribute) and isinstance(func.value, ast.Name)
                      and func.value.id == "p" and func.attr != "connect")
            if direct or (isinstance(func, ast.Name) and func.id in aliases):
                calls.append(node)
        assert len(calls) >= 5, module.__name__  # the audit finds the module's calls
        found += len(calls)
        for call in calls:
            assert "physicsClientId" in {k.arg for k in call.keywords}, (
                f"{module.__name__}:{call.lineno} calls pybullet without physicsClientId")
    assert found >= 25


def test_commands_move_the_robots_the_way_the_kinematics_say(world):
    """A sanity link between the drive API and the world: a body-frame command through
    body_to_wheel_speeds moves each robot along its own heading."""
    poses = line_up_poses(world.field, world.n_per_team)
    world.reset(np.random.default_rng(0), poses, np.array([0.0, 1.9]))
    command = np.tile([0.5, 0.0, 0.0], (world.n_robots, 1))
    for _ in range(15):
        world.step_frame(body_to_wheel_speeds(command, world.robot))
    moved = world.robot_poses[:, :2] - poses[:, :2]
    headings = np.stack([np.cos(poses[:, 2]), np.sin(poses[:, 2])], axis=1)
    along = np.sum(moved * headings, axis=1)
    assert np.all(along > 0.1)


def test_the_predicted_state_of_robots_out_of_contact_is_pybullets_own():
    """The world reads back only robots that a contact pushed; the others' state is predicted
    (x + v dt, heading + omega dt). Checked against a full read of pybullet's state after
    every substep of a game with collisions, kicks and dribbling."""
    world = SoccerWorld(field_preset("paper"))
    try:
        _reset(world, 8)
        rng = np.random.default_rng(1)
        n, cid = world.n_robots, world.client_id
        predicted = 0
        for frame in range(60):
            if frame % 8 == 0:
                setpoints = rng.uniform(-100.0, 100.0, (n, 3))
            kick = np.where(rng.random(n) < 0.1, 4.0, 0.0)
            for _ in range(world.substeps_per_frame):
                world.step_substep(setpoints, kick, rng.random(n) < 0.5)
                touched = {c[1] for c in p.getContactPoints(physicsClientId=cid)}
                touched |= {c[2] for c in p.getContactPoints(physicsClientId=cid)}
                predicted += sum(b not in touched for b in world._robot_ids)
                poses, velocities = world.robot_poses, world.robot_velocities
                for i, body in enumerate(world._robot_ids):
                    position, orientation = p.getBasePositionAndOrientation(
                        body, physicsClientId=cid)
                    linear, angular = p.getBaseVelocity(body, physicsClientId=cid)
                    assert poses[i, 0] == position[0] and poses[i, 1] == position[1]
                    heading = 2 * np.arctan2(orientation[2], orientation[3])
                    assert abs(np.angle(np.exp(1j * (poses[i, 2] - heading)))) < 1e-12
                    np.testing.assert_allclose(velocities[i], [linear[0], linear[1],
                                                               angular[2]], atol=1e-12)
        assert predicted > 1000  # most robot-steps were predicted, not read
    finally:
        world.close()


def test_run_substeps_is_step_substeps_without_the_checks():
    """The game loop's unchecked path steps exactly as the checked one (bit for bit)."""
    from mavsoccer.envs.soccer.world_commands import step_requests

    a, b = SoccerWorld(field_preset("paper")), SoccerWorld(field_preset("paper"))
    try:
        _reset(a, 6)
        _reset(b, 6)
        rng = np.random.default_rng(3)
        for _ in range(12):
            setpoints = rng.uniform(-60, 60, (4, a.n_robots, 3))
            kick = np.where(rng.random((4, a.n_robots)) < 0.2, 3.0, 0.0)
            dribble = rng.random((4, a.n_robots)) < 0.5
            a.step_substeps(setpoints, kick, dribble)
            b.run_substeps(setpoints.transpose(0, 2, 1), step_requests(kick, dribble))
        _assert_same_state(a, b)
    finally:
        a.close()
        b.close()


def test_run_frame_is_step_substeps_without_the_checks_and_copies_alike():
    """The game loop's array path (only robots near the ball handed to the kicker) steps
    exactly as the checked one, bit for bit, and a copy taken half way continues alike."""
    import copy

    a, b = SoccerWorld(field_preset("paper")), SoccerWorld(field_preset("paper"))
    try:
        poses = np.array([[-1.5, y, 0.0] for y in np.linspace(-1.5, 1.5, a.n_robots)])
        for k, t in enumerate((0.0, 2.1, 4.2)):  # three robots at the ball, facing it
            poses[k] = (0.115 * np.cos(t), 0.115 * np.sin(t), t - np.pi)
        for world in (a, b):
            world.reset(np.random.default_rng(1), poses, np.zeros(2))
        rng = np.random.default_rng(3)
        copied = None
        kicks = 0
        for frame in range(24):
            setpoints = rng.uniform(-5, 5, (4, a.n_robots, 3))
            kick = np.where(rng.random((4, a.n_robots)) < 0.3, 3.0, 0.0)
            dribble = rng.random((4, a.n_robots)) < 0.5
            a.step_substeps(setpoints, kick, dribble)
            b.run_frame(np.ascontiguousarray(setpoints), kick, dribble)
            if copied is not None:
                copied.run_frame(np.ascontiguousarray(setpoints), kick, dribble)
            if frame == 11:
                copied = copy.deepcopy(b)
            kicks += a.last_kicker >= 0
        assert kicks > 0
        for world in (b, copied):
            _assert_same_state(a, world)
    finally:
        a.close()
        b.close()
        if copied is not None:
            copied.close()


def test_a_ball_rolling_clear_of_everything_is_not_read_and_stays_pybullets(monkeypatch):
    """A ball rolling where nothing can touch it within a step moves exactly x + v dt at the
    written velocity, so the world computes it instead of reading it back; its state is still
    pybullet's, bit for bit, at every substep, and it is read again near the wall it rolls to.
    (Pybullet steps every substep here; test_world_free_steps.py covers the steps it skips.)"""
    world = SoccerWorld(field_preset("paper"), n_per_team=1)
    world.skip_free_steps = False
    try:
        cid, ball = world.client_id, world._ball_id
        real_pose = p.getBasePositionAndOrientation
        reads = []

        def counting_pose(body, physicsClientId):
            if body == ball:
                reads.append(world.time)
            return real_pose(body, physicsClientId=physicsClientId)

        poses = np.array([[-1.5, -1.0, 0.0], [1.5, -1.0, np.pi]])
        world.reset(np.random.default_rng(3), poses, np.array([0.0, 0.0]),
                    ball_velocity=np.array([0.0, 3.0]))
        monkeypatch.setattr(p, "getBasePositionAndOrientation", counting_pose)
        ys = []
        for _ in range(240):
            world.step_substep(np.zeros((2, 3)))
            ys.append(world.ball_position[1])
            position, _ = real_pose(ball, physicsClientId=cid)
            velocity, _ = p.getBaseVelocity(ball, physicsClientId=cid)
            assert tuple(world.ball_position) == position
            assert tuple(world.ball_velocity) == velocity
        # It rolls to the side wall (2.3 m away), read only from near it on, and comes back.
        assert max(ys) > world.field.boundary_half_width - 0.1 and ys[-1] < max(ys)
        assert reads and min(reads) > 0.5
        # A slow ball rolling in -x, -y comes to rest in the open: its state is still pybullet's
        # to the bit (zeros of pybullet's sign, not the -0.0 of a friction product).
        world.reset(np.random.default_rng(4), poses, np.array([0.3, 0.5]),
                    ball_velocity=np.array([-0.2, -0.3]))
        for _ in range(240):
            world.step_substep(np.zeros((2, 3)))
            position, _ = real_pose(ball, physicsClientId=cid)
            velocity, _ = p.getBaseVelocity(ball, physicsClientId=cid)
            assert np.array(world.ball_position).tobytes() == np.array(position).tobytes()
            assert np.array(world.ball_velocity).tobytes() == np.array(velocity).tobytes()
        assert not world.ball_velocity.any()  # it stopped
    finally:
        world.close()


def test_the_ball_state_is_pybullets_own_also_while_it_lies_still(monkeypatch):
    """The world reads the ball back unless it lay still with nothing written to it and no
    contact pushing it; its state is pybullet's after every substep: lying still while the
    robots drive about (not read), then pushed by a robot, rolling, dribbled and kicked.
    (Pybullet steps every substep here, as above.)"""
    world = SoccerWorld(field_preset("paper"), n_per_team=2)
    world.skip_free_steps = False
    try:
        cid = world.client_id
        real_pose = p.getBasePositionAndOrientation
        ball_reads = []

        def counting_pose(body, physicsClientId):
            if body == world._ball_id:
                ball_reads.append(world.time)
            return real_pose(body, physicsClientId=physicsClientId)

        monkeypatch.setattr(p, "getBasePositionAndOrientation", counting_pose)
        poses = np.array([[-1.0, 0.0, 0.0], [-1.5, 1.0, 0.0], [1.0, -1.0, np.pi],
                          [1.5, 1.0, np.pi]])
        world.reset(np.random.default_rng(2), poses, np.array([0.0, 0.0]))
        ball = world._ball_id
        forward = np.zeros((4, 3))
        forward[0] = body_to_wheel_speeds(np.array([0.8, 0.0, 0.0]), world.robot)
        ball_reads.clear()
        for k in range(360):
            kick = np.zeros(4)
            dribble = np.zeros(4, dtype=bool)
            if 200 <= k < 260:
                dribble[0] = True
            if k == 300:
                kick[0] = 3.0
            world.step_substep(forward if k < 330 else np.zeros((4, 3)), kick, dribble)
            position, _ = real_pose(ball, physicsClientId=cid)
            velocity, _ = p.getBaseVelocity(ball, physicsClientId=cid)
            assert tuple(world.ball_position) == position
            assert tuple(world.ball_velocity) == velocity
        # Robot 0 reaches the ball after about a second (120 substeps): not read before.
        assert 0 < len(ball_reads) < 360 - 100
        assert min(ball_reads) > 0.8
        assert np.hypot(*world.ball_position[:2]) > 0.1  # and then it moved
    finally:
        world.close()
