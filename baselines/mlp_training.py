"""The MLP predictor's data and training, and the agent that trains it: ``mlp_goto``.

Pruter et al. (2007, Sect. 3.3, Figs. 15-16) train a 9-3-3 feed-forward network to predict the
robot's pose 7 frames ahead through the latency, on "800 plus 400" patterns of recorded runs.
Here the runs are ``OmniGoTo-v0`` episodes (``collect_goto_log``): camera poses only (label:
the camera pose ``horizon`` frames later, no truth), collected while the robot is driven by
``GoToController`` on the odometry prediction with the position gain drawn per episode (so that
the data cover slow and brisk approaches). 800 training and 400 test patterns, batch gradient
descent with eta = 1/2000 for at most 10,000 iterations (``MLPPredictor`` defaults).

This module sits above the predictors (``prediction.py``), the network (``mlp_predictor.py``)
and the agent that drives the runs (``latency.PredictorGoToAgent``); none of them imports it, so
the imports run one way. The runs are played by the one episode loop (``rollout.py``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mavsoccer.baselines.latency import PredictorGoToAgent
from mavsoccer.baselines.mlp_predictor import MLPPredictor, make_patterns
from mavsoccer.baselines.naive import GoToGains
from mavsoccer.baselines.prediction import PosePredictor, default_horizon, make_pose_predictor
from mavsoccer.baselines.rollout import play_episode

__all__ = [
    "DATA_SEED_BASE",
    "GoToLog",
    "MLPGoToAgent",
    "collect_goto_log",
    "make_goto_copy",
    "predict_on_log",
    "split_patterns",
    "train_mlp_predictor",
]

DATA_SEED_BASE = 3_500_000  # episode seeds of pattern collection: outside the protocol's ranges


@dataclass
class GoToLog:
    """Per agent step of some OmniGoTo episodes, concatenated with ``episode`` ids: the camera
    report (``poses`` (T, 3)) and whether it was fresh, the target pose, the last H commands
    sent before the step (``commands`` (T, 3 H), robot frame SI), the encoder speeds (T, 3) and
    the commands in flight (list of dicts). Truth is kept apart (``truth`` (T, 3)) for analysis
    only; no predictor is trained on it."""

    poses: np.ndarray
    fresh: np.ndarray
    targets: np.ndarray
    commands: np.ndarray
    encoders: np.ndarray
    in_flight: list
    ages: np.ndarray
    episode: np.ndarray
    truth: np.ndarray

    def patterns(self, horizon: int, with_commands: bool = False
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(X, Y, step index) of every pattern whose four camera poses were fresh detections."""
        xs, ys, idx = [], [], []
        for ep in np.unique(self.episode):
            rows = np.flatnonzero(self.episode == ep)
            extra = self.commands[rows] if with_commands else None
            x, y = make_patterns(self.poses[rows], self.targets[rows], horizon, extra)
            t = np.arange(2, rows.size - horizon)
            if t.size == 0:
                continue
            fresh = self.fresh[rows]
            ok = fresh[t] & fresh[t - 1] & fresh[t - 2] & fresh[t + horizon]
            xs.append(x[ok])
            ys.append(y[ok])
            idx.append(rows[t[ok]])
        width = 9 + (self.commands.shape[1] if with_commands else 0)
        if not xs:
            return np.zeros((0, width)), np.zeros((0, 3)), np.zeros(0, dtype=int)
        return np.concatenate(xs), np.concatenate(ys), np.concatenate(idx)


def predict_on_log(predictor: PosePredictor, log: GoToLog, steps: np.ndarray) -> np.ndarray:
    """``predictor``'s predictions (n, 3) at the given rows of ``log``, from what the robot knew
    there (the camera poses of the episode up to the row, its encoders, commands in flight and
    the last commands sent)."""
    out = np.zeros((len(steps), 3))
    n_commands = log.commands.shape[1] // 3
    for j, i in enumerate(np.asarray(steps, dtype=int)):
        first = int(np.flatnonzero(log.episode == log.episode[i])[0])
        lo = max(first, i - 15)
        out[j] = predictor.predict(
            log.poses[lo:i + 1], log.in_flight[i], log.encoders[lo:i + 1], log.targets[i],
            int(log.ages[i]), log.commands[i].reshape(n_commands, 3))
    return out


def make_goto_copy(env: Any) -> Any:
    """A fresh ``OmniGoToEnv`` with ``env``'s configuration (wrapped or not)."""
    from mavsoccer.envs.soccer.goto_env import OmniGoToEnv

    u = env.unwrapped
    config = u.config
    return OmniGoToEnv(
        distance_range=u.distance_range, position_tolerance_m=u.position_tolerance_m,
        heading_tolerance_rad=u.heading_tolerance_rad, hold_s=u.hold_frames * u.frame_dt,
        terminate_on_settle=u.terminate_on_settle, field=config.field,
        latency=config.latency, vision=config.vision, variation=config.variation,
        robot=config.robot, physics_hz=config.physics_hz, robot_seed=u.robot_seed,
        time_limit_s=u.time_limit_s, n_per_team=config.n_per_team)


_LOG_FIELDS = ("poses", "fresh", "targets", "commands", "encoders", "in_flight", "ages",
               "episode", "truth")


def collect_goto_log(env: Any, episodes: int, seed: int = DATA_SEED_BASE,
                     gain_range: tuple[float, float] = (1.0, 4.0),
                     n_commands: int | None = None,
                     driver: PosePredictor | None = None) -> GoToLog:
    """Drive ``episodes`` OmniGoTo episodes (seeds ``seed + i``) with ``GoToController`` on the
    pose ``driver`` predicts (default: the odometry prediction), its position and heading gains
    drawn per episode from ``gain_range`` (a ``latency.PredictorGoToAgent``), and log what the
    robot knew at every step, before it acted."""
    u = env.unwrapped
    driver = make_pose_predictor("odometry", u) if driver is None else driver
    rng = np.random.default_rng(seed)
    rows: dict[str, list] = {k: [] for k in _LOG_FIELDS}
    fresh_age = u.config.latency.vision_frames
    for ep in range(episodes):
        gain = float(rng.uniform(*gain_range))
        agent = PredictorGoToAgent(u, driver, GoToGains(position_gain=gain, heading_gain=gain),
                                   n_commands=n_commands)

        def log_step(t: int, observation: Any, info: dict[str, Any], ep: int = ep,
                     agent: PredictorGoToAgent = agent) -> None:
            vision = info["vision"]
            rows["poses"].append(np.array(vision["pose"], dtype=float))
            rows["fresh"].append(vision["age_frames"] <= fresh_age)
            rows["ages"].append(vision["age_frames"])
            rows["targets"].append(np.array(info["target"]["pose"], dtype=float))
            rows["commands"].append(agent.history.recent_commands.reshape(-1))  # sent before
            rows["encoders"].append(np.array(info["encoders"]["wheel_speeds"], dtype=float))
            rows["in_flight"].append(info["commands_in_flight"])
            rows["episode"].append(ep)
            rows["truth"].append(np.array(info["truth"]["pose"], dtype=float))  # analysis only

        play_episode(env, agent, seed + ep, on_step=log_step)  # the agent reads no truth
    return GoToLog(
        poses=np.array(rows["poses"]), fresh=np.array(rows["fresh"], dtype=bool),
        targets=np.array(rows["targets"]), commands=np.array(rows["commands"]),
        encoders=np.array(rows["encoders"]), in_flight=rows["in_flight"],
        ages=np.array(rows["ages"]), episode=np.array(rows["episode"]),
        truth=np.array(rows["truth"]))


def split_patterns(x: np.ndarray, y: np.ndarray, rng: np.random.Generator,
                   n_train: int = 800, n_test: int = 400) -> tuple[np.ndarray, ...]:
    """A random split into the chapter's 800 training and 400 test patterns (fewer if the data
    are short: two thirds / one third)."""
    order = rng.permutation(x.shape[0])
    if x.shape[0] < n_train + n_test:
        n_train = (2 * x.shape[0]) // 3
        n_test = x.shape[0] - n_train
    train, test = order[:n_train], order[n_train:n_train + n_test]
    return x[train], y[train], x[test], y[test]


def train_mlp_predictor(env: Any, with_commands: bool = False, n_hidden: int = 3,
                        horizon: int | None = None, episodes: int = 20, seed: int = 0,
                        max_iterations: int = 10_000, log: GoToLog | None = None
                        ) -> MLPPredictor:
    """Collect patterns on a copy of ``env`` (or use ``log``) and train the network."""
    u = env.unwrapped
    horizon = default_horizon(u) if horizon is None else int(horizon)
    if log is None:
        copy = make_goto_copy(env)
        try:
            log = collect_goto_log(copy, episodes, seed=DATA_SEED_BASE + 1000 * int(seed))
        finally:
            copy.close()
    x, y, _ = log.patterns(horizon, with_commands)
    rng = np.random.default_rng(seed)
    x_train, y_train, x_test, y_test = split_patterns(x, y, rng)
    model = MLPPredictor(n_inputs=x.shape[1], n_hidden=n_hidden, max_iterations=max_iterations)
    return model.fit(x_train, y_train, rng, x_test, y_test)


class MLPGoToAgent(PredictorGoToAgent):
    """``mlp_goto``: the controller on the network's prediction (Sect. 3.3). Without a
    ``model``, the network is trained at construction on patterns from a copy of the env
    (``episodes`` OmniGoTo runs give the chapter's 800 + 400 patterns; 1 to 3 s of CPU);
    ``variant="mlp_commands"`` also feeds it the commands sent."""

    def __init__(self, env: Any, gains: GoToGains | None = None, variant: str = "mlp",
                 model: MLPPredictor | str | Path | None = None, seed: int = 0,
                 episodes: int = 20) -> None:
        if variant not in ("mlp", "mlp_commands"):
            raise ValueError(f"variant must be 'mlp' or 'mlp_commands', got {variant!r}")
        if model is None:
            model = train_mlp_predictor(env, with_commands=variant == "mlp_commands",
                                        seed=seed, episodes=episodes)
        super().__init__(env, make_pose_predictor(variant, env, model=model), gains)
