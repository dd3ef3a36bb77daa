"""The ``mavsoccer`` command line: evaluate, train, leaderboard, reproduce, demo and list.

Every sub-command is a thin shell over a library function, so that what the CLI does can also be
done from Python.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

__all__ = ["main", "resolve_agent"]


def resolve_agent(name: str, env_id: str | None = None) -> Callable[[Any], Any]:
    """A factory ``env -> agent``: a registered agent, a zoo entry, or a checkpoint path. With
    ``env_id``, a registered agent that does not play that env is refused at once."""
    from mavsoccer.baselines import AGENTS, agents_for_env, make_agent

    if name in AGENTS:
        if env_id is not None and env_id not in AGENTS[name].env_ids:
            raise ValueError(f"agent {name!r} plays {', '.join(AGENTS[name].env_ids)}, not "
                             f"{env_id}; registered agents for it: "
                             f"{', '.join(agents_for_env(env_id))}")
        return lambda env: make_agent(name, env)
    from mavsoccer.agents.zoo import zoo_entries

    zoo = zoo_entries()
    path = zoo[name].checkpoint if name in zoo else Path(name)
    if name in zoo or path.suffix == ".zip" or path.exists():
        from mavsoccer.agents.checkpoints import load_checkpoint
        from mavsoccer.agents.policy_agent import checkpoint_agent

        checkpoint = load_checkpoint(path)  # refuses a non-checkpoint before any episode runs
        return lambda env: checkpoint_agent(env, checkpoint)
    known = ", ".join(sorted(AGENTS) + sorted(zoo))
    raise ValueError(f"unknown agent {name!r}; known agents: {known}, or a checkpoint path")


def agent_entry(name: str) -> Any:
    """A picklable leaderboard ``Entry`` for ``name`` (what worker processes and Ray need)."""
    from mavsoccer.agents.leaderboard import Entry
    from mavsoccer.agents.zoo import zoo_entries
    from mavsoccer.baselines import AGENTS

    if name in AGENTS:
        return Entry(name, "baseline", name)
    resolve_agent(name)  # refuses an unknown name or a non-checkpoint with a clear error
    zoo = zoo_entries()
    return Entry(name, "checkpoint", str(zoo[name].checkpoint if name in zoo else Path(name)))


def _add_executor_flags(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--workers", type=int, help="local processes (default: all cores)")
    parser.add_argument("--ray", nargs="?", const="local", metavar="ADDRESS",
                        help="run on Ray: 'auto' or an address joins a cluster; no value starts "
                        "a local Ray")


def _executor(args: argparse.Namespace) -> Any:
    from mavsoccer.agents.executor import make_executor

    return make_executor(args.workers, args.ray)


def _parse_env_kwargs(text: str | None) -> dict[str, Any]:
    if not text:
        return {}
    try:
        value = json.loads(text)
    except json.JSONDecodeError as err:
        raise ValueError(f"--env-kwargs must be a JSON object: {err}") from err
    if not isinstance(value, dict):
        raise ValueError(f"--env-kwargs must be a JSON object, got {type(value).__name__}")
    return value


def _format_value(value: float) -> str:
    if not math.isfinite(value):
        return "nan"
    return f"{value:.4g}"


def format_summary_table(result: dict[str, Any]) -> str:
    """A Markdown table of the per-episode values and their mean."""
    episodes = result["episodes"]
    keys = [k for k in episodes[0] if k != "seed"] if episodes else []
    lines = [
        f"{result['agent']} on {result['env_id']} — {len(episodes)} episodes",
        "",
        "| seed | " + " | ".join(keys) + " |",
        "|---" * (len(keys) + 1) + "|",
    ]
    for ep in episodes:
        cells = [_format_value(float(ep[k])) for k in keys]
        lines.append(f"| {ep['seed']} | " + " | ".join(cells) + " |")
    summary = result["summary"]
    lines.append("| **mean** | " + " | ".join(_format_value(summary[k]) for k in keys) + " |")
    return "\n".join(lines)


def _cmd_evaluate(args: argparse.Namespace) -> int:
    from mavsoccer.agents import inputs
    from mavsoccer.agents.dispatch import evaluate_parallel
    from mavsoccer.agents.evaluate import resolve_env_id

    # Every input is checked before the first episode: a typo costs nothing.
    env_id = resolve_env_id(args.env_id)
    inputs.check_count(args.episodes, "--episodes")
    inputs.check_seed(args.seed, "--seed", span=args.episodes)
    if args.json:
        inputs.check_output_file(args.json, "--json")
    env_kwargs = _parse_env_kwargs(args.env_kwargs)
    resolve_agent(args.agent, env_id)  # refuses an unknown agent or one that cannot play env_id
    inputs.check_env_kwargs(env_id, env_kwargs)
    inputs.check_count(args.workers, "--workers")
    entry = agent_entry(args.agent)
    with _executor(args) as executor:
        result = evaluate_parallel(env_id, entry, args.episodes, args.seed, env_kwargs,
                                   executor, progress=not args.no_progress)
    print(format_summary_table(result))
    if args.json:
        path = Path(args.json)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(result, indent=2, allow_nan=True))
        print(f"\nwrote {path}")
    return 0


def _cmd_train(args: argparse.Namespace) -> int:
    from mavsoccer.agents import inputs
    from mavsoccer.agents.train import resolve_run, train

    inputs.check_seed(args.seed, "--seed")
    inputs.check_count(args.timesteps, "--timesteps")
    inputs.check_count(args.checkpoint_every, "--checkpoint-every")
    inputs.check_count(args.stop_after, "--stop-after")
    # Refuses a bad config, an unknown hybrid, or a run folder that cannot be resumed.
    config, *_ = resolve_run(args.env_id, args.algo, args.config, args.timesteps, args.seed,
                             args.runs_dir, args.protocol, args.resume, args.hybrid)
    n_games = None
    if config.selfplay:
        from mavsoccer.agents.selfplay import SelfPlayConfig

        n_games = SelfPlayConfig.from_dict(config.selfplay).n_games
    env_actors = inputs.check_env_actors(args.env_actors, args.ray, args.seeds is not None,
                                         n_games)
    inputs.check_output_dir(args.resume or args.runs_dir,
                            "--resume" if args.resume else "--runs-dir")
    if args.seeds is not None:
        from mavsoccer.agents.tune import parse_seeds, train_seeds

        seeds = parse_seeds(args.seeds)
        out = train_seeds(args.env_id, args.algo, seeds, runs_dir=args.runs_dir,
                          timesteps=args.timesteps, config_path=args.config,
                          ray_address=args.ray, protocol_path=args.protocol)
        for seed, run_dir in out["runs"].items():
            print(f"seed {seed}: {run_dir}")
        for seed, error in out["errors"].items():
            print(f"seed {seed}: FAILED {error}")
        if out["curves"]:
            print(f"learning curves of all seeds: {out['curves']}")
        return 0 if not out["errors"] else 1
    result = train(args.env_id, args.algo, config_path=args.config, timesteps=args.timesteps,
                   seed=args.seed, runs_dir=args.runs_dir, progress=not args.no_progress,
                   protocol_path=args.protocol, resume=args.resume, hybrid=args.hybrid,
                   checkpoint_every=args.checkpoint_every, stop_after=args.stop_after,
                   env_actors=env_actors, ray_address=args.ray)
    print(f"trained {result.timesteps} steps in {result.wall_time_s:.0f} s -> {result.checkpoint}")
    return 0


def _cmd_imitate(args: argparse.Namespace) -> int:
    from mavsoccer.agents import inputs
    from mavsoccer.agents.imitation import ImitationConfig, train_imitation

    if args.reselect:
        from mavsoccer.agents.imitation import select_round

        inputs.check_count(args.select_matches, "--select-matches")
        path = select_round(Path(args.reselect), args.select_matches,
                            progress=not args.no_progress)
        print(f"imitation: {path} is now the best round on validation")
        return 0
    inputs.check_seed(args.seed, "--seed")
    for name in ("demo_matches", "dagger_matches", "epochs"):
        inputs.check_count(getattr(args, name), "--" + name.replace("_", "-"))
    inputs.check_count(args.dagger_rounds, "--dagger-rounds", minimum=0)
    inputs.check_count(args.select_matches, "--select-matches", minimum=0)
    for width in args.net_arch:
        inputs.check_count(width, "--net-arch")
    out = Path(args.out or f"runs/OmniSoccer5v5-v0/imitation/{args.seed}")
    inputs.check_output_dir(out, "--out")
    config = ImitationConfig(demo_matches=args.demo_matches, dagger_rounds=args.dagger_rounds,
                             dagger_matches=args.dagger_matches, epochs=args.epochs,
                             net_arch=tuple(args.net_arch), features=args.features,
                             off_label=args.off_label,
                             balance_switches=args.balance_switches,
                             lr_schedule=args.lr_schedule, select_matches=args.select_matches,
                             opponents=tuple(args.opponents), seed=args.seed)
    path, history = train_imitation(config, out, progress=not args.no_progress)
    print(f"imitation: {history[-1]['rows']} labelled robot frames in "
          f"{history[-1]['wall_time_s']:.0f} s -> {path}")
    return 0


def _cmd_tune(args: argparse.Namespace) -> int:
    from mavsoccer.agents.tune import tune_hyperparams

    out = tune_hyperparams(args.env_id, args.algo, args.trials, timesteps=args.timesteps,
                           config_path=args.config, runs_dir=args.runs_dir,
                           ray_address=args.ray, eval_episodes=args.eval_episodes,
                           seed=args.seed, protocol_path=args.protocol)
    print(f"best of {out['trials']} trials: {out['metric']} score {out['score']:.4g} with "
          f"{out['best_config']} -> {out['path']}")
    return 0


def _checkpoint_entries(paths: Sequence[str]) -> list[Any]:
    """The zoo's entries plus user checkpoints given by path, as leaderboard entries."""
    from mavsoccer.agents.checkpoints import read_checkpoint_meta
    from mavsoccer.agents.leaderboard import Entry
    from mavsoccer.agents.zoo import checkpoint_provenance, zoo_entries

    entries = []
    for z in zoo_entries().values():
        seeds = z.checkpoints()  # several training seeds: one Entry each, one row together
        entries += [Entry(z.name, "checkpoint", str(path), z.env_id, z.env_kwargs,
                          training_seed=seed if len(seeds) > 1 else None,
                          origin=z.provenance.kind, built_on=z.provenance.built_on)
                    for seed, path in seeds]
    for raw in paths:
        meta = read_checkpoint_meta(Path(raw))  # refuses a non-checkpoint with a clear error
        name = f"{meta['algo']}-{meta['env_id'].split('/')[-1]}-seed{meta.get('seed')} (user)"
        made = checkpoint_provenance(meta)
        entries.append(Entry(name, "checkpoint", raw, meta["env_id"],
                             dict(meta.get("env_kwargs") or {}), origin=made.kind,
                             built_on=made.built_on))
    return entries


def _cmd_leaderboard(args: argparse.Namespace) -> int:
    from mavsoccer.agents import inputs
    from mavsoccer.agents.evaluate import resolve_env_id
    from mavsoccer.agents.leaderboard import run_leaderboard

    inputs.check_count(args.episodes, "--episodes")
    inputs.check_count(args.workers, "--workers")
    tasks = [resolve_env_id(t) for t in args.tasks] if args.tasks else None
    entries = _checkpoint_entries(args.agent or [])
    inputs.check_output_dir(args.out, "--out")
    with _executor(args) as executor:
        report = run_leaderboard(Path(args.out), entries, tasks=tasks, episodes=args.episodes,
                                 full=args.full, executor=executor, soccer=not args.no_soccer,
                                 progress=not args.no_progress, fresh=args.fresh,
                                 matches=args.matches)
    print((Path(args.out) / "leaderboard.md").read_text())
    print(f"wrote {args.out}/leaderboard.md, leaderboard.json and PNGs "
          f"in {report['wall_time_s']:.0f} s")
    return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    from mavsoccer.agents.sweep import parse_param, run_sweep

    params = [parse_param(text, args.env_id) for text in args.param]
    entries = _checkpoint_entries(args.agent or [])
    with _executor(args) as executor:
        for param, values in params:
            report = run_sweep(args.env_id, param, values, Path(args.out), entries,
                               agents=args.only, episodes=args.episodes, executor=executor,
                               fresh=args.fresh, progress=not args.no_progress)
            stem = f"sweep_{report['env_id'].split('/')[-1]}_{param.name}"
            print((Path(args.out) / f"{stem}.md").read_text())
            print(f"wrote {args.out}/{stem}.json, .md and .png")
    return 0


def _cmd_coverage(args: argparse.Namespace) -> int:
    from mavsoccer.agents.results_store import ResultsStore
    from mavsoccer.agents.round_robin import coverage_check

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    store = ResultsStore(out / "leaderboard_units.jsonl")  # the leaderboard's matches count
    with _executor(args) as executor:
        report = coverage_check(out, _checkpoint_entries(args.agent or []), matches=args.matches,
                                executor=executor, store=store, progress=not args.no_progress)
    for cell in report["cells"]:
        one, two = cell["first"], cell["second"]
        print(f"{cell['row']} vs {cell['column']}: first {one['estimate']:+.2f} "
              f"[{one['low']:+.2f}, {one['high']:+.2f}], second {two['estimate']:+.2f} "
              + ("inside" if cell["covered"] else "OUTSIDE"))
    print(f"{report['covered']} of {report['pairings']} pairings covered "
          f"({report['matches_per_side']} matches a side; about 83 % expected of honest 95 % "
          f"intervals) -> {out}/coverage.json")
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from mavsoccer.agents.reproduce import REPRODUCTIONS, load_reproduction

    if args.name != "all" and args.name not in REPRODUCTIONS:
        known = ", ".join(["all", *REPRODUCTIONS])
        raise ValueError(f"unknown reproduction {args.name!r}; known: {known}")
    from mavsoccer.agents import inputs

    inputs.check_output_dir(args.out, "--out")
    names = list(REPRODUCTIONS) if args.name == "all" else [args.name]
    out_dir = Path(args.out)
    out_dir.mkdir(parents=True, exist_ok=True)
    sections = []
    for name in names:
        print(f"== reproduce {name}", flush=True)
        reproduction = load_reproduction(name)(out_dir, quick=args.quick)
        section = reproduction.markdown()
        print(section, flush=True)
        sections.append(section)
    report = out_dir / ("REPRODUCE.md" if args.name == "all" else f"{args.name}.md")
    report.write_text("# mavsoccer reproductions\n\n" + "\n".join(sections))
    print(f"wrote {report}")
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    from mavsoccer.agents import inputs
    from mavsoccer.agents.demo import fly_demo

    inputs.check_seed(args.seed, "--seed")
    inputs.check_output_file(args.out, "--out")
    path = fly_demo(Path(args.out), seed=args.seed)
    print(f"wrote {path}")
    return 0


def _cmd_list(args: argparse.Namespace) -> int:
    import mavsoccer.envs
    from mavsoccer.agents.reproduce import REPRODUCTIONS
    from mavsoccer.baselines import AGENTS

    print("environments:")
    for env_id in mavsoccer.envs.ENV_IDS:
        print(f"  {env_id}")
    print(f"  {mavsoccer.envs.PARALLEL_ENV_ID}  (PettingZoo parallel)")
    print("agents:")
    for spec in AGENTS.values():
        print(f"  {spec.name:<20} {spec.description}")
    print("reproductions:")
    for name in REPRODUCTIONS:
        print(f"  {name}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="mavsoccer", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    ev = sub.add_parser("evaluate", help="play seeded episodes with a named agent")
    ev.add_argument("env_id", help="e.g. mavsoccer/MAVWaypoint-v0 (or MAVWaypoint-v0)")
    ev.add_argument("--agent", required=True, help="random, a baseline name, or a checkpoint")
    ev.add_argument("--episodes", type=int, default=10)
    ev.add_argument("--seed", type=int, default=0, help="first seed; episodes use S, S+1, ...")
    ev.add_argument("--json", help="write the per-episode results and summary here")
    ev.add_argument("--env-kwargs", help="JSON object of env keyword arguments")
    ev.add_argument("--no-progress", action="store_true", help="no progress bar")
    _add_executor_flags(ev)
    ev.set_defaults(func=_cmd_evaluate)

    tr = sub.add_parser("train", help="train an SB3 agent from agents/configs/<algo>.yml "
                        "(RL Zoo3 format) through RL Zoo3")
    tr.add_argument("env_id")
    tr.add_argument("--algo", required=True, choices=["ppo", "sac", "td3", "recurrent_ppo"])
    tr.add_argument("--config", help="an RL Zoo3 hyper-parameter file (env id -> entry) to use "
                    "instead of the shipped agents/configs/<algo>.yml")
    tr.add_argument("--protocol", help="our keys (eval_freq, eval_episodes, selfplay) instead of "
                    "agents/configs/protocol.yml")
    tr.add_argument("--timesteps", type=int, help="override the config's n_timesteps")
    tr.add_argument("--seed", type=int, default=0)
    tr.add_argument("--runs-dir", default="runs", help="runs/<env>/<algo>/<seed>/ under here")
    tr.add_argument("--hybrid", help="train a hybrid: a residual on a baseline (agents/hybrids.py "
                    "HYBRIDS, e.g. residual_guidance) or the 5v5 skill_team (a policy choosing "
                    "each robot's scripted skill at 5 Hz, agents/skill_team.py); its run is "
                    "runs/<env>/<algo>-<hybrid>/<seed>/")
    tr.add_argument("--resume", metavar="RUN_DIR", help="continue that run from its last "
                    "checkpoint (weights, optimizer, normaliser, timesteps, self-play pool), "
                    "with its recorded config and seed")
    tr.add_argument("--checkpoint-every", type=int, default=50_000, metavar="STEPS",
                    help="write RUN_DIR/resume/ every STEPS timesteps (default 50000)")
    tr.add_argument("--stop-after", type=int, metavar="STEPS", help="end this stage after "
                    "STEPS timesteps, checkpointed; continue it with --resume")
    tr.add_argument("--no-progress", action="store_true")
    tr.add_argument("--seeds", help="several seeds as Ray Tune trials, e.g. 0-4 or 0,2,5")
    tr.add_argument("--ray", nargs="?", const="local", metavar="ADDRESS",
                    help="'auto' or a cluster address; no value starts a local Ray. With "
                    "--seeds: where the seeds' trials run; without: the 5v5 self-play's games "
                    "run in Ray actors (same results as local games)")
    tr.add_argument("--env-actors", type=int, metavar="K", help="with --ray, self-play: the "
                    "games in K actors (default: one per game; at most selfplay n_games)")
    tr.set_defaults(func=_cmd_train)

    defaults = _imitation_defaults()
    im = sub.add_parser("imitate", help="a 5v5 team policy learnt from scripted_team: behaviour "
                        "cloning, then DAgger rounds (agents/imitation.py); an SB3 PPO checkpoint "
                        "the leaderboard plays")
    im.add_argument("--seed", type=int, default=0)
    im.add_argument("--out", help="the run folder: model.zip, meta.json, learning_curve.png "
                    "(default runs/OmniSoccer5v5-v0/imitation/<seed>)")
    im.add_argument("--demo-matches", type=int, default=defaults.demo_matches)
    im.add_argument("--dagger-rounds", type=int, default=defaults.dagger_rounds)
    im.add_argument("--dagger-matches", type=int, default=defaults.dagger_matches)
    im.add_argument("--epochs", type=int, default=defaults.epochs)
    im.add_argument("--net-arch", type=int, nargs="+", metavar="WIDTH",
                    default=list(defaults.net_arch), help="the policy's hidden layer widths "
                    f"(default {' '.join(map(str, defaults.net_arch))})")
    im.add_argument("--features", choices=_feature_sets(), default=defaults.features,
                    help="what the policy sees beside each robot's observation: none, or "
                    "egocentric (agents/team_features.py), or egocentric_own (the same without the "
                    "raw team-mate and opponent rows)")
    im.add_argument("--off-label", type=float, default=defaults.off_label,
                    help="the label for no kick and dribbler off, in [-1, 0] (default "
                    f"{defaults.off_label:g}: the teacher's own)")
    im.add_argument("--balance-switches", action="store_true",
                    help="weigh the kick's and dribbler's on and off frames equally in the fit")
    im.add_argument("--lr-schedule", choices=("constant", "cosine"),
                    default=defaults.lr_schedule,
                    help="the fit's step size over its epochs: constant, or cosine (decays to 0 "
                    "by each fit's end)")
    im.add_argument("--select-matches", type=int, default=defaults.select_matches,
                    metavar="N", help="play every round's student N validation matches against "
                    "each opponent and keep the best (DAgger's selection; default 0: the last "
                    "round's)")
    im.add_argument("--reselect", metavar="RUN_DIR", help="train nothing: choose among a "
                    "finished run's rounds again, with --select-matches N")
    im.add_argument("--opponents", nargs="+", choices=("idle", "random", "scripted_team"),
                    default=list(defaults.opponents), metavar="NAME",
                    help="the teams the matches are played against, spread evenly (default "
                    f"{' '.join(defaults.opponents)})")
    im.add_argument("--no-progress", action="store_true")
    im.set_defaults(func=_cmd_imitate)

    tu = sub.add_parser("tune", help="search hyper-parameters with Ray Tune and Optuna, "
                        "scored on validation seeds; writes <algo>.<Env>.tuned.yml beside "
                        "the zoo file")
    tu.add_argument("env_id")
    tu.add_argument("--algo", required=True, choices=["ppo", "sac", "td3", "recurrent_ppo"])
    tu.add_argument("--trials", type=int, required=True)
    tu.add_argument("--timesteps", type=int, help="per trial (default: the config's)")
    tu.add_argument("--config", help="the RL Zoo3 file to start from (default: the shipped "
                    "agents/configs/<algo>.yml)")
    tu.add_argument("--protocol", help="our validation keys instead of "
                    "agents/configs/protocol.yml")
    tu.add_argument("--eval-episodes", type=int, default=5)
    tu.add_argument("--seed", type=int, default=0, help="training seed and sampler seed")
    tu.add_argument("--runs-dir", default="runs")
    tu.add_argument("--ray", metavar="ADDRESS", help="'auto' or a cluster address")
    tu.set_defaults(func=_cmd_tune)

    lb = sub.add_parser("leaderboard", help="every entry on every task, held-out seeds")
    lb.add_argument("--out", default="results")
    lb.add_argument("--episodes", type=int, help="episodes per entry and task (matches per "
                    "pairing and side for 5v5); default: the quick budget")
    lb.add_argument("--full", action="store_true", help="the full budget (50-100 episodes)")
    lb.add_argument("--agent", action="append", help="also rank this checkpoint (repeatable)")
    lb.add_argument("--tasks", nargs="+", help="only these env ids (5v5 is --no-soccer)")
    lb.add_argument("--no-soccer", action="store_true", help="skip the 5v5 round robin")
    lb.add_argument("--matches", type=int, help="5v5 matches per pairing and side")
    lb.add_argument("--fresh", action="store_true",
                    help="discard the results store (OUT/leaderboard_units.jsonl); by default a "
                    "rerun resumes from it")
    lb.add_argument("--no-progress", action="store_true")
    _add_executor_flags(lb)
    lb.set_defaults(func=_cmd_leaderboard)

    sw = sub.add_parser("sweep", help="every entry of a task across the values of an env "
                        "parameter: metric-vs-parameter PNGs with intervals")
    sw.add_argument("env_id")
    sw.add_argument("--param", action="append", required=True,
                    help="name=v1,v2,... e.g. latency_frames=0,2,4,7,9 (repeatable); soccer: "
                    "latency_frames, variation_scale, mu_std, vision_noise; MAV: wind, "
                    "sensor_noise, estimator")
    sw.add_argument("--episodes", type=int, help="per entry and value (default: the task's)")
    sw.add_argument("--only", nargs="+", help="only these entries")
    sw.add_argument("--agent", action="append", help="also sweep this checkpoint (repeatable)")
    sw.add_argument("--out", default="results/sweep")
    sw.add_argument("--fresh", action="store_true", help="discard OUT/sweep_units.jsonl")
    sw.add_argument("--no-progress", action="store_true")
    _add_executor_flags(sw)
    sw.set_defaults(func=_cmd_sweep)

    cv = sub.add_parser("coverage", help="rerun the 5v5 round robin on other match seeds: how "
                        "often the first run's intervals cover the second's estimates")
    cv.add_argument("--out", default="results")
    cv.add_argument("--matches", type=int, help="per pairing and side (default: the "
                    "leaderboard's)")
    cv.add_argument("--agent", action="append", help="also play this team checkpoint")
    cv.add_argument("--no-progress", action="store_true")
    _add_executor_flags(cv)
    cv.set_defaults(func=_cmd_coverage)

    rp = sub.add_parser("reproduce", help="redraw the chapters' figures (PNG) and tables")
    rp.add_argument("name", nargs="?", default="all", help="a reproduction name, or all")
    rp.add_argument("--out", default="results/reproduce")
    rp.add_argument("--quick", action="store_true", help="small budgets (smoke test)")
    rp.set_defaults(func=_cmd_reproduce)

    dm = sub.add_parser("demo", help="fly the guidance baseline on a seeded mission, write a PNG")
    dm.add_argument("--out", default="results/demo_flight.png")
    dm.add_argument("--seed", type=int, default=0)
    dm.set_defaults(func=_cmd_demo)

    ls = sub.add_parser("list", help="list envs, agents and reproductions")
    ls.set_defaults(func=_cmd_list)
    return parser


def _feature_sets() -> tuple[str, ...]:
    from mavsoccer.agents.team_features import FEATURE_SETS

    return FEATURE_SETS


def _imitation_defaults() -> Any:
    from mavsoccer.agents.imitation import ImitationConfig

    return ImitationConfig()


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except ValueError as err:
        # One line: a multi-line message is joined, so that scripts can grep the error.
        text = "; ".join(line.strip() for line in str(err).splitlines() if line.strip())
        print(f"mavsoccer {args.command}: error: {text}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
