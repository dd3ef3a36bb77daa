"""A learned 5v5 team that starts from the chapter's team: behaviour cloning, then DAgger.

Self-play PPO from scratch did not learn to score in our budgets (README, issue 11's
diagnosis): a robot has to find a 3 cm deep kick zone through 234 ms of latency before any goal
rewards it. Imitation gives it the chapter's skills first. The teacher is ``scripted_team``
(Pruter et al. 2007: the ball planner, the GA path planner, odometry prediction and the online
slip map), and the student is one policy shared by the team's five robots, acting on each
robot's own mirrored observation only (``observation.py``), with no planner or memory of its
own; ``features="egocentric"`` appends values computed from that row alone
(``team_features.py``: the pose dead-reckoned over the commands in flight, the ball and the
shot line at the kicker's scale), and ``"egocentric_own"`` also leaves out the row's raw
team-mate and opponent parts. It learns in two steps, top to bottom in
:func:`train_imitation`, and can then choose among its rounds (:func:`select_round`):

1. **Behaviour cloning** (Pomerleau 1991, "Efficient Training of Artificial Neural Networks
   for Autonomous Navigation"): the teacher plays matches against a mix of opponents, and every
   robot's observation is paired with the teacher's action for it; the policy's mean action is
   fitted to those by least squares.
2. **DAgger** (Ross, Gordon and Bagnell 2011, "A Reduction of Imitation Learning and Structured
   Prediction to No-Regret Online Learning", AISTATS): the student plays, the teacher, fed the
   same observations and infos, says what it would have done, and the labelled frames join the
   data set; refit, repeat. A clone that only ever saw the teacher's states drifts into states
   the teacher never visits; DAgger labels exactly those.
3. **The best round** (``select_matches``): DAgger returns the best of its rounds' policies on
   validation matches, not the last (Ross et al. 2011, Algorithm 3.1); ours differ from round
   to round by more than a goal a match.

The result is an ordinary SB3 PPO checkpoint (``checkpoints.save_checkpoint``): the leaderboard
plays it like any learned team (``PolicyAgent`` computes the checkpoint's features from the
plain observation; ``finetune.py`` starts PPO from one). Data seeds are below the validation
range (``evaluate.VALIDATION_SEED_BASE``).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from mavsoccer.agents.imitation_plot import plot_rounds
from mavsoccer.envs import OMNI_SOCCER_5V5

__all__ = ["ImitationConfig", "TeamDataset", "collect_match", "imitation_command",
           "run_config", "select_round", "step_size_scale", "switch_targets",
           "train_imitation", "validation_goal_diff"]

DATA_SEED_BASE = 20_000  # below evaluate.VALIDATION_SEED_BASE (500 000)
# Matches that choose among the rounds' students: inside the validation range, far from both
# its other users (evaluate.VALIDATION_SEED_BASE + seed) and the held-out 1 000 000 on.
SELECTION_SEED_BASE = 800_000
LR_SCHEDULES = ("constant", "cosine")


@dataclass(frozen=True)
class ImitationConfig:
    """Everything one imitation run depends on (recorded in the checkpoint's metadata)."""

    teacher: str = "scripted_team"
    # The teacher's opponents while collecting; matches are spread evenly over them and over
    # both sides of the field.
    opponents: tuple[str, ...] = ("idle", "random", "scripted_team")
    demo_matches: int = 24  # behaviour cloning: the teacher plays
    dagger_rounds: int = 3
    dagger_matches: int = 12  # per round: the student plays, the teacher labels
    match_seconds: float = 30.0
    net_arch: tuple[int, ...] = (256, 256)
    epochs: int = 15  # per fit, over the whole aggregated data set
    batch_size: int = 1024
    learning_rate: float = 1e-3
    # The fit's step size over its epochs: "constant", or "cosine" (decays to 0 by the fit's
    # last batch; Loshchilov and Hutter 2017, "SGDR", without restarts), so that the student a
    # round ends with is not the last of a noisy walk at the full step size.
    lr_schedule: str = "constant"
    # The policy's exploration noise if PPO fine-tunes it (std e^-1.5 = 0.22 of an action unit).
    log_std_init: float = -1.5
    # What the policy sees beside each robot's observation row: "none", "egocentric", or
    # "egocentric_own" (the same, the row's raw team-mate and opponent parts left out)
    # (agents/team_features.py: own pose carried over the commands in flight, the ball and the
    # shot line at the kicker's scale, the robot's slot).
    features: str = "none"
    # The label for "no kick" and "dribbler off". The env reads > 0 as on, so the teacher's 0
    # sits on the threshold, and a regression's small errors around it fire weak kicks that
    # spend the kicker's charge (measured: a student asking to kick in half of its frames);
    # -1 puts "off" as far from the threshold as the action space allows.
    off_label: float = 0.0
    # Kicks and the dribbler are on in a few % of the teacher's frames (kick 4.6 %, dribble 6 %
    # in a match against idle), so an unweighted fit learns "never": weigh each switch's on and
    # off rows equally in the loss (class balancing).
    balance_switches: bool = False
    # DAgger returns the best of its rounds' students on validation matches (Ross et al. 2011,
    # Algorithm 3.1): with select_matches > 0 every round's student plays that many matches
    # against each opponent (the same seeds for every round) and the best mean goal difference
    # is the run's checkpoint; 0 keeps the last round's.
    select_matches: int = 0
    seed: int = 0
    env_kwargs: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.demo_matches < 1 or self.dagger_rounds < 0 or self.dagger_matches < 0:
            raise ValueError("demo_matches must be >= 1, dagger_rounds and dagger_matches >= 0")
        if self.select_matches < 0:
            raise ValueError(f"select_matches must be >= 0, got {self.select_matches}")
        if self.match_seconds <= 0 or self.epochs < 1 or self.batch_size < 1:
            raise ValueError("match_seconds, epochs and batch_size must be positive")
        if not self.net_arch or any(int(w) < 1 for w in self.net_arch):
            raise ValueError(f"net_arch must be one or more layer widths >= 1, got "
                             f"{self.net_arch}")
        from mavsoccer.agents.team_features import FEATURE_SETS

        if self.features not in FEATURE_SETS:
            raise ValueError(f"features must be one of {FEATURE_SETS}, got {self.features!r}")
        if self.lr_schedule not in LR_SCHEDULES:
            raise ValueError(f"lr_schedule must be one of {LR_SCHEDULES}, got "
                             f"{self.lr_schedule!r}")
        if not -1.0 <= self.off_label <= 0.0:
            raise ValueError(f"off_label must be in [-1, 0], got {self.off_label}")
        unknown = set(self.opponents) - {"idle", "random", "scripted_team"}
        if not self.opponents or unknown:
            raise ValueError(f"opponents must be some of idle, random, scripted_team; got "
                             f"{self.opponents}")


@dataclass
class TeamDataset:
    """Aggregated (policy input row, target action row) pairs, one row per robot and frame: the
    observation row with its features if any, the teacher's action with the switches' off
    label (``switch_targets``)."""

    observations: list[np.ndarray] = field(default_factory=list)
    actions: list[np.ndarray] = field(default_factory=list)

    def add(self, observations: np.ndarray, actions: np.ndarray) -> None:
        self.observations.append(np.asarray(observations, dtype=np.float32))
        self.actions.append(np.asarray(actions, dtype=np.float32))

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        return np.concatenate(self.observations), np.concatenate(self.actions)

    def __len__(self) -> int:
        return sum(len(a) for a in self.actions)


def _match_env(opponent: str, side: str, match_seconds: float, env_kwargs: dict[str, Any]):
    from mavsoccer.agents.evaluate import make_env
    from mavsoccer.agents.round_robin import match_env
    from mavsoccer.baselines import make_agent

    kwargs = {"match_seconds": match_seconds, **env_kwargs}
    if opponent in ("idle", "random"):
        return make_env(OMNI_SOCCER_5V5, opponent=opponent, team=side, **kwargs)
    return match_env(lambda env: make_agent(opponent, env), side, **kwargs)


def collect_match(opponent: str, side: str, seed: int, config: ImitationConfig,
                  student: Callable[[np.ndarray], np.ndarray] | None = None
                  ) -> tuple[np.ndarray, np.ndarray, dict[str, float]]:
    """One match of the teacher's team (or the ``student``'s, labelled by the teacher).

    Returns every robot's observation rows (frames x 5, obs_dim), the teacher's action rows
    for them (frames x 5, 5) and the match's metrics. The teacher sees every frame whoever acts,
    so its memory (pose histories, camera tracks, slip maps) follows the match actually played.
    """
    from mavsoccer.baselines import make_agent

    env = _match_env(opponent, side, config.match_seconds, config.env_kwargs)
    try:
        teacher = make_agent(config.teacher, env)
        robots = int(env.unwrapped.n_per_team)
        observation, info = env.reset(seed=seed)
        teacher.reset(seed=seed)
        rows, labels = [], []
        done = False
        while not done:
            obs_rows = np.asarray(observation, dtype=np.float32).reshape(robots, -1)
            label = np.asarray(teacher.act(observation, info), dtype=np.float32).reshape(robots, -1)
            rows.append(obs_rows)
            labels.append(label)
            action = label if student is None else student(obs_rows)
            observation, _, terminated, truncated, info = env.step(
                np.asarray(action, dtype=np.float32).reshape(-1))
            done = terminated or truncated
        metrics = env.unwrapped.episode_metrics()
    finally:
        env.close()
    return (np.concatenate(rows), np.concatenate(labels), metrics)


def _spaces_env(observation_space: spaces.Box, action_space: spaces.Box) -> gym.Env:
    """A stand-in env with the per-robot spaces, so that SB3 can build a PPO model around the
    policy (nothing ever steps it)."""

    class _Spaces(gym.Env):
        def __init__(self) -> None:
            self.observation_space = observation_space
            self.action_space = action_space

        def reset(self, *, seed=None, options=None):  # pragma: no cover - never called
            raise RuntimeError("the imitation model's env is a placeholder")

        def step(self, action):  # pragma: no cover - never called
            raise RuntimeError("the imitation model's env is a placeholder")

    return _Spaces()


class _Student:
    """The policy's deterministic action on normalised observation rows (for DAgger)."""

    def __init__(self, model: Any, mean: np.ndarray, std: np.ndarray,
                 features: Callable[[np.ndarray, np.ndarray], np.ndarray] | None) -> None:
        self.model, self.mean, self.std, self.features = model, mean, std, features

    def __call__(self, rows: np.ndarray) -> np.ndarray:
        import torch

        if self.features is not None:
            rows = self.features(rows, np.arange(len(rows)))
        x = torch.as_tensor(np.clip((rows - self.mean) / self.std, -10.0, 10.0),
                            dtype=torch.float32)
        with torch.no_grad():
            return np.clip(_mean_action(self.model.policy, x).numpy(), -1.0, 1.0)


def _mean_action(policy: Any, observations: Any) -> Any:
    features = policy.extract_features(observations, policy.pi_features_extractor)
    return policy.action_net(policy.mlp_extractor.forward_actor(features))


def switch_targets(labels: np.ndarray, off_label: float) -> np.ndarray:
    """The fit's targets: the teacher's action rows with "no kick" and "dribbler off" (<= 0)
    set to ``off_label`` (a new array)."""
    targets = np.array(labels, dtype=np.float32)
    switches = targets[:, 3:5]
    switches[switches <= 0.0] = off_label
    return targets


def step_size_scale(step: int, steps: int, schedule: str) -> float:
    """The fit's learning rate at ``step`` of ``steps`` batches, as a fraction of the config's:
    1 throughout ("constant"), or a half cosine from 1 at the first batch to 0 after the last
    ("cosine")."""
    if schedule == "constant":
        return 1.0
    if schedule == "cosine":
        return float(0.5 * (1.0 + np.cos(np.pi * min(step, steps) / steps)))
    raise ValueError(f"schedule must be one of {LR_SCHEDULES}, got {schedule!r}")


def _loss_weights(y: np.ndarray, balance_switches: bool) -> np.ndarray:
    """Per row and action value: 1, or for the kick and dribble switches (if balanced) weights
    that give their on rows and off rows half of the loss each (mean weight 1)."""
    weights = np.ones_like(y, dtype=np.float32)
    if balance_switches:
        for column in (3, 4):
            on = y[:, column] > 0.0
            share = float(on.mean())
            if 0.0 < share < 1.0:
                weights[:, column] = np.where(on, 0.5 / share, 0.5 / (1.0 - share))
    return weights


def _fit(model: Any, x: np.ndarray, y: np.ndarray, config: ImitationConfig,
         rng: np.random.Generator) -> float:
    """Least squares of the policy's mean action on the data; returns the last epoch's loss."""
    import torch

    policy = model.policy
    params = (list(policy.mlp_extractor.policy_net.parameters())
              + list(policy.action_net.parameters()))
    optimizer = torch.optim.Adam(params, lr=config.learning_rate)
    steps = config.epochs * -(-len(x) // config.batch_size)
    scheduler = torch.optim.lr_scheduler.LambdaLR(
        optimizer, lambda step: step_size_scale(step, steps, config.lr_schedule))
    xt, yt = torch.as_tensor(x), torch.as_tensor(y)
    wt = torch.as_tensor(_loss_weights(y, config.balance_switches))
    loss_value = float("nan")
    for _ in range(config.epochs):
        order = torch.as_tensor(rng.permutation(len(x)))
        total = 0.0
        for start in range(0, len(x), config.batch_size):
            batch = order[start:start + config.batch_size]
            loss = torch.mean(wt[batch] * (_mean_action(policy, xt[batch]) - yt[batch]) ** 2)
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            scheduler.step()
            total += float(loss.detach()) * len(batch)
        loss_value = total / len(x)
    return loss_value


def _features(config: ImitationConfig) -> Any:
    """The feature transform of ``config.features`` for the matches' env (``None``: rows as
    they are)."""
    from mavsoccer.agents.team_features import feature_transform

    if config.features == "none":
        return None
    env = gym.make(OMNI_SOCCER_5V5, **{"match_seconds": config.match_seconds,
                                       **config.env_kwargs})
    try:
        return feature_transform(config.features, env)
    finally:
        env.close()


def _schedule(n: int, opponents: Sequence[str], first_seed: int) -> list[tuple[str, str, int]]:
    sides = ("blue", "yellow")
    return [(opponents[k % len(opponents)], sides[(k // len(opponents)) % 2], first_seed + k)
            for k in range(n)]


def train_imitation(config: ImitationConfig, run_dir: Path,
                    progress: bool = True) -> tuple[Path, list[dict[str, Any]]]:
    """Behaviour cloning and DAgger rounds. Writes ``run_dir``/``model.zip`` (the checkpoint),
    ``meta.json`` (its record, as ``zoo.install_run`` expects) and ``learning_curve.png``, and
    every round's student as ``rounds/<k>/`` (a ``model.zip`` and ``meta.json`` each).
    Returns the checkpoint's path and one record per round (data size, fit loss, the goal
    difference per opponent of that round's matches: the teacher's in round 0, the student's
    after)."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv
    from tqdm.auto import tqdm

    from mavsoccer.agents.checkpoints import ObservationNormalizer, save_checkpoint
    from mavsoccer.agents.dispatch import pin_torch_threads

    pin_torch_threads()  # the student acts on 5 rows a frame: threads only add overhead
    torch.manual_seed(config.seed)
    rng = np.random.default_rng(config.seed)
    seed = DATA_SEED_BASE + 10_000 * config.seed
    # The data set holds what the fit reads: each row with its features, the fit's targets.
    data = TeamDataset()
    features = _features(config)
    history: list[dict[str, Any]] = []
    started = time.perf_counter()

    def play(n: int, student: Any, label: str) -> dict[str, list[float]]:
        nonlocal seed
        by_opponent: dict[str, list[float]] = {}
        for opponent, side, match_seed in tqdm(_schedule(n, config.opponents, seed), desc=label,
                                               disable=not progress, leave=False):
            rows, labels, metrics = collect_match(opponent, side, match_seed, config, student)
            if features is not None:  # rows are frames x robots: row i is robot i % 5
                rows = features(rows, np.arange(len(rows)))
            data.add(rows, switch_targets(labels, config.off_label))
            by_opponent.setdefault(opponent, []).append(float(metrics["goal_diff"]))
        seed += n
        return by_opponent

    teacher_play = play(config.demo_matches, None, "demonstrations")
    x, y = data.arrays()
    # The observation normaliser is fixed from the demonstrations (VecNormalize's transform).
    mean, var = x.mean(axis=0).astype(np.float64), x.var(axis=0).astype(np.float64)
    normalizer = ObservationNormalizer(mean, var, clip=10.0, epsilon=1e-8)
    std = np.sqrt(var + 1e-8)
    observation_space = spaces.Box(-2.0, 2.0, shape=(x.shape[1],), dtype=np.float32)
    action_space = spaces.Box(-1.0, 1.0, shape=(y.shape[1],), dtype=np.float32)
    policy_kwargs = {"net_arch": list(config.net_arch), "activation_fn": torch.nn.Tanh,
                     "log_std_init": config.log_std_init}
    model = PPO("MlpPolicy", DummyVecEnv([lambda: _spaces_env(observation_space, action_space)]),
                policy_kwargs=policy_kwargs, seed=config.seed, device="cpu")

    saved_kwargs = {"net_arch": list(config.net_arch), "activation_fn": "tanh",
                    "log_std_init": config.log_std_init}
    run_dir = Path(run_dir)

    def save(path: Path) -> Path:
        """The student as it is now, with the rounds so far in its record."""
        meta = {"env_id": OMNI_SOCCER_5V5, "kind": "team", "robots": 5, "algo": "ppo",
                "observation_features": config.features,
                "seed": config.seed, "command": imitation_command(config),
                "timesteps": history[-1]["rows"],  # labelled robot frames
                "imitation": {**asdict(config), "opponents": list(config.opponents),
                              "net_arch": list(config.net_arch)},
                "rounds": list(history), "wall_time_s": round(time.perf_counter() - started, 1),
                "env_kwargs": {"match_seconds": config.match_seconds, **config.env_kwargs}}
        path = save_checkpoint(model, path / "model.zip", "ppo", "MlpPolicy", saved_kwargs,
                               normalizer, meta)
        (path.parent / "meta.json").write_text(json.dumps(meta, indent=2))
        return path

    def refit(round_index: int, student_play: dict[str, list[float]]) -> None:
        x, y = data.arrays()
        loss = _fit(model, normalizer(x), y, config, rng)
        history.append({"round": round_index, "rows": len(x), "loss": loss,
                        "goal_diff": {k: float(np.mean(v)) for k, v in student_play.items()},
                        "wall_time_s": round(time.perf_counter() - started, 1)})
        # Every round's student is kept (DAgger returns the best of them on validation
        # matches; Ross et al. 2011, Algorithm 3.1): rounds/<k>/ is a run folder of its own.
        save(run_dir / "rounds" / str(round_index))
        if progress:
            print(json.dumps(history[-1]))

    refit(0, {f"teacher vs {k}": v for k, v in teacher_play.items()})
    for k in range(1, config.dagger_rounds + 1):
        student = _Student(model, mean, std, features)
        refit(k, play(config.dagger_matches, student, f"DAgger round {k}"))

    path = save(run_dir)
    plot_rounds(history, run_dir / "learning_curve.png")
    if config.select_matches:
        path = select_round(run_dir, config.select_matches, progress)
    return path, history


def validation_goal_diff(checkpoint: Path, config: ImitationConfig,
                         progress: bool = False) -> dict[str, float]:
    """Mean goal difference a match of a team checkpoint against each of ``config.opponents``
    over ``config.select_matches`` validation matches each (half of them on either side;
    seeds from ``SELECTION_SEED_BASE``), as the leaderboard plays it (``PolicyAgent``)."""
    from tqdm.auto import tqdm

    from mavsoccer.agents.policy_agent import PolicyAgent
    from mavsoccer.baselines.rollout import play_episode

    first = SELECTION_SEED_BASE + 10_000 * config.seed
    by_opponent: dict[str, list[float]] = {}
    schedule = _schedule(config.select_matches * len(set(config.opponents)),
                         tuple(dict.fromkeys(config.opponents)), first)
    for opponent, side, seed in tqdm(schedule, desc=f"selection {Path(checkpoint).parent.name}",
                                     disable=not progress, leave=False):
        env = _match_env(opponent, side, config.match_seconds, config.env_kwargs)
        try:
            episode = play_episode(env, PolicyAgent(env, checkpoint), seed)
            by_opponent.setdefault(opponent, []).append(float(episode.metrics["goal_diff"]))
        finally:
            env.close()
    return {opponent: float(np.mean(v)) for opponent, v in by_opponent.items()}


def run_config(run_dir: Path) -> ImitationConfig:
    """The ``ImitationConfig`` a finished run recorded (its ``meta.json``)."""
    recorded = dict(json.loads((Path(run_dir) / "meta.json").read_text())["imitation"])
    for key in ("opponents", "net_arch"):
        recorded[key] = tuple(recorded[key])
    return ImitationConfig(**recorded)


def select_round(run_dir: Path, matches: int, progress: bool = False) -> Path:
    """DAgger's last step: every round's student of the run in ``run_dir`` (``rounds/<k>/``)
    plays ``matches`` validation matches against each of its opponents
    (``validation_goal_diff``), and the best mean goal difference (the later round on a tie)
    becomes the run's ``model.zip`` and ``meta.json``, its record naming the round and every
    round's scores. Also runs on a finished run (``mavsoccer imitate --reselect RUN_DIR``)."""
    from mavsoccer.agents.checkpoints import copy_checkpoint

    run_dir = Path(run_dir)
    config = replace(run_config(run_dir), select_matches=int(matches))
    folder = run_dir / "rounds"
    rounds = sorted(int(p.name) for p in folder.iterdir() if p.name.isdigit()) \
        if folder.is_dir() else []
    if not rounds:
        raise ValueError(f"{run_dir} has no rounds/<k>/ students to choose from")
    started = time.perf_counter()
    scores = {str(k): validation_goal_diff(folder / str(k) / "model.zip", config, progress)
              for k in rounds}
    best = max(scores, key=lambda k: (float(np.mean(list(scores[k].values()))), int(k)))
    meta = json.loads((run_dir / "meta.json").read_text())
    meta.update({"command": imitation_command(config),
                 "imitation": {**meta["imitation"], "select_matches": config.select_matches},
                 "selection": {"round": int(best), "matches_per_opponent": config.select_matches,
                               "first_seed": SELECTION_SEED_BASE + 10_000 * config.seed,
                               "goal_diff": scores,
                               "wall_time_s": round(time.perf_counter() - started, 1)}})
    path = copy_checkpoint(folder / best / "model.zip", run_dir / "model.zip", meta)
    (run_dir / "meta.json").write_text(json.dumps(meta, indent=2))
    plot_rounds(meta["rounds"], run_dir / "learning_curve.png", meta["selection"])
    if progress:
        print(json.dumps({"selection": meta["selection"]}))
    return path


def imitation_command(config: ImitationConfig) -> str:
    """The ``mavsoccer imitate`` command line that runs ``config`` (its flags' part of it)."""
    return (f"mavsoccer imitate --seed {config.seed} --demo-matches {config.demo_matches} "
            f"--dagger-rounds {config.dagger_rounds} --dagger-matches {config.dagger_matches} "
            f"--epochs {config.epochs} --net-arch {' '.join(map(str, config.net_arch))}"
            + (f" --features {config.features}" if config.features != "none" else "")
            + (f" --off-label {config.off_label:g}" if config.off_label != 0.0 else "")
            + (" --balance-switches" if config.balance_switches else "")
            + (f" --lr-schedule {config.lr_schedule}" if config.lr_schedule != "constant"
               else "")
            + (f" --select-matches {config.select_matches}" if config.select_matches else "")
            + (f" --opponents {' '.join(config.opponents)}"
               if tuple(config.opponents) != ImitationConfig.opponents else ""))
