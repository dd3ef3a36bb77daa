"""Substeps in which no two bodies can touch skip pybullet (SoccerWorld._substep): the motion is
the same as with pybullet stepping every substep, pybullet's copy is brought up to date before
anything reads it, and the compiled run of such substeps is the Python loop, bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pybullet as p
import pytest

from mavsoccer.envs.soccer.drive import body_to_wheel_speeds
from mavsoccer.envs.soccer.field import field_preset
from mavsoccer.envs.soccer.traction import bodies_apart, near_bodies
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
    ball first writes the moved bodies back (a robot's pose and velocity, a rolling ball's),
    so that nothing reads a stale body and a placement does not undo another body's motion."""
    poses = np.array([[-1.5, 0.0, 0.3], [-1.5, -1.0, 0.0], [1.5, 0.0, np.pi],
                      [1.5, -1.0, np.pi]])
    world = _world(True)
    try:
        world.reset(np.random.default_rng(5), poses, np.array([0.0, 1.2]),
                    ball_velocity=np.array([0.4, -0.1]))
        setpoints = np.zeros((4, 3))
        setpoints[0] = body_to_wheel_speeds(np.array([0.8, 0.2, 1.0]), world.robot)
        cid, robot, ball = world.client_id, world._robot_ids[0], world._ball_id
        for query in (world.robot_contacts, world.ball_contacts,
                      lambda: world.set_robot_pose(3, np.array([1.0, 1.0, 0.0]))):
            for _ in range(30):
                world.step_substep(setpoints)
            assert world._stale and world._ball_stale  # the robot and the ball moved free
            pose, velocity = world.robot_poses[0].copy(), world.robot_velocities[0].copy()
            ball_at, ball_v = world.ball_position.copy(), world.ball_velocity.copy()
            query()
            position, orientation = p.getBasePositionAndOrientation(robot, physicsClientId=cid)
            assert position[:2] == tuple(pose[:2])
            heading = 2 * np.arctan2(orientation[2], orientation[3])
            assert abs(np.angle(np.exp(1j * (heading - pose[2])))) < 1e-12
            linear, angular = p.getBaseVelocity(robot, physicsClientId=cid)
            assert (linear[0], linear[1], angular[2]) == tuple(velocity)
            assert p.getBasePositionAndOrientation(ball, physicsClientId=cid)[0] == tuple(ball_at)
            assert p.getBaseVelocity(ball, physicsClientId=cid)[0] == tuple(ball_v)
            np.testing.assert_allclose(world.robot_poses[0], pose, rtol=0, atol=1e-12)
            np.testing.assert_allclose(world.robot_velocities[0], velocity, rtol=0, atol=1e-12)
            assert world.ball_position.tolist() == ball_at.tolist()
        assert world.robot_poses[3].tolist() == [1.0, 1.0, 0.0]
        world.set_ball(np.array([0.5, 1.5]))
        assert world.ball_position[:2].tolist() == [0.5, 1.5]
    finally:
        world.close()


def test_writing_a_robot_back_keeps_the_tilt_pybullet_gave_it():
    """Pybullet's copy keeps what only it models: a robot that a contact tipped by less than
    the plane guard's tolerance keeps that tilt (and its height) when the world writes its
    new heading back after free substeps; the heading is the world's."""
    world = _world(True, n_per_team=1)
    try:
        _reset(world, np.array([[-1.0, 0.0, 0.4], [1.0, -1.0, 0.0]]))
        cid, robot = world.client_id, world._robot_ids[0]
        # A small roll about the robot's x axis, composed with its heading of 0.4 rad.
        roll = 2e-5
        qx, qy, qz, qw = (math.sin(roll / 2) * math.cos(0.2), math.sin(roll / 2) * math.sin(0.2),
                          math.cos(roll / 2) * math.sin(0.2), math.cos(roll / 2) * math.cos(0.2))
        height = p.getBasePositionAndOrientation(robot, physicsClientId=cid)[0][2]
        p.resetBasePositionAndOrientation(robot, (-1.0, 0.0, height + 2e-6), (qx, qy, qz, qw),
                                          physicsClientId=cid)
        setpoints = np.zeros((2, 3))
        setpoints[0] = body_to_wheel_speeds(np.array([0.5, 0.0, 2.0]), world.robot)
        for _ in range(20):
            world.step_substep(setpoints)
        assert world._dirty[0]
        expected = world.robot_poses[0].copy()
        world.robot_contacts()  # writes robot 0 back
        position, (ax, ay, az, aw) = p.getBasePositionAndOrientation(robot, physicsClientId=cid)
        assert position[2] == height + 2e-6
        assert math.isclose(ax * ax + ay * ay, qx * qx + qy * qy, rel_tol=1e-9)
        heading = math.atan2(2 * (aw * az + ax * ay), 1 - 2 * (ay * ay + az * az))
        assert abs(math.remainder(heading - expected[2], 2 * math.pi)) < 1e-12
    finally:
        world.close()


def test_a_copy_keeps_whether_it_skips_free_substeps():
    """``skip_free_steps`` is part of the state a copy replays: a copy of a world that steps
    pybullet every substep does too, and continues its trajectory bit for bit."""
    import copy

    poses = np.array([[-0.3, 0.0, 0.0], [-0.8, -0.5, 1.0], [0.3, 0.1, np.pi],
                      [1.0, 1.5, 2.0]])
    world = _world(True)
    try:
        _reset(world, poses, ball=(0.0, 0.5))
        world.skip_free_steps = False
        rng = np.random.default_rng(3)
        limit = world.robot.max_wheel_speed
        wheels = rng.uniform(-limit, limit, (4, 3))
        for _ in range(120):
            world.step_substep(wheels)
        twin = copy.deepcopy(world)
        try:
            assert twin.skip_free_steps is False
            for _ in range(240):
                for w in (world, twin):
                    w.step_substep(wheels)
                assert _state(world).tobytes() == _state(twin).tobytes()
        finally:
            twin.close()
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
    checks = {id(compiled): [], id(looped): []}  # the plane guard runs at the same steps
    for world in (compiled, looped):
        guard = world._keep_planar

        def counted(world=world, guard=guard):
            checks[id(world)].append(world._steps)
            guard()

        monkeypatch.setattr(world, "_keep_planar", counted)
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
        assert checks[id(compiled)] == checks[id(looped)] == list(range(32, 1201, 32))
    finally:
        compiled.close()
        looped.close()


DT, MARGIN = 1 / 120, 0.05
RADII = np.array([0.09, 0.0215])  # robot, ball


def _random_state(rng: np.random.Generator, n: int, span: float):
    """A random world state: robots and the ball often at rest, three wall boxes."""
    body = np.zeros((n, 10))
    body[:, :2] = rng.uniform(-span, span, (n, 2))
    velocities = rng.uniform(-2, 2, 3 * n) * (rng.random(3 * n) < 0.5)
    boxes = np.column_stack([rng.uniform(-span - 0.5, span + 0.5, (3, 2)),
                             rng.uniform(0.01, 0.3, (3, 2))])
    ball = tuple(rng.uniform(-span, span, 2)) + tuple(rng.uniform(-5, 5, 2) * (rng.random() < 0.5))
    return body, velocities, boxes, ball


def _reference_marks(body, velocities, boxes, ball, rest_apart: bool):
    """Which robots, and whether the ball, a contact could reach, by a straightforward
    evaluation of every pair (robot-robot, robot-wall, robot-ball, ball-wall) against its
    reach: a pair is apart if farther apart than the margin plus both bodies' travel, or, with
    ``rest_apart``, both at rest and not overlapping."""
    robot_r, ball_r = RADII
    n = body.shape[0]
    bx, by, bvx, bvy = ball
    v = velocities.reshape(n, 3)
    rest = [rest_apart and not v[i].any() for i in range(n)]
    travel = [np.hypot(v[i, 0], v[i, 1]) * DT for i in range(n)]
    ball_rest, ball_travel = rest_apart and bvx == 0 and bvy == 0, np.hypot(bvx, bvy) * DT

    def close(distance, reach, step, touch, at_rest):
        return not distance > (touch if at_rest else reach + step)

    def at_box(x, y, box, reach, step, touch, at_rest):
        grow = touch if at_rest else reach + step
        return not (abs(x - box[0]) > box[2] + grow or abs(y - box[1]) > box[3] + grow)

    marked = [False] * n
    for i in range(n):
        for j in range(i + 1, n):
            if close(np.hypot(*(body[i, :2] - body[j, :2])), 2 * robot_r + MARGIN,
                     travel[i] + travel[j], 2 * robot_r, rest[i] and rest[j]):
                marked[i] = marked[j] = True
        if any(at_box(body[i, 0], body[i, 1], b, robot_r + MARGIN, travel[i], robot_r,
                      rest[i]) for b in boxes):
            marked[i] = True
    ball_marked = any(at_box(bx, by, b, ball_r + MARGIN, ball_travel, ball_r, ball_rest)
                      for b in boxes)
    for i in range(n):
        if close(np.hypot(body[i, 0] - bx, body[i, 1] - by), robot_r + ball_r + MARGIN,
                 travel[i] + ball_travel, robot_r + ball_r, rest[i] and ball_rest):
            marked[i] = ball_marked = True
    return marked, ball_marked


def test_bodies_apart_is_every_pair_against_its_reach() -> None:
    """The world's free-step test: true exactly when every pair is apart, pairs at rest and
    not overlapping included (``_reference_marks``); and then it marks dirty the robots that
    move or turn."""
    rng = np.random.default_rng(12)
    seen, dirtied = set(), set()
    for _ in range(600):
        body, velocities, boxes, ball = _random_state(rng, 4, 2.0)
        marked, ball_marked = _reference_marks(body, velocities, boxes, ball, rest_apart=True)
        expected = not (any(marked) or ball_marked)
        dirty = np.zeros(4, dtype=np.bool_)
        assert bodies_apart(body, velocities, dirty, *ball, DT, RADII, MARGIN, boxes) == expected
        moving = [bool(velocities[3 * i:3 * i + 3].any()) for i in range(4)]
        assert dirty.tolist() == (moving if expected else [False] * 4)
        seen.add(expected)
        dirtied |= set(moving) if expected else set()
    assert seen == {True, False}
    assert dirtied == {True, False}  # clear states with robots moving and robots at rest


@pytest.mark.parametrize("rest_apart", [False, True])
def test_near_bodies_marks_both_bodies_of_every_close_pair(rest_apart: bool) -> None:
    """The read-back test: the robots, in index order, and the ball that one of their pairs
    puts within reach (``_reference_marks``); for the read-back (the default) a pair at rest is
    not apart."""
    rng = np.random.default_rng(13)
    counts, differs = set(), False
    for _ in range(600):
        body, velocities, boxes, ball = _random_state(rng, 5, 1.5)
        marked, ball_marked = _reference_marks(body, velocities, boxes, ball, rest_apart)
        chosen = np.full(5, -1, dtype=np.int64)
        count, ball_near = near_bodies(body, velocities, *ball, DT, RADII, MARGIN, boxes, chosen,
                                       rest_apart)
        assert chosen[:count].tolist() == [i for i in range(5) if marked[i]]
        assert ball_near == ball_marked
        counts.add(count)
        differs |= marked != _reference_marks(body, velocities, boxes, ball, not rest_apart)[0]
    assert len(counts) >= 4  # from none marked to most of them
    assert differs  # states where the rest rule decides


def test_every_robot_a_contact_pushes_was_marked_near(monkeypatch) -> None:
    """The world reads back only the robots ``near_bodies`` marked before pybullet's step;
    in a crowded game with random wheel commands (robots against each other and the walls),
    every robot that a contact point pushed in the step (normal impulse > 0, or overlapping)
    is among them."""
    import mavsoccer.envs.soccer.world as world_module

    world = _world(True, n_per_team=5)
    marked: list[set] = []
    real_near = world_module.near_bodies

    def recording_near(*args):
        count, ball_near = real_near(*args)
        marked.append(set(args[-1][:count].tolist()))
        return count, ball_near

    monkeypatch.setattr(world_module, "near_bodies", recording_near)
    misses = checked = pushed_total = 0
    try:
        field = world.field
        rng = np.random.default_rng(3)
        poses = np.column_stack([rng.uniform(-1.0, 1.0, (10, 2)) * [field.length / 2 - 0.3,
                                                                   field.width / 2 - 0.3],
                                 rng.uniform(-np.pi, np.pi, 10)])
        poses[:, :2] *= 0.5  # a crowd in the middle half of the field
        world.reset(np.random.default_rng(5), poses, np.zeros(2))
        index = world._body_index
        for _ in range(150):
            commands = rng.uniform(-1, 1, (10, 3)) * [2.0, 2.0, 6.0]
            setpoints = body_to_wheel_speeds(commands, world.robot)
            for _ in range(world.substeps_per_frame):
                before = len(marked)
                world.step_substep(setpoints)
                if len(marked) == before:
                    continue  # a free substep: pybullet was not stepped
                pushed = {index[b] for c in p.getContactPoints(physicsClientId=world.client_id)
                          if c[9] > 0.0 or c[8] < 0.0 for b in (c[1], c[2]) if b in index}
                misses += len(pushed - marked[-1])
                pushed_total += len(pushed)
                checked += 1
    finally:
        world.close()
    assert checked > 400 and pushed_total > 400  # many stepped substeps, many contacts
    assert misses == 0


def _world_matches_pybullet(world: SoccerWorld) -> float:
    """The largest gap between the world's robot and ball positions and pybullet's own."""
    cid = world.client_id
    robots = np.array([p.getBasePositionAndOrientation(i, physicsClientId=cid)[0][:2]
                       for i in world._robot_ids])
    ball = np.array(p.getBasePositionAndOrientation(world._ball_id, physicsClientId=cid)[0][:2])
    return max(float(np.abs(world._body[:, :2] - robots).max()),
               float(np.abs(np.array(world._ball_pos[:2]) - ball).max()))


@pytest.mark.parametrize("beyond", ["robot", "ball"])
def test_a_push_through_bodies_at_rest_is_read_back(beyond: str) -> None:
    """Robot 0 drives into robot 1, at rest, with a robot (or the ball) at rest half a
    millimetre behind it: the push travels through both contacts within a step, and the world
    reads back every body it moved (the pair at rest is not apart while something pushes it)."""
    world = _world(True)
    try:
        r, ball_r = world.robot.radius, world.ball_config.radius
        poses = np.array([[-(2 * r + 0.03), 0.0, 0.0], [0.0, 0.0, 0.0], [1.5, -1.0, 0.0],
                          [1.5, 1.0, 0.0]])
        ball = (0.0, 1.2)
        if beyond == "robot":
            poses[2] = (2 * r + 0.0005, 0.0, 0.0)
        else:
            ball = (r + ball_r + 0.0005, 0.0)
        _reset(world, poses, ball)
        setpoints = np.zeros((4, 3))
        setpoints[0] = body_to_wheel_speeds(np.array([2.0, 0.0, 0.0]), world.robot)
        moved = world.robot_poses[2, 0] if beyond == "robot" else world.ball_position[0]
        for _ in range(40):
            world.step_substep(setpoints)
            if not (world._stale or world._ball_stale):
                assert _world_matches_pybullet(world) < 1e-9
        after = world.robot_poses[2, 0] if beyond == "robot" else world.ball_position[0]
        assert after > moved + 1e-3  # the far body was pushed on
    finally:
        world.close()


def test_the_kickers_recoil_is_read_back_through_a_robot_at_rest() -> None:
    """A robot at rest kicks with a robot at rest half a millimetre behind it: the recoil
    pushes that robot too, and the world reads it back."""
    world = _world(True)
    try:
        r = world.robot.radius
        poses = np.array([[0.0, 0.0, 0.0], [-(2 * r + 0.0005), 0.0, 0.0], [1.5, -1.0, 0.0],
                          [1.5, 1.0, 0.0]])
        _reset(world, poses, (world._ball_handling.zone_centre, 0.0))
        kick = np.zeros(4)
        kick[0] = 6.5
        before = world.robot_poses[1, 0]
        for k in range(3):
            world.step_substep(np.zeros((4, 3)), kick if k == 0 else None)
            if not (world._stale or world._ball_stale):
                assert _world_matches_pybullet(world) < 1e-9
        assert world.ball_velocity[0] > 6.0  # kicked
        assert world.robot_poses[1, 0] < before - 1e-4  # pushed back with the kicker
    finally:
        world.close()
