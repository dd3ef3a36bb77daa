"""Substeps in which no two bodies can touch skip pybullet (SoccerWorld._substep): the motion is
the same as with pybullet stepping every substep, pybullet's copy is brought up to date before
anything reads it, and the compiled run of such substeps is the Python loop, bit for bit."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from mavsoccer.envs.soccer.drive import body_to_wheel_speeds
from mavsoccer.envs.soccer.field import field_preset
from mavsoccer.envs.soccer.world import SoccerWorld


def _world(skip: bool, n_per_team: int = 2) -> SoccerWorld:
    world = SoccerWorld(field_preset("paper"), n_per_team=n_per_team)
    world.skip_free_steps = skip
    return world


def _reset(world: SoccerWorld, poses: np.ndarray, ball=(0.0, 1.2)) -> None:
    world.reset(np.random.default_rng(5), poses, np.array(ball))


def _state(world: SoccerWorld) -> np.ndarray:
    return np.concatenate([world.robot_poses.ravel(), world.robot_velocities.ravel(),
                           world.ball_position, world.ball_velocity])


@pytest.fixture
def counted_steps(monkeypatch):
    """The pybullet steps taken, per client."""
    real_step = p.stepSimulation
    steps: dict[int, int] = {}

    def counting_step(physicsClientId):
        steps[physicsClientId] = steps.get(physicsClientId, 0) + 1
        return real_step(physicsClientId=physicsClientId)

    monkeypatch.setattr(p, "stepSimulation", counting_step)
    return steps


def test_free_substeps_skip_pybullet_and_move_as_pybullet_would(counted_steps):
    """Robots driving in the open, apart from each other and from the walls, with the ball at
    rest: pybullet is not stepped, and the motion is bit for bit that of a world that steps it
    (whose free robots are not read back either). Then robot 0 drives into the side wall:
    pybullet steps the contact, from poses the world wrote back, and the two worlds stay
    together to round-off while the wall stops the robot."""
    poses = np.array([[-1.5, 0.0, 0.0], [-1.5, -1.0, 0.0], [1.5, 0.0, np.pi],
                      [1.5, -1.0, np.pi]])
    skipping, stepping = _world(True), _world(False)
    try:
        for world in (skipping, stepping):
            _reset(world, poses)
        setpoints = np.zeros((4, 3))
        setpoints[0] = body_to_wheel_speeds(np.array([0.0, 1.0, 0.5]), skipping.robot)
        setpoints[2] = body_to_wheel_speeds(np.array([0.3, 0.0, -1.0]), skipping.robot)
        for _ in range(60):  # 0.5 s: robot 0 is still more than 1 m from the wall
            for world in (skipping, stepping):
                world.step_substep(setpoints)
            assert _state(skipping).tobytes() == _state(stepping).tobytes()
        assert counted_steps.get(skipping.client_id, 0) == 0
        assert counted_steps[stepping.client_id] == 60
        for _ in range(480):  # 4 s: into the wall at y = 2.3 m and along it
            for world in (skipping, stepping):
                world.step_substep(setpoints)
            np.testing.assert_allclose(_state(skipping), _state(stepping), rtol=0, atol=1e-9)
        assert 0 < counted_steps[skipping.client_id] < 480
        wall_y = skipping.field.boundary_half_width
        assert wall_y - 0.1 < skipping.robot_poses[0, 1] <= wall_y - skipping.robot.radius + 1e-3
    finally:
        skipping.close()
        stepping.close()


def test_pybullet_is_brought_up_to_date_before_queries_and_placements():
    """After free substeps pybullet's copy lags; a contact query, a placement or a reset of the
    ball first writes the moved robots back, so that nothing reads a stale body and a
    placement does not undo another robot's motion."""
    poses = np.array([[-1.5, 0.0, 0.3], [-1.5, -1.0, 0.0], [1.5, 0.0, np.pi],
                      [1.5, -1.0, np.pi]])
    world = _world(True)
    try:
        _reset(world, poses)
        setpoints = np.zeros((4, 3))
        setpoints[0] = body_to_wheel_speeds(np.array([0.8, 0.2, 1.0]), world.robot)
        cid, robot = world.client_id, world._robot_ids[0]
        for query in (world.robot_contacts, world.ball_contacts,
                      lambda: world.set_robot_pose(3, np.array([1.0, 1.0, 0.0])),
                      lambda: world.set_ball(np.array([0.5, 1.5]))):
            for _ in range(30):
                world.step_substep(setpoints)
            before = world.robot_poses[0].copy()
            query()
            position, orientation = p.getBasePositionAndOrientation(robot, physicsClientId=cid)
            assert position[:2] == tuple(before[:2])
            heading = 2 * np.arctan2(orientation[2], orientation[3])
            assert abs(np.angle(np.exp(1j * (heading - before[2])))) < 1e-12
            np.testing.assert_allclose(world.robot_poses[0], before, rtol=0, atol=1e-12)
        assert world.robot_poses[3].tolist() == [1.0, 1.0, 0.0]
        assert world.ball_position[:2].tolist() == [0.5, 1.5]
    finally:
        world.close()


def test_the_compiled_run_of_free_substeps_is_the_substep_loop(monkeypatch):
    """``run_frame`` with nobody kicking runs free substeps in one compiled call
    (frame_kernels.free_substeps); over random driving with collisions, wall contacts and a
    pushed ball, every frame's state is bit for bit that of calling ``_substep`` for each."""
    poses = np.array([[-0.3, 0.0, 0.0], [-0.8, -0.5, 1.0], [0.3, 0.1, np.pi],
                      [1.0, 1.5, 2.0]])
    compiled, looped = _world(True), _world(True)
    monkeypatch.setattr(looped, "_run_free",
                        lambda setpoints: [looped._substep(row, None) for row in setpoints])
    try:
        for world in (compiled, looped):
            _reset(world, poses, ball=(0.0, 0.5))
        rng = np.random.default_rng(8)
        limit = compiled.robot.max_wheel_speed
        for frame in range(300):
            if frame % 15 == 0:
                wheels = rng.uniform(-limit, limit, (4, 3)) * rng.uniform(0, 1, (4, 1))
            setpoints = np.ascontiguousarray(np.broadcast_to(wheels, (4, 4, 3)))
            for world in (compiled, looped):
                world.run_frame(setpoints, None, None)
            assert _state(compiled).tobytes() == _state(looped).tobytes()
            assert compiled._body.tobytes() == looped._body.tobytes()
        assert 0.0 < compiled.time == looped.time
    finally:
        compiled.close()
        looped.close()
