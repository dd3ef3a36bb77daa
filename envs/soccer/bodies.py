"""pybullet bodies of the soccer world: walls and goals, robots, the ball, and their materials.

The world has no gravity and no floor body: every body moves in the plane. The robots' ground
contact is the numpy drive model (traction.py); the ball's rolling resistance is applied by the
world each step. pybullet handles what it is good at: contacts between robots, ball, walls and
goals. Robots get a huge roll/pitch inertia so that no contact can tip them.

pybullet combines two bodies' restitution and friction as the product of the two values, so the
materials below are chosen for the products:

| pair | restitution | friction |
|---|---|---|
| ball - boundary wall | 0.5 (rSim sslconfig.h ball bounce 0.5) | 0.5 |
| ball - goal wall | 0 (a ball that enters a goal stays in it) | 0.5 |
| ball - robot | 0.2 | 0.15 |
| robot - robot | 0.16 | 0.09 |
| robot - wall | 0.4 (goal walls: 0) | 0.3 |

(derived: our choices, except the ball-wall bounce.)
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
import pybullet as p

from mavsoccer.envs.soccer.drive import RobotConfig
from mavsoccer.envs.soccer.field import BALL_RADIUS, FieldGeometry, wall_boxes

__all__ = [
    "BallConfig",
    "build_ball",
    "build_robots",
    "build_walls",
    "configure_engine",
    "token_visual",
]

WALL_RESTITUTION = 1.0
GOAL_RESTITUTION = 0.0
ROBOT_RESTITUTION = 0.4
WALL_FRICTION = 1.0
ROBOT_FRICTION = 0.3
BALL_FRICTION = 0.5
# Roll and pitch inertia of a robot, kg m^2: large enough that contacts cannot tip it.
UPRIGHT_INERTIA = 1.0e3


@dataclass(frozen=True)
class BallConfig:
    """The ball. SI units; each default names its source."""

    # SSL rules (RoboCup-SSL/ssl-rules): an orange golf ball, 46 g, 43 mm across.
    mass: float = 0.046
    radius: float = BALL_RADIUS
    # grSim's two-phase ball model (RoboCup-SSL/grSim): a ball that is not rolling
    # (just kicked) slides at -14 m/s^2 until its speed falls to 0.7 of the kick speed (5/7 is
    # where a solid sphere starts to roll), then rolls at -0.7 m/s^2.
    sliding_deceleration: float = 14.0
    rolling_deceleration: float = 0.7
    slide_to_roll: float = 0.7
    # rSim ball bounce 0.5 (robocin/rSim src/robosim/sslconfig.h), against the boundary walls.
    restitution: float = 0.5

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not value >= 0 or not np.isfinite(value):
                raise ValueError(f"BallConfig.{f.name} must be finite and >= 0, got {value!r}")
        if self.mass <= 0 or self.radius <= 0:
            raise ValueError("BallConfig.mass and radius must be > 0")
        if not 0 < self.slide_to_roll <= 1 or self.restitution > 1:
            raise ValueError("BallConfig.slide_to_roll must be in (0, 1], restitution <= 1")


def configure_engine(client: int, dt: float) -> None:
    """Time step, no gravity, a lean deterministic solver."""
    p.setGravity(0.0, 0.0, 0.0, physicsClientId=client)
    p.setPhysicsEngineParameter(
        fixedTimeStep=dt, numSubSteps=0, numSolverIterations=10,
        deterministicOverlappingPairs=1, restitutionVelocityThreshold=0.05,
        allowedCcdPenetration=0.001, physicsClientId=client)


def build_walls(client: int, field: FieldGeometry) -> tuple[int, int]:
    """Two static bodies: the boundary walls and the goals. Returns (walls id, goals id)."""
    ids = []
    boxes = wall_boxes(field)
    for goal in (False, True):
        chosen = [b for b in boxes if b.goal == goal]
        shape = p.createCollisionShapeArray(
            shapeTypes=[p.GEOM_BOX] * len(chosen),
            halfExtents=[list(b.half_extents) for b in chosen],
            collisionFramePositions=[list(b.centre) for b in chosen],
            physicsClientId=client)
        body = p.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=shape,
                                 basePosition=[0.0, 0.0, 0.0], physicsClientId=client)
        p.changeDynamics(body, -1, restitution=GOAL_RESTITUTION if goal else WALL_RESTITUTION,
                         lateralFriction=WALL_FRICTION, physicsClientId=client)
        ids.append(body)
    return ids[0], ids[1]


def _yaw_quaternion(heading: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, float(np.sin(heading / 2)), float(np.cos(heading / 2)))


def token_visual(client: int) -> int:
    """A visual shape for the moving bodies: a 1 mm box. Without one, pybullet turns each body's
    collision shape into a render mesh (a convex hull for a cylinder), which is most of the cost
    of creating the body (and so of a world reset); visual shapes take no part in the physics,
    and the soccer renderer draws from the world's truth, not from pybullet's visuals."""
    return p.createVisualShape(p.GEOM_BOX, halfExtents=[0.0005, 0.0005, 0.0005],
                               physicsClientId=client)


def build_robots(client: int, robot: RobotConfig, poses: np.ndarray,
                 visual: int = -1) -> list[int]:
    """One upright cylinder per pose (x, y, heading), at rest (``visual``: a visual shape for
    all of them, see ``token_visual``; -1: pybullet's own, from the collision shape)."""
    shape = p.createCollisionShape(p.GEOM_CYLINDER, radius=robot.radius, height=robot.height,
                                   physicsClientId=client)
    ids = []
    for x, y, heading in poses.tolist():
        body = p.createMultiBody(
            baseMass=robot.mass, baseCollisionShapeIndex=shape, baseVisualShapeIndex=visual,
            basePosition=[x, y, robot.height / 2], baseOrientation=_yaw_quaternion(heading),
            useMaximalCoordinates=True, physicsClientId=client)
        # pybullet 3.2.7 zeroes a maximal-coordinates body's mass when localInertiaDiagonal is
        # set without it, so the mass is passed again.
        p.changeDynamics(
            body, -1, mass=robot.mass, lateralFriction=ROBOT_FRICTION,
            restitution=ROBOT_RESTITUTION, linearDamping=0.0, angularDamping=0.0,
            localInertiaDiagonal=[UPRIGHT_INERTIA, UPRIGHT_INERTIA, robot.inertia],
            activationState=p.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=client)
        ids.append(body)
    return ids


def build_ball(client: int, ball: BallConfig, position: np.ndarray,
               velocity: np.ndarray, visual: int = -1) -> int:
    """The ball at ``position`` (x, y), moving at ``velocity`` (vx, vy) (``visual`` as for
    ``build_robots``). It gets continuous collision detection (a swept sphere of 0.9 its
    radius; pybullet sweeps when the ball moves more than half that in a step), so that a
    kicked ball (5.4 cm per step at 6.5 m/s) stops at a 2 cm goal wall instead of sinking into
    or through it; it costs about 0.5 us a step."""
    shape = p.createCollisionShape(p.GEOM_SPHERE, radius=ball.radius, physicsClientId=client)
    body = p.createMultiBody(
        baseMass=ball.mass, baseCollisionShapeIndex=shape, baseVisualShapeIndex=visual,
        basePosition=[float(position[0]), float(position[1]), ball.radius],
        useMaximalCoordinates=True, physicsClientId=client)
    p.changeDynamics(
        body, -1, lateralFriction=BALL_FRICTION, restitution=ball.restitution,
        linearDamping=0.0, angularDamping=0.0, ccdSweptSphereRadius=0.9 * ball.radius,
        activationState=p.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=client)
    p.resetBaseVelocity(body, [float(velocity[0]), float(velocity[1]), 0.0],
                        [0.0, 0.0, 0.0], physicsClientId=client)
    return body
