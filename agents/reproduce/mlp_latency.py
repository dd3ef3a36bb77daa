"""Pruter et al. 2007, Sect. 3.3, Figs. 13, 15 and 16: predicting through the latency.

The chapter trained a feed-forward network (9 inputs: the poses of the two previous frames and
the target, relative to the current pose; logistic hidden units; 3 outputs) on 800 patterns and
tested it on 400: 3 hidden units suffice (Fig. 15, 2..25 units) and the prediction degrades
sharply beyond 11 steps (Fig. 16, 1..15 steps); with the 7-step prediction a robot stops at its
target instead of oscillating around it (Fig. 13, the stopping problem).

Here, in ``OmniGoTo-v0`` ("paper" latency, 7 frames): patterns from camera data only
(``baselines.mlp_training.collect_goto_log``; the label is the camera pose ``h`` frames after the
capture), 800 training patterns from one set of episodes and 400 test patterns from other
episodes. Errors are mean position errors on the test patterns against the camera label (so
they include the camera's 3 mm noise, about 0.4 cm). Beside the network: no compensation (the
camera pose), constant-velocity extrapolation (the camera velocity over the same three poses),
wheel-odometry dead reckoning (Sect. 4.1, plus the commands in flight), and the network that
also sees the last 7 commands sent. Then the GoTo agents on the same held-out seeds:
``naive_goto``, ``odometry_goto``, ``mlp_goto`` (and the variants), overshoot and settle time.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from mavsoccer.agents.reproduce import Reproduction, Row
from mavsoccer.envs import OMNI_GOTO

__all__ = ["HIDDEN_UNITS", "PREDICTION_STEPS", "run"]

HIDDEN_UNITS = (1, 2, 3, 4, 5, 6, 8, 10, 12, 15, 18, 21, 25)  # Fig. 15's axis runs 2..25
PREDICTION_STEPS = tuple(range(1, 16))  # Fig. 16: 1..15
TRAIN_SEED, TEST_SEED = 3_600_000, 3_700_000  # pattern episodes, outside the protocol's ranges
GOTO_SEED_BASE = 1_000_000  # the protocol's held-out range (evaluate.HELD_OUT_SEED_BASE)


def _errors_cm(predicted: np.ndarray, label: np.ndarray) -> float:
    return 100.0 * float(np.mean(np.hypot(predicted[:, 0] - label[:, 0],
                                          predicted[:, 1] - label[:, 1])))


def _fit(x_train, y_train, n_hidden: int, iterations: int, seed: int):
    from mavsoccer.baselines.mlp_predictor import MLPPredictor

    model = MLPPredictor(n_inputs=x_train.shape[1], n_hidden=n_hidden, max_iterations=iterations)
    return model.fit(x_train, y_train, np.random.default_rng(seed))


def _subset(x, y, idx, n, seed):
    order = np.random.default_rng(seed).permutation(x.shape[0])[:n]
    return x[order], y[order], idx[order]


def _goto_episode(env: Any, agent: Any, seed: int) -> tuple[dict[str, float], np.ndarray]:
    """One GoTo episode (``baselines.rollout``): the metrics and the true distance along the
    start-target line after every step (analysis only; the agent reads no truth)."""
    from mavsoccer.baselines.rollout import play_episode

    line: list[np.ndarray] = []  # target, unit vector from the start to it
    along: list[float] = []

    def record(info: dict[str, Any]) -> None:
        target, unit = line
        along.append(float((np.array(info["truth"]["pose"][:2]) - target) @ unit))

    def on_step(t: int, observation: Any, info: dict[str, Any]) -> None:
        if t == 0:
            target = np.array(info["target"]["position"], dtype=float)
            start = np.array(info["truth"]["pose"][:2], dtype=float)
            line.extend([target, (target - start) / max(float(np.hypot(*(target - start))),
                                                         1e-9)])
        else:
            record(info)

    episode = play_episode(env, agent, seed, on_step=on_step)
    record(episode.final_info)
    return episode.metrics, np.array(along)


def run(out_dir: Path, quick: bool = False) -> Reproduction:
    import gymnasium as gym
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    import mavsoccer.envs  # noqa: F401
    from mavsoccer.baselines.latency import PredictorGoToAgent
    from mavsoccer.baselines.mlp_predictor import decode_prediction
    from mavsoccer.baselines.mlp_training import collect_goto_log, predict_on_log
    from mavsoccer.baselines.naive import GoToGains, NaiveGoToAgent
    from mavsoccer.baselines.prediction import default_horizon, make_pose_predictor

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    iterations = 500 if quick else 10_000
    hidden_units = (1, 3, 8) if quick else HIDDEN_UNITS
    steps = (1, 4, 7, 11, 15) if quick else PREDICTION_STEPS
    goto_episodes = 4 if quick else 20
    n_train, n_test = (300, 150) if quick else (800, 400)

    env = gym.make(OMNI_GOTO)
    try:
        u = env.unwrapped
        horizon = default_horizon(u)
        start = time.perf_counter()
        train_log = collect_goto_log(u, 8 if quick else 24, seed=TRAIN_SEED)
        test_log = collect_goto_log(u, 4 if quick else 12, seed=TEST_SEED)
        collect_s = time.perf_counter() - start

        def patterns(step: int, with_commands: bool = False):
            x, y, _ = train_log.patterns(step, with_commands)
            xt, yt, it = test_log.patterns(step, with_commands)
            x, y, _ = _subset(x, y, np.arange(len(x)), n_train, 1)
            xt, yt, it = _subset(xt, yt, it, n_test, 2)
            return x, y, xt, yt, it

        def baseline_errors(step: int, test_idx: np.ndarray, label_rel: np.ndarray):
            current = test_log.poses[test_idx]
            label = decode_prediction(label_rel, current)
            out = {}
            for kind in ("none", "constant_velocity", "odometry"):
                predictor = make_pose_predictor(kind, u, horizon=step)
                out[kind] = _errors_cm(predict_on_log(predictor, test_log, test_idx), label)
            return out

        def mlp_error(model, xt, yt, test_idx):
            current = test_log.poses[test_idx]
            return _errors_cm(decode_prediction(model.predict(xt), current),
                              decode_prediction(yt, current))

        # Fig. 15: error against hidden units, 7-step prediction.
        x, y, xt, yt, it = patterns(horizon)
        n_patterns = (len(x), len(xt))
        fig15 = [mlp_error(_fit(x, y, h, iterations, 10 + h), xt, yt, it) for h in hidden_units]
        base7 = baseline_errors(horizon, it, yt)
        model3 = _fit(x, y, 3, iterations, 13)
        xc, yc, xct, yct, itc = patterns(horizon, with_commands=True)
        model_commands = _fit(xc, yc, 3, iterations, 23)
        commands_error = mlp_error(model_commands, xct, yct, itc)
        start = time.perf_counter()
        _fit(x, y, 3, iterations, 99)
        train_s = time.perf_counter() - start

        # Fig. 16: error against prediction steps, 3 hidden units.
        fig16 = {"mlp": [], "none": [], "constant_velocity": [], "odometry": []}
        for step in steps:
            xs, ys, xst, yst, ist = patterns(step)
            fig16["mlp"].append(mlp_error(_fit(xs, ys, 3, iterations, 30 + step), xst, yst, ist))
            for kind, value in baseline_errors(step, ist, yst).items():
                fig16[kind].append(value)

        # GoTo: the same controller on each pose, the same held-out seeds.
        seeds = [GOTO_SEED_BASE + i for i in range(goto_episodes)]
        agents = {
            "naive_goto": NaiveGoToAgent(env),
            "odometry_goto": PredictorGoToAgent(env, make_pose_predictor("odometry", u)),
            "mlp_goto": PredictorGoToAgent(env, make_pose_predictor("mlp", u, model=model3)),
        }
        if not quick:
            agents["mlp_commands_goto"] = PredictorGoToAgent(
                env, make_pose_predictor("mlp_commands", u, model=model_commands))
            agents["constant_velocity_goto"] = PredictorGoToAgent(
                env, make_pose_predictor("constant_velocity", u))
        goto, traces = {}, {}
        for name, agent in agents.items():
            results = [_goto_episode(env, agent, s) for s in seeds]
            goto[name] = {key: np.array([m[key] for m, _ in results])
                          for key in ("overshoot_m", "settle_time_s", "settled")}
            traces[name] = results[0][1]
        sweep = {}
        if not quick:
            for gain in (1.5, 2.0):
                gains = GoToGains(position_gain=gain, heading_gain=gain)
                naive = NaiveGoToAgent(env, gains)
                results = [_goto_episode(env, naive, s)[0] for s in seeds]
                sweep[gain] = {key: np.array([m[key] for m in results])
                               for key in ("overshoot_m", "settle_time_s")}
    finally:
        env.close()

    tag = " (quick)" if quick else ""
    colours = {"none": "#c04030", "constant_velocity": "#d08020", "odometry": "#40a040",
               "mlp": "#3060d0"}
    fig, ax = plt.subplots(figsize=(6, 3.8))
    ax.plot(hidden_units, fig15, "o-", color=colours["mlp"], label="network, 9 inputs")
    for kind in ("none", "constant_velocity", "odometry"):
        ax.axhline(base7[kind], color=colours[kind], ls="--", label=kind.replace("_", " "))
    ax.axhline(commands_error, color="#7030a0", ls=":", label="network + 7 commands (3 hidden)")
    ax.set_xlabel("hidden units")
    ax.set_ylabel(f"mean position error, {horizon}-step (cm)")
    ax.set_title(f"Prediction error against hidden units (cf. Fig. 15){tag}")
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig15_path = out_dir / "mlp_latency_hidden_units.png"
    fig.savefig(fig15_path, dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 3.8))
    for kind, values in fig16.items():
        ax.plot(steps, values, "o-" if kind == "mlp" else "s--", color=colours[kind],
                label="network (3 hidden)" if kind == "mlp" else kind.replace("_", " "))
    ax.axvline(horizon, color="gray", lw=0.6)
    ax.set_xlabel("prediction steps (frames after the capture)")
    ax.set_ylabel("mean position error (cm)")
    ax.set_title(f"Prediction error against steps (cf. Fig. 16){tag}")
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig16_path = out_dir / "mlp_latency_steps.png"
    fig.savefig(fig16_path, dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 3.8))
    for name, trace in traces.items():
        ax.plot(np.arange(len(trace)) / 30.0, 100.0 * trace, label=name)
    ax.axhline(0.0, color="black", lw=0.6)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("position past the target, along the start line (cm)")
    ax.set_title(f"Stopping at the target (cf. Fig. 13), seed {seeds[0]}{tag}")
    ax.legend(fontsize=7)
    fig.tight_layout()
    stop_path = out_dir / "mlp_latency_stopping.png"
    fig.savefig(stop_path, dpi=120)
    plt.close(fig)

    best = hidden_units[int(np.argmin(fig15))]
    at3 = fig15[hidden_units.index(3)]
    rows = [
        Row(f"{horizon}-step error, network 3 hidden units", f"{at3:.2f} cm",
            "3 hidden units suffice (Fig. 15)",
            f"{n_patterns[0]} training / {n_patterns[1]} test patterns, other episodes"),
        Row("hidden units with the lowest test error", f"{best} ({min(fig15):.2f} cm)",
            "no gain above 3", ", ".join(f"{h}: {e:.2f}" for h, e in
                                         zip(hidden_units, fig15, strict=True))),
        Row(f"{horizon}-step error, no compensation / constant velocity / odometry",
            f"{base7['none']:.2f} / {base7['constant_velocity']:.2f} / "
            f"{base7['odometry']:.2f} cm", "", "same test patterns"),
        Row(f"{horizon}-step error, network with the last 7 commands", f"{commands_error:.2f} cm",
            "", "ours, not in the chapter"),
        Row("error against steps, network (3 hidden)",
            ", ".join(f"{s}: {e:.1f}" for s, e in zip(steps, fig16["mlp"], strict=True)),
            "degrades sharply beyond 11 steps (Fig. 16)", "cm"),
        Row("error against steps, no compensation",
            ", ".join(f"{s}: {e:.1f}" for s, e in zip(steps, fig16["none"], strict=True)),
            "", "cm"),
        Row("error against steps, odometry",
            ", ".join(f"{s}: {e:.1f}" for s, e in zip(steps, fig16["odometry"], strict=True)),
            "", "cm"),
    ]
    for name, res in goto.items():
        oscillating = int(np.sum(res["overshoot_m"] > 0.05))
        rows.append(Row(f"GoTo {name}: overshoot / settle time",
                        f"{100 * res['overshoot_m'].mean():.1f} cm / "
                        f"{res['settle_time_s'].mean():.2f} s",
                        "stops without oscillating" if name == "mlp_goto" else
                        ("oscillates (Fig. 13)" if name == "naive_goto" else ""),
                        f"{len(seeds)} held-out seeds; overshoot > 5 cm in {oscillating}; "
                        f"settled {int(res['settled'].sum())}"))
    for gain, res in sweep.items():
        rows.append(Row(f"GoTo naive_goto at position gain {gain} /s",
                        f"{100 * res['overshoot_m'].mean():.1f} cm / "
                        f"{res['settle_time_s'].mean():.2f} s", "",
                        "the same naive controller with a lower gain (position and heading)"))
    rows += [
        Row("cost", f"patterns {collect_s:.1f} s, one 9-3-3 training {train_s:.1f} s "
            f"({iterations} iterations)", "", "shared CPU, noisy timing"),
    ]
    return Reproduction(
        name="mlp-latency",
        title="MLP latency predictor and odometry (Pruter et al. Figs. 13, 15, 16)",
        figures=[fig15_path, fig16_path, stop_path],
        rows=rows,
    )
