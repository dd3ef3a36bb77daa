"""``scripted_team``: a hand-built five-robot team for the 5v5 game, on the chapter's methods.

Pruter et al. (2007) built their team's control from three parts, and so does this one:

* **moves** with the GA path planner of Sect. 5: every robot re-plans every frame ((2+20), one
  generation, from its previous population) from its predicted pose to its role's target among
  the other nine robots (and the ball, which it must not bump on the way);
* **sees through the latency** (Sect. 3): each robot's pose is predicted to the moment its new
  command acts (``prediction.command_horizon``) by the chapter's dead reckoning (wheel odometry
  since the camera's picture, then the commands in flight; ``prediction.make_pose_predictor``,
  kind ``"odometry"``, each frame integrated by the midpoint rule); the ball and the other robots
  are carried forward over the same time along their camera tracks
  (``team_planner.CameraTracks``: least-squares lines through their last six detections; the
  camera's own frame-to-frame velocity, carried 213 ms ahead, scatters a still ball by 2.7 cm,
  most of the kicker's 4 cm half width);
* **drives straight with the SOM** (Sect. 2): the body command goes through a per-robot
  ``som.SlipCompensator`` whose Kohonen map is learnt *online*, from the camera, while the team
  plays (``OnlineSlipMap``). The chapter calibrated each robot's map beforehand; a 5v5 match
  draws new robots every episode (``robot_seed=None``, the default) and an opponent agent never
  chooses its robots, so no calibration run can know them, and building "robot i of seed s" in
  ``OmniDrive-v0`` would need the world's variation draw to change (not this module's). The
  online map learns the same inverse model, from the play itself; with a fixed ``robot_seed``
  it keeps learning across episodes, otherwise it starts afresh at every reset. What it buys is
  small: its samples (windows of steady commands, clear of other bodies) are rare in play, and
  the closed loops (heading hold every frame, re-planning every frame) already absorb most of
  the drift; the ``scripted-team`` reproduction reports how many samples it learns.

Roles (team frame, attacking +x; index 0 is the goalkeeper, as the kick-off formation places
it): the goalkeeper stays on its goal line between the posts, at the ball's predicted crossing
(it blocks the ball, so the ball is no obstacle to it), and clears a slow ball out of its
defense area; of the field players the one that reaches the ball soonest behind it (with
hysteresis) is the *chaser*, and it plays the ball as ``team_planner.BallPlanner`` plans: a shot
at the middle of the widest free fan into the goal mouth (past the goalkeeper, never at it),
else a soft kick to a spot that opens the goal (round a robot that stands in the way, as at a
kick-off), else a clearance. It drives (GA planner) to the staging point behind the ball on the
plan's line, facing along it, and once there -- close to the line, slow across it, aligned --
*attacks*: straight along the line onto the ball with the dribbler on, the lateral offset
closed, the kick (full for a shot, soft for an advance) asked for while the heading lies inside
the plan's tolerance and the ball inside the kicker's width. Entering and leaving the attack
have hysteresis, and the plan is kept while it holds: every decision is made on a picture
234 ms late, and a decision that flips from frame to frame has the robot creep. The others
hold positions: the lower indices as defenders between the ball and the own goal, the higher
as support out on their own wings (by index, so that none crosses the shot).

It plays either side: every position is turned into the team's frame (yellow: x, y -> -x, -y,
heading + pi, the observation's convention), and as the env's opponent
(``baselines.AsOpponent``), since the 5v5 env hands the opponent an info of the same structure.
``act_parallel`` plays one team of the PettingZoo game. It reads the camera report
(``info["vision"]``), the encoders, the commands in flight and the team fields (``team``,
``own``) -- never ``info["truth"]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from mavsoccer.baselines.ga_planner import (
    GAPlannerConfig,
    follow_path,
)
from mavsoccer.baselines.kinematics import world_to_body
from mavsoccer.baselines.navigation import (
    NAVIGATION_PREDICTORS,
    heading_rate,
    stopping_speed,
)
from mavsoccer.baselines.online_slip import OnlineSlipMap, fit_track_velocity
from mavsoccer.baselines.prediction import PoseHistory, command_horizon, make_pose_predictor
from mavsoccer.baselines.team_planner import (
    BallPlan,
    BallPlanConfig,
    BallPlanner,
    CameraTracks,
    TeamPathPlanner,
)
from mavsoccer.envs.soccer.field import BALL_RADIUS
from mavsoccer.envs.soccer.game import MAX_KICK_SPEED

__all__ = ["OnlineSlipMap", "ScriptedTeamAgent", "TeamConfig", "TeamScene", "fit_track_velocity"]


class TeamScene(NamedTuple):
    """One frame as the team sees it, team frame (attacking +x), at the moment the new command
    acts: own poses (m, 3) predicted, opponents (m, 2), ball (2,) and its velocity (2,) and the
    opponents' velocities (m, 2) from the camera tracks; ``time_s`` of the camera report."""

    poses: np.ndarray
    opponents: np.ndarray
    ball: np.ndarray
    ball_vel: np.ndarray
    opponent_vel: np.ndarray
    time_s: float


@dataclass(frozen=True)
class TeamConfig:
    """Parameters of the scripted team (ours; the chapter describes no team play)."""

    # m/s: the chapter's 5 px/step (Pruter et al. 2007, Sect. 5, our reading)
    cruise_speed: float = 1.5
    push_speed: float = 0.6  # m/s: along the line onto the ball
    deceleration: float = 2.0  # m/s^2: arrive at a target
    robot_clearance: float = 0.26  # r_o for robots: 0.18 contact + margin for the prediction
    ball_clearance: float = 0.17  # r_o for the ball: 0.09 + 0.0215 + margin
    behind_m: float = 0.08  # the chaser's staging point: this much behind ball contact
    ball_plan: BallPlanConfig = field(default_factory=BallPlanConfig)  # shots and advances
    # The attack along the line (ours), entered with the robot this close to the line, at most
    # this far behind the ball's centre, this slow across the line and this well aligned; left
    # when it is off the line, the heading or the distance by the second values, or the ball
    # rolls this far from where the attack began.
    enter_lateral_m: float = 0.03
    enter_behind_m: float = 0.3
    enter_sideways_speed: float = 0.25  # m/s
    enter_heading_rad: float = 0.25
    leave_lateral_m: float = 0.07
    leave_behind_m: float = 0.4
    leave_heading_rad: float = 0.6
    leave_ball_m: float = 0.25
    kick_lateral_m: float = 0.035  # inside the kicker's 0.04 half width
    keeper_chase_speed: float = 0.8  # m/s: the goalkeeper clears only a ball slower than this
    lateral_gain: float = 3.0  # 1/s
    heading_gain: float = 4.0  # 1/s
    max_turn: float = 4.0  # rad/s
    reach_m: float = 0.12  # path follower: skip path nodes closer than this
    chaser_hysteresis_m: float = 0.3
    replan_jump_m: float = 0.5  # a target that moves this far in a frame restarts the planner
    online_slip: bool = True


class ScriptedTeamAgent:
    """``scripted_team`` for ``OmniSoccer5v5-v0`` (either side, or as its opponent) and, through
    :meth:`act_parallel`, one team of the PettingZoo game. See the module docstring.

    ``predictor``: the own-pose predictor kind (``navigation.NAVIGATION_PREDICTORS``), always to
    the moment the new command acts."""

    def __init__(self, env: Any, config: TeamConfig | None = None,
                 predictor: str = "odometry") -> None:
        if predictor not in NAVIGATION_PREDICTORS:
            raise ValueError(f"predictor must be one of {NAVIGATION_PREDICTORS}, got {predictor!r}")
        unwrapped = env.unwrapped
        game_config = unwrapped.config
        self.config = config if config is not None else TeamConfig()
        self.field = game_config.field
        self.robot = game_config.robot
        self.m = int(game_config.n_per_team)
        self.frame_dt = float(game_config.frame_dt)
        self.command_delay_s = float(game_config.latency.command_delay_s)
        self.vision_frames = int(game_config.latency.vision_frames)
        self.predictor = make_pose_predictor(predictor, env, horizon=command_horizon(env),
                                             step_rule="midpoint")
        self._histories = [PoseHistory(length=32, n_commands=0) for _ in range(self.m)]
        self.planner = TeamPathPlanner(self.m, GAPlannerConfig(
            field_length=self.field.length, field_width=self.field.width,
            clearance=self.config.robot_clearance))
        self.slip = OnlineSlipMap(self.robot, self.m)
        self.camera_tracks = CameraTracks(2 * self.m + 1)  # robots (world indices), then the ball
        # The same robots every episode (the env's ``robot_seed``): the maps keep learning.
        source = getattr(unwrapped, "game_env", unwrapped)
        self.robot_seed = getattr(source, "robot_seed", None)
        self._tracks: list[list[tuple[float, np.ndarray]]] = [[] for _ in range(self.m)]
        self._sent: list[list[np.ndarray]] = [[] for _ in range(self.m)]
        self._chaser = -1
        self._attacking = False
        self._plan: BallPlan | None = None
        self._world_velocity = np.zeros((self.m, 2))
        self._targets = np.zeros((self.m, 2))
        self.ball_planner = BallPlanner(
            self.field, self.robot.radius, self.robot.radius + BALL_RADIUS + self.config.behind_m,
            self.config.push_speed, min(float(self.robot.kick_max_speed), MAX_KICK_SPEED),
            self.config.ball_plan)
        self.paths: list[np.ndarray] = []
        self.last_poses = np.zeros((self.m, 3))
        self.roles: list[str] = []
        self._scene: TeamScene | None = None

    # -- episode ---------------------------------------------------------------------------------
    def reset(self, seed: int | None = None) -> None:
        self.predictor.reset()
        self.camera_tracks.reset()
        for history in self._histories:
            history.reset()
        self.planner.reset(np.random.default_rng(seed))
        if self.robot_seed is None:
            self.slip.forget()  # a new episode draws new robots: what the maps learnt is theirs
        self._tracks = [[] for _ in range(self.m)]
        self._sent = [[] for _ in range(self.m)]
        self._chaser = -1
        self._attacking = False
        self._plan = None
        self._world_velocity[:] = 0.0
        self._scene = None

    # -- frames ----------------------------------------------------------------------------------
    def _team_frame(self, team: str) -> tuple[float, float]:
        return (1.0, 0.0) if team == "blue" else (-1.0, math.pi)

    def perceive(self, info: dict[str, Any]) -> TeamScene:
        """What the team knows this frame, in the team frame (updates the pose histories and the
        camera tracks: once per frame). :meth:`act` perceives on its own; a caller that reads
        the scene first (``agents/skill_team.py`` chooses skills on it) hands it on unchanged."""
        if self._scene is not None:
            return self._scene
        m = self.m
        sign, turn = self._team_frame(info["team"])
        own = np.asarray(info["own"], dtype=np.int64)
        others = np.ones(2 * m, dtype=bool)
        others[own] = False
        opp = np.flatnonzero(others)
        vision = info["vision"]
        robots, ages = np.asarray(vision["robots"], dtype=float), vision["robot_age_frames"]
        now = float(vision["time_s"])
        # Own robots: predicted to the moment the new command acts (world frame), then turned.
        poses = np.empty((m, 3))
        for i in range(m):
            w = int(own[i])
            history = self._histories[i]
            history.push(robots[w], int(ages[w]), info["encoders"]["wheel_speeds"][i],
                         info["commands_in_flight"][i])
            poses[i] = self.predictor.predict_from(history, None)
            self._track(i, now, robots[w], int(ages[w]))
        poses[:, 0:2] *= sign
        poses[:, 2] += turn
        # Opponents and ball: their camera tracks carried forward to the moment the new
        # command acts.
        bodies = np.vstack([robots[:, 0:2], np.asarray(vision["ball"], dtype=float)[None]])
        captured = now - self.frame_dt * np.append(np.asarray(ages, dtype=float),
                                                   vision["ball_age_frames"])
        self.camera_tracks.push(captured, bodies)
        tracked, tracked_vel = self.camera_tracks.estimate(now + self.command_delay_s)
        lim = np.array([self.field.length / 2 - 0.03, self.field.width / 2 - 0.03])
        ball = np.clip(sign * tracked[-1], -lim, lim)
        self._scene = TeamScene(poses, sign * tracked[opp], ball, sign * tracked_vel[-1],
                                sign * tracked_vel[opp], now)
        return self._scene

    def act(self, observation: Any, info: dict[str, Any]) -> np.ndarray:
        cfg, m = self.config, self.m
        scene = self.perceive(info)
        self._scene = None
        poses, opp_xy, ball, ball_vel = scene.poses, scene.opponents, scene.ball, scene.ball_vel
        vmax, now = self.robot.max_speed, scene.time_s
        self.last_poses = poses
        targets, headings, kicks, dribble, direct = self._roles(poses, opp_xy, ball, ball_vel)
        pushing = np.isfinite(direct[:, 0])
        # Obstacles: own robots, opponents, the ball; clearance per robot (0: ignore).
        obstacles = np.vstack([poses[:, 0:2], opp_xy, ball[None]])
        clearance = np.full((m, 2 * m + 1), cfg.robot_clearance)
        clearance[np.arange(m), np.arange(m)] = 0.0
        clearance[:, -1] = np.where(pushing, 0.0, cfg.ball_clearance)
        clearance[self._ball_blockers(), -1] = 0.0
        jumped = np.hypot(*(targets - self._targets).T) > cfg.replan_jump_m
        self.planner.restart(jumped)
        self._targets = targets
        self.paths = self.planner.step(poses[:, 0:2], targets, obstacles, clearance)
        actions = np.zeros((m, 5))
        for i in range(m):
            if pushing[i]:
                velocity = direct[i]
            else:
                velocity = follow_path(self.paths[i], cfg.reach_m, self._speed_limit)
            self._world_velocity[i] = velocity
            speed = float(np.hypot(*velocity))
            omega = heading_rate(headings[i], poses[i, 2], cfg.heading_gain, cfg.max_turn)
            direction = math.atan2(velocity[1], velocity[0])
            if cfg.online_slip and self.slip.samples[i]:
                body = self.slip.body_command(i, direction, speed, omega, poses[i, 2])
            else:
                body = np.array([*world_to_body(velocity, poses[i, 2]), omega])
            self._sent[i].append((now, body))
            del self._sent[i][:-24]
            actions[i, 0:2] = body[0:2] / vmax
            actions[i, 2] = body[2] / self.robot.max_angular_speed
            actions[i, 3] = kicks[i]
            actions[i, 4] = 1.0 if dribble[i] else 0.0
        if cfg.online_slip:
            self._learn_slip(poses, obstacles)
        return np.clip(actions, -1.0, 1.0).astype(np.float32).reshape(-1)

    def _speed_limit(self, remaining: float) -> float:
        return stopping_speed(remaining, self.config.cruise_speed, self.config.deceleration)

    # -- positions (team frame) -------------------------------------------------------------------
    def keeper_spot(self, ball: np.ndarray, ball_vel: np.ndarray) -> np.ndarray:
        """The goalkeeper's spot: on its line, at the ball's predicted crossing."""
        f = self.field
        x_goal = -f.length / 2 + self.robot.radius + 0.06
        y_goal = ball[1] * 0.5
        if ball_vel[0] < -0.3:
            y_goal = ball[1] + ball_vel[1] * (x_goal - ball[0]) / ball_vel[0]
        y_goal = float(np.clip(y_goal, -f.goal_width / 2 + 0.05, f.goal_width / 2 - 0.05))
        return np.array([x_goal, y_goal])

    def defender_spot(self, ball: np.ndarray, rank: int, n_defenders: int) -> np.ndarray:
        """Defender ``rank`` of ``n_defenders``: on the line from the own goal to the ball, side
        by side across it."""
        own_goal = np.array([-self.field.length / 2, 0.0])
        line = ball - own_goal
        line /= max(float(np.hypot(*line)), 1e-9)
        perpendicular = np.array([-line[1], line[0]])
        depth = float(np.clip(np.hypot(*(ball - own_goal)) - 0.8, 0.9, 2.0))
        offset = (rank - (n_defenders - 1) / 2) * 0.45 if n_defenders > 1 else 0.0
        return own_goal + line * depth + perpendicular * offset

    def support_spot(self, ball: np.ndarray, index: int) -> np.ndarray:
        """Support on its own wing (by index, so that none crosses the field, or the shot,
        when the chaser changes), level with the ball, a little behind it when the ball is on
        that wing."""
        wing = 1.0 if index % 2 else -1.0
        x = ball[0] + (0.5 if abs(ball[1] - wing * 1.3) > 0.6 else -0.6)
        return np.array([min(x, self.field.length / 2 - 1.0), wing * 1.3])

    def _keep_on_field(self, targets: np.ndarray) -> None:
        """Clip targets (m, 2) in place to where a robot fits inside the boundary."""
        f = self.field
        lo = np.array([f.boundary_half_length, f.boundary_half_width]) - self.robot.radius - 0.03
        np.clip(targets, -lo, lo, out=targets)

    # -- roles -----------------------------------------------------------------------------------
    def _ball_blockers(self) -> list[int]:
        """The robots that ignore the ball as an obstacle: the goalkeeper on its line blocks it."""
        return [0] if self._chaser != 0 else []

    def _chaser_candidates(self, in_box: bool) -> np.ndarray:
        """The robots that may play the ball: the field players, and the goalkeeper for a slow
        ball in its box."""
        return np.arange(self.m) if in_box else np.arange(1, self.m)

    def _roles(self, poses: np.ndarray, opponents: np.ndarray, ball: np.ndarray,
               ball_vel: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                              np.ndarray]:
        """Targets (m, 2), headings (m,), kick values (m,), dribble flags (m,) and direct world
        velocities (m, 2; NaN: follow the planned path) in the team frame."""
        cfg, m, f = self.config, self.m, self.field
        half_l = f.length / 2
        contact = self.robot.radius + BALL_RADIUS
        targets = np.zeros((m, 2))
        headings = np.zeros(m)
        kicks = np.zeros(m)
        dribble = np.zeros(m, dtype=bool)
        direct = np.full((m, 2), np.nan)
        xy = poses[:, 0:2]
        to_ball = ball - xy
        headings[:] = np.arctan2(to_ball[:, 1], to_ball[:, 0])
        # The goalkeeper leaves its line only for a slow ball in its box; a fast one it blocks.
        in_box = (ball[0] < -half_l + f.defense_area_depth
                  and abs(ball[1]) < f.defense_area_width / 2
                  and float(np.hypot(*ball_vel)) < cfg.keeper_chase_speed)
        # The chaser: the field player (or the goalkeeper, for a ball in its box) closest to
        # the ball's staging point for the current plan, with hysteresis.
        plan = self._plan
        a = math.atan2(-ball[1], half_l - ball[0]) if plan is None else plan.direction
        u = np.array([math.cos(a), math.sin(a)])
        stage = ball - u * (contact + cfg.behind_m)
        cost = np.hypot(*(stage - xy).T) + 0.6 * (to_ball @ u < 0.0)
        if self._chaser >= 0:
            cost[self._chaser] -= cfg.chaser_hysteresis_m
        candidates = self._chaser_candidates(in_box)
        chaser = int(candidates[np.argmin(cost[candidates])])
        if chaser != self._chaser:
            self._attacking = False
        self._chaser = chaser
        # The plan: kept while attacking, and while it holds otherwise.
        if plan is None or not self._attacking:
            blockers = np.vstack([opponents, np.delete(xy, chaser, axis=0)])
            if in_box:
                plan = self.ball_planner.clearance(ball, blockers, plan)
            else:
                plan = (self.ball_planner.plan(ball, blockers) if plan is None
                        else self.ball_planner.keep(plan, ball, blockers))
        self._plan = plan
        a, kick_value, tolerance = plan.direction, plan.kick, plan.tolerance
        u = np.array([math.cos(a), math.sin(a)])
        normal = np.array([-u[1], u[0]])
        stage = ball - u * (contact + cfg.behind_m)
        targets[0] = self.keeper_spot(ball, ball_vel)
        # Field players: defenders (lower indices) between the ball and the own goal, support
        # (higher indices) out on the wings, clear of the shot.
        field_players = [i for i in range(1, m) if i != chaser]
        n_def = (m - 1) // 2
        for rank, i in enumerate(field_players):
            if i <= n_def:
                targets[i] = self.defender_spot(ball, rank, n_def)
            else:
                targets[i] = self.support_spot(ball, i)
        # The chaser: to the staging point behind the ball on the plan's line, facing along
        # it; then along the line onto the ball (dribbler on), kicking once aligned. Entering
        # and leaving the attack have hysteresis (the latency makes every decision late).
        here = xy[chaser]
        along = float((here - ball) @ u)  # -contact: touching the ball from behind
        lateral = float((here - ball) @ normal)
        heading_error = abs(math.remainder(a - poses[chaser, 2], 2.0 * math.pi))
        sideways = abs(float(self._world_velocity[chaser] @ normal))
        if self._attacking:  # (the ball beside the robot, no longer in front: along > -6 cm)
            self._attacking = (abs(lateral) < cfg.leave_lateral_m
                               and heading_error < cfg.leave_heading_rad
                               and -cfg.leave_behind_m < along < -0.06
                               and float(np.hypot(*(ball - plan.ball))) < cfg.leave_ball_m)
        else:
            self._attacking = (abs(lateral) < cfg.enter_lateral_m
                               and heading_error < cfg.enter_heading_rad
                               and -cfg.enter_behind_m < along < -contact + 0.01
                               and sideways < cfg.enter_sideways_speed)
            if self._attacking:
                self._plan = plan = plan._replace(ball=ball.copy())
        headings[chaser] = a
        if self._attacking:
            correction = float(np.clip(-cfg.lateral_gain * lateral, -0.3, 0.3))
            direct[chaser] = u * cfg.push_speed + normal * correction
            targets[chaser] = ball
            dribble[chaser] = True
            if heading_error < tolerance and abs(lateral) < cfg.kick_lateral_m:
                kicks[chaser] = kick_value
        else:
            targets[chaser] = stage
        self._keep_on_field(targets)
        self.roles = ["chaser" if i == chaser else ("keeper" if i == 0 else
                      ("defender" if i <= n_def else "support")) for i in range(m)]
        return targets, headings, kicks, dribble, direct

    # -- online slip learning ------------------------------------------------------------------
    def _track(self, i: int, now: float, pose: np.ndarray, age: int) -> None:
        if age == self.vision_frames:  # a fresh detection: captured ``age`` frames ago
            self._tracks[i].append((now - age * self.frame_dt, np.array(pose, dtype=float)))
            del self._tracks[i][:-self.slip.window]

    def _learn_slip(self, poses: np.ndarray, obstacles: np.ndarray) -> None:
        """Samples for the online slip map: windows of fresh camera detections, clear of other
        bodies, over which the commanded *world* velocity stayed steady (the robot may turn)."""
        window, delay = self.slip.window, self.command_delay_s
        gaps = np.hypot(obstacles[None, :, 0] - poses[:, None, 0],
                        obstacles[None, :, 1] - poses[:, None, 1])
        gaps[np.arange(self.m), np.arange(self.m)] = np.inf
        clear = (gaps.min(axis=1) >= 0.3).tolist()  # contacts and the dribbler move robots too
        for i in range(self.m):
            track = self._tracks[i]
            if not clear[i] or len(track) < window or len(self._sent[i]) < 20:
                continue
            if track[-1][0] - track[0][0] > (window - 0.5) * self.frame_dt:
                continue  # a dropout inside the window
            times = np.array([t for t, _ in track])
            # The commands that acted from a response time before the window to its end.
            acting = [(t, b) for t, b in self._sent[i] if times[0] - 0.2 <= t + delay <= times[-1]]
            if len(acting) < window:
                continue
            track_poses = np.array([p for _, p in track])
            heading = np.interp([t + delay for t, _ in acting], times,
                                np.unwrap(track_poses[:, 2]))
            body = np.array([b for _, b in acting])
            c, s = np.cos(heading), np.sin(heading)
            world = np.stack([c * body[:, 0] - s * body[:, 1], s * body[:, 0] + c * body[:, 1]], 1)
            if np.ptp(world, axis=0).max() > 0.25:
                continue  # accelerating: the speed loops lag, which is not slip
            measured = fit_track_velocity(times, track_poses)
            mid = float(np.unwrap(track_poses[:, 2]).mean())
            command = np.array([*world_to_body(world.mean(axis=0), mid), body[:, 2].mean()])
            self.slip.learn(i, command, measured)

    # -- the PettingZoo game ---------------------------------------------------------------------
    def act_parallel(self, observations: dict[str, np.ndarray],
                     infos: dict[str, dict]) -> dict[str, np.ndarray]:
        """One team of ``SoccerParallelEnv``: ``observations``/``infos`` hold this team's agents
        (others may be there too; the team is that of the first info). The gym view's info is
        the agents' own: the game's camera report, each robot's encoders and commands in
        flight, as ``OmniSoccer5v5-v0`` builds it, so both play alike."""
        team = infos[next(iter(infos))]["team"]
        names = [f"{team}_{i}" for i in range(self.m)]
        flat = np.concatenate([np.asarray(observations[n], dtype=float) for n in names])
        mine = [infos[n] for n in names]
        own = np.arange(self.m) if team == "blue" else np.arange(self.m, 2 * self.m)
        info = {"team": team, "own": own, "vision": mine[0]["game"]["vision"],
                "encoders": {"wheel_speeds": np.stack([i["encoders"]["wheel_speeds"]
                                                       for i in mine])},
                "commands_in_flight": [i["commands_in_flight"] for i in mine]}
        actions = self.act(flat, info).reshape(self.m, -1)
        return {name: actions[i] for i, name in enumerate(names)}
