"""The `dbn` command line: run and inspect scenarios headless, print the schema.

Subcommands: `run`, `sweep`, `tune`, `spread`, `scenarios`, `schema`, `validate`, `network`
and `serve` (added by app.web.serve). Each subcommand is a `_cmd_*` function taking the
parsed arguments and returning the exit status: 0, 1 for a bad input file (the message
names the file and the JSON path), 2 for a usage error.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from collections.abc import Sequence
from typing import Any

from pydantic import ValidationError

from app import __version__
from app.engine.vocabulary import Strategy
from app.scenarios.loader import ScenarioError, builtin_names, load_scenario
from app.scenarios.schema import ScenarioSpec, json_schema

EXIT_BAD_INPUT = 1
"""Exit status for a scenario file that cannot be used (missing, not JSON, off-schema)."""
EXIT_USAGE = 2
"""Exit status for a command line that cannot be used (argparse's own, a bad --set)."""


def _add_scenario_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", help="built-in scenario name or path to a scenario JSON file")
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario field by dotted path, e.g. params.theta=10 (repeatable)",
    )
    parser.add_argument("--seed", type=int, default=None, help="seed (default: the scenario's)")
    parser.add_argument(
        "--strategy", choices=[s.value for s in Strategy], default=None, help="spreading strategy"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON document")


def _add_agent_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--agent",
        choices=["network", "planner"],
        default="network",
        help="grid scenarios: the behaviour network (default) or the same-knowledge "
        "planner agent (app/agent/planner_agent.py)",
    )


def _add_executor_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--executor",
        default=None,
        metavar="NAME",
        help="where the runs execute: serial, processes[:N], dask://HOST:PORT (a running Dask "
        "cluster) or dask+local[:N] (extra dask); same results as serial",
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="dbn", description="Dynamic behaviour network service and experiments."
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run a scenario until its goals are achieved")
    _add_scenario_arguments(run)
    run.add_argument("--ticks", type=int, default=None, help="tick limit (default: scenario's)")
    run.add_argument(
        "--plot",
        default=None,
        metavar="FILE.png",
        help="also draw energies over time above the selected behaviours (figures 4-20, 5-3)",
    )
    _add_agent_argument(run)
    run.set_defaults(func=_cmd_run)

    sweep = sub.add_parser(
        "sweep", help="run a grid scenario over many seeds (random object placements)"
    )
    _add_scenario_arguments(sweep)
    sweep.add_argument("--seeds", type=int, default=50, help="number of seeds (default 50)")
    sweep.add_argument("--ticks", type=int, default=None, help="tick limit per run")
    sweep.add_argument(
        "--workers", type=int, default=1, help="runs in parallel processes (same results)"
    )
    _add_executor_argument(sweep)
    sweep.add_argument(
        "--quiet", action="store_true", help="no progress bar and no warnings from the runs"
    )
    sweep.add_argument(
        "--no-optimum",
        dest="optimum",
        action="store_false",
        help="skip the omniscient planner (no optimal ticks, no ratios)",
    )
    _add_agent_argument(sweep)
    sweep.set_defaults(func=_cmd_sweep)

    tune = sub.add_parser(
        "tune", help="tune parameters and options with Optuna over seeded sweeps (extra tune)"
    )
    tune.add_argument("scenario", help="built-in scenario name or path to a scenario JSON file")
    tune.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="fix a scenario field by dotted path for every trial (repeatable)",
    )
    tune.add_argument("--trials", type=int, default=20, help="trials to run here (default 20)")
    tune.add_argument(
        "--seeds", type=int, default=10, help="seeds 0..K-1 per trial, as dbn sweep (default 10)"
    )
    tune.add_argument("--ticks", type=int, default=None, help="tick limit per run")
    tune.add_argument(
        "--space",
        action="append",
        default=[],
        metavar="KEY=SPEC",
        help="a tuned field: a:b (float), a:b:log, a..b (int), x|y|z (JSON choices); "
        "given entries replace the default space (phi, gamma, delta, theta, pi and options)",
    )
    tune.add_argument(
        "--sampler", choices=["tpe", "random", "grid", "cmaes"], default="tpe", help="default tpe"
    )
    tune.add_argument("--seed", type=int, default=0, help="the sampler's seed (default 0)")
    tune.add_argument(
        "--storage",
        default=None,
        metavar="URL",
        help="RDB storage shared by processes and machines, e.g. sqlite:///study.db "
        "(default: in memory)",
    )
    tune.add_argument("--study", default=None, metavar="NAME", help="default tune-SCENARIO")
    tune.add_argument(
        "--workers", type=int, default=1, help="each trial's runs in parallel processes"
    )
    _add_executor_argument(tune)
    tune.add_argument(
        "--strategy", choices=[s.value for s in Strategy], default=None, help="spreading strategy"
    )
    tune.add_argument(
        "--plot", default=None, metavar="FILE.png", help="also draw the optimisation history"
    )
    tune.add_argument("--json", action="store_true", help="print one JSON document")
    tune.set_defaults(func=_cmd_tune)

    spread = sub.add_parser("spread", help="energies after N iterations, executing nothing")
    _add_scenario_arguments(spread)
    spread.add_argument(
        "--iterations", default="1", help="comma-separated iteration counts, e.g. 1,10,100,1000"
    )
    spread.add_argument(
        "--order",
        default=None,
        help="fixed firing order of the nodes (sequential strategy), e.g. G1,G2,B1,B2",
    )
    spread.set_defaults(func=_cmd_spread)

    scenarios = sub.add_parser("scenarios", help="list the built-in scenarios")
    scenarios.add_argument("--json", action="store_true")
    scenarios.set_defaults(func=_cmd_scenarios)

    network = sub.add_parser(
        "network", help="print a scenario's behaviour network (GraphML, node-link JSON, DOT)"
    )
    network.add_argument("scenario", help="built-in scenario name or path to a scenario JSON file")
    network.add_argument(
        "--format", choices=["graphml", "json", "dot"], default="json", help="default json"
    )
    network.add_argument("--seed", type=int, default=None, help="seed (default: the scenario's)")
    network.add_argument(
        "--ticks",
        type=int,
        default=0,
        help="grid: the network after N ticks; closed world: energies after N spreading "
        "iterations (default 0)",
    )
    network.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario field by dotted path (repeatable)",
    )
    network.set_defaults(func=_cmd_network)

    schema = sub.add_parser("schema", help="print the JSON Schema of scenario files")
    schema.set_defaults(func=_cmd_schema)

    check = sub.add_parser(
        "validate", help="check scenario files: schema errors (exit 1) and likely mistakes"
    )
    check.add_argument("files", nargs="+", metavar="SCENARIO", help="built-in name or path")
    check.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    check.add_argument("--json", action="store_true", help="print one JSON document")
    check.add_argument(
        "--strict", action="store_true", help="warnings count as errors for the exit status"
    )
    check.set_defaults(func=_cmd_validate)

    from app.web.serve import add_serve_parser

    add_serve_parser(sub)
    return parser


def _load(args: argparse.Namespace, extra: Sequence[str] = ()) -> ScenarioSpec:
    return load_scenario(args.scenario, [*args.overrides, *extra])


def _cmd_run(args: argparse.Namespace) -> int:
    spec = _load(args)
    if spec.world is not None:
        from app.experiments.grid_run import run_grid

        if args.strategy:
            spec = spec.model_copy(update={"strategy": Strategy(args.strategy)})
        seed = spec.seed if args.seed is None else args.seed
        result = run_grid(spec, ticks=args.ticks, seed=seed, agent_kind=args.agent)
    else:
        from app.scenarios.closed_world import run_closed_world

        result = run_closed_world(spec, ticks=args.ticks, seed=args.seed, strategy=args.strategy)
    if args.plot:
        from app.plotting import plot_run

        plot_run(result, args.plot, title=spec.name)
    if args.json:
        _print_json(result)
    else:
        _print_run_table(result)
    return 0


SWEEP_KEYS = (
    "runs",
    "success_rate",
    "ticks_median",
    "ticks_p90",
    "ratio_to_optimal_median",
    "oscillations",
    "per_seed",
    "failed_runs",
    "motivation_order",
    "agent",
)


def _cmd_sweep(args: argparse.Namespace) -> int:
    from app.experiments.executors import open_executor
    from app.experiments.sweep import sweep

    spec = _load(args)
    if spec.world is None:
        raise ValueError(f"sweep needs a grid scenario; {spec.name!r} has no world")
    if args.strategy:
        spec = spec.model_copy(update={"strategy": Strategy(args.strategy)})
    if args.seeds < 1:
        raise ValueError("--seeds must be at least 1")
    if args.workers < 1:
        raise ValueError("--workers must be at least 1")
    first = 0 if args.seed is None else args.seed
    show = not args.quiet and sys.stderr.isatty()
    app_log = logging.getLogger("app")
    level = app_log.level
    if args.quiet:  # the runs' warnings (rejected tags, failed actions) too
        app_log.setLevel(logging.ERROR)
    try:
        with open_executor(args.executor, min(args.workers, args.seeds)) as executor:
            result = sweep(
                spec,
                range(first, first + args.seeds),
                ticks=args.ticks,
                progress=sys.stderr if show else None,
                optimum=args.optimum,
                executor=executor,
                agent_kind=args.agent,
            )
    finally:
        app_log.setLevel(level)
    if args.json:
        _print_json({key: result[key] for key in SWEEP_KEYS})
        return 0

    def number(value: float | None, digits: int = 1) -> str:
        return "-" if value is None else f"{value:.{digits}f}"

    wins = round(result["success_rate"] * result["runs"])
    print(f"{spec.name}: {result['runs']} runs (seeds {first} to {first + args.seeds - 1})")
    print(f"success rate: {100 * result['success_rate']:.1f} % ({wins}/{result['runs']})")
    print(
        f"ticks of successful runs: median {number(result['ticks_median'])}, "
        f"p90 {number(result['ticks_p90'])}"
    )
    print(f"ratio to optimal: median {number(result['ratio_to_optimal_median'], 2)}")
    print(f"oscillations: {result['oscillations']}")
    failed = result["failed_runs"]
    print(f"failed runs: {failed['stuck']} stuck, {failed['progressing']} still progressing")
    return 0


def _cmd_tune(args: argparse.Namespace) -> int:
    try:
        import optuna
    except ImportError:
        raise ValueError("dbn tune needs the tune extra: pip install -e '.[tune]'") from None
    from app.experiments import tuning
    from app.experiments.executors import open_executor
    from app.experiments.sweep import sweep

    for name, value in (("--trials", args.trials), ("--seeds", args.seeds)):
        if value < 1:
            raise ValueError(f"{name} must be at least 1")
    if args.workers < 1:
        raise ValueError("--workers must be at least 1")
    space = tuning.parse_space(args.space) if args.space else tuning.default_space()
    base = _load(args)  # a bad file or --set fails here, before any trial
    if base.world is None:
        raise ValueError(f"tune needs a grid scenario; {base.name!r} has no world")
    first = {k: d.choices[0] if d.kind == "categorical" else d.low for k, d in space.items()}
    _load(args, tuning.best_set(first))  # so does a --space key the scenario cannot take
    tick_limit = base.ticks if args.ticks is None else args.ticks
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = tuning.make_sampler(args.sampler, args.seed, space)
    study = tuning.open_study(args.study or f"tune-{base.name}", args.storage, sampler)
    app_log = logging.getLogger("app")
    level = app_log.level
    app_log.setLevel(logging.ERROR)  # thousands of runs: their warnings would drown the result

    def objective(trial: Any) -> float:
        values = tuning.suggest(trial, space)
        spec = _load(args, tuning.best_set(values))
        if args.strategy:
            spec = spec.model_copy(update={"strategy": Strategy(args.strategy)})
        result = sweep(spec, range(args.seeds), ticks=args.ticks, optimum=False, executor=pool)
        trial.set_user_attr("success_rate", result["success_rate"])
        trial.set_user_attr("ticks_median", result["ticks_median"])
        return tuning.objective_value(result, args.seeds, tick_limit)

    try:
        with open_executor(args.executor, min(args.workers, args.seeds)) as pool:
            study.optimize(objective, n_trials=args.trials)
    finally:
        app_log.setLevel(level)
    document = tuning.summary(study, space, args.storage)
    document["trials_run"] = args.trials
    document["scenario"] = base.name
    document["seeds"] = args.seeds
    document["fixed"] = list(args.overrides)
    if args.plot:
        _plot_study(study, args.plot)
    if args.json:
        _print_json(document)
        return 0
    print(f"{base.name}: {document['trials']} trials in study {document['study']!r}")
    if document["best_set"] is None:
        print("no completed trial")
        return 0
    rate = document["best_success_rate"]
    print(f"best: success rate {100 * rate:.1f} %, ticks median {document['best_ticks_median']}")
    sets = " ".join(f"--set '{item}'" for item in [*args.overrides, *document["best_set"]])
    print(f"reproduce: dbn sweep {args.scenario} --seeds {args.seeds} {sets}")
    return 0


def _plot_study(study: Any, path: str) -> None:
    """Optuna's optimisation history (matplotlib backend, Agg) written to `path`."""
    import warnings

    import matplotlib

    matplotlib.use("Agg")
    import optuna
    from optuna.visualization.matplotlib import plot_optimization_history

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        axes = plot_optimization_history(study)
    axes.set_ylabel("success rate − ticks median / (K·(L+1))")
    figure: Any = axes.figure
    figure.savefig(path, dpi=100, bbox_inches="tight")
    import matplotlib.pyplot as plt

    plt.close(figure)


def _cmd_spread(args: argparse.Namespace) -> int:
    from app.scenarios.closed_world import spread_iterations

    extra = []
    if args.order:
        order = [name.strip() for name in args.order.split(",") if name.strip()]
        extra = [f"options.order={json.dumps(order)}", 'options.firing="fixed"']
    spec = _load(args, extra)
    try:
        counts = [int(x) for x in args.iterations.split(",") if x.strip()]
    except ValueError:
        raise ValueError(f"--iterations expects integers, got {args.iterations!r}") from None
    result = spread_iterations(spec, counts, seed=args.seed, strategy=args.strategy)
    if args.json:
        _print_json(result)
    else:
        _print_spread_table(result["iterations"])
    return 0


def _cmd_scenarios(args: argparse.Namespace) -> int:
    rows = []
    for name in builtin_names():
        spec = load_scenario(name)
        kind = "grid" if spec.world is not None else "closed"
        rows.append(
            {
                "name": name,
                "kind": kind,
                "strategy": spec.strategy.value,
                "description": spec.description,
            }
        )
    if args.json:
        _print_json(rows)
    else:
        width = max((len(r["name"]) for r in rows), default=4)
        for r in rows:
            first_line = r["description"].split(". ")[0][:90]
            print(f"{r['name']:<{width}}  {r['kind']:<6}  {r['strategy']:<13}  {first_line}")
    return 0


def _cmd_network(args: argparse.Namespace) -> int:
    from app.export import export, scenario_network

    spec = _load(args)
    seed = spec.seed if args.seed is None else args.seed
    sys.stdout.write(export(scenario_network(spec, seed=seed, ticks=args.ticks), args.format))
    sys.stdout.write("\n")
    return 0


def _cmd_validate(args: argparse.Namespace) -> int:
    from app.validation import validate

    reports = [validate(ref, args.overrides) for ref in args.files]
    if args.json:
        _print_json({"files": [r.as_dict() for r in reports]})
    else:
        for report in reports:
            print(f"{report.ref}: {'ok' if report.ok else 'invalid'}")
            for line in report.errors:
                print(f"  error: {line}")
            for line in report.warnings:
                print(f"  warning: {line}")
    failed = any(not r.ok or (args.strict and r.warnings) for r in reports)
    return EXIT_BAD_INPUT if failed else 0


def _cmd_schema(_args: argparse.Namespace) -> int:
    _print_json(json_schema())
    return 0


def _print_json(document: Any) -> None:
    json.dump(document, sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")


def _print_run_table(result: dict[str, Any]) -> None:
    ticks = result["ticks"]
    for record in ticks:
        top = sorted(record["energies"].items(), key=lambda kv: -kv[1])[:3]
        energies = ", ".join(f"{k} {v:.2f}" for k, v in top)
        print(f"{record['tick']:>5}  {record['selected'] or '-':<24}  {energies}")
    summary = result["summary"]
    print()
    for key, value in summary.items():
        if key == "sequence":
            continue
        print(f"{key}: {value}")


def _print_spread_table(iterations: dict[str, dict[str, float]]) -> None:
    columns = list(iterations)
    names: list[str] = []
    for energies in iterations.values():
        names.extend(n for n in energies if n not in names)
    width = max((len(n) for n in names), default=9)
    header = f"{'behaviour':<{width}}" + "".join(f"{'after ' + c:>14}" for c in columns)
    print(header)
    for name in names:
        cells = "".join(f"{iterations[c].get(name, 0.0):>14.2f}" for c in columns)
        print(f"{name:<{width}}{cells}")


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        status: int = args.func(args)
    except (ScenarioError, FileNotFoundError) as exc:
        print(f"dbn: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (ValidationError, ValueError) as exc:
        print(f"dbn: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    return status


if __name__ == "__main__":
    raise SystemExit(main())
