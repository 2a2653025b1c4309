"""Parameter tuning with Optuna (`dbn tune`, the thesis' proposal of §6.5.3).

A trial draws a value for each dimension of the search space, applies them to the scenario
as `--set` overrides and sweeps the seeds 0 … K−1 (the seeds of `dbn sweep --seeds K`).

**Objective** (maximised): success rate first, then the median ticks of the successful
runs, as one number,

    value = success_rate − ticks_median / (K · (L + 1))

with K seeds and tick limit L (no success: value = 0). Success rates differ by at least
1/K and ticks_median ≤ L, so the ticks term never outweighs one more successful seed: the
order is exactly lexicographic. One objective rather than Optuna's multi-objective
studies because a multi-objective study answers with a Pareto front, and the thesis' order
is not a trade-off: a configuration that bakes in more placements is better however long
it takes. The trial keeps `success_rate` and `ticks_median` as user attributes.

**Search space** (`--space KEY=SPEC`, KEY a dotted scenario path as in `--set`):
``a:b`` float range, ``a:b:log`` log-uniform float, ``a..b`` int range (``a..b:log``),
``x|y|z`` categorical, each choice JSON when it parses (``true|false``,
``["successor","predecessor","conflictor"]|…``) else a string. Given `--space` entries
are the whole space; without them the space is `DEFAULT_SPACE` (φ, γ, δ, θ, π, κ,
relevance, merging, link order, reset). Categorical choices go to Optuna as their JSON
text (Optuna's choices must be scalars) and come back decoded.

`best_set` turns the best parameters into `--set KEY=VALUE` strings (values as JSON, floats
with all their digits), so `dbn sweep --seeds K --set …` reproduces the best trial exactly.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from itertools import permutations
from typing import Any, Literal, TypeVar

T = TypeVar("T")

Kind = Literal["float", "int", "categorical"]
SAMPLERS = ("tpe", "random", "grid", "cmaes")
GRID_FLOAT_POINTS = 5
"""A float range on the grid sampler: this many evenly spaced values (log-spaced if log)."""


@dataclass(frozen=True)
class Dimension:
    """One tuned scenario field: a float or int range, or categorical choices."""

    key: str
    kind: Kind
    low: float = 0.0
    high: float = 0.0
    log: bool = False
    choices: tuple[Any, ...] = ()

    def grid(self) -> list[Any]:
        """The values the grid sampler tries (Optuna's internal representation)."""
        if self.kind == "categorical":
            return [json.dumps(c) for c in self.choices]
        if self.kind == "int":
            return list(range(int(self.low), int(self.high) + 1))
        n = GRID_FLOAT_POINTS
        if self.log:
            a, b = math.log(self.low), math.log(self.high)
            inner = [math.exp(a + (b - a) * i / (n - 1)) for i in range(1, n - 1)]
        else:
            inner = [self.low + (self.high - self.low) * i / (n - 1) for i in range(1, n - 1)]
        return [self.low, *inner, self.high]  # the ends exact: Optuna checks the range


def _json_or_text(text: str) -> Any:
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def _number(text: str, item: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"--space {item}: {text!r} is not a number") from None
    if not math.isfinite(value):
        raise ValueError(f"--space {item}: {text!r} is not a finite number")
    return value


def parse_dimension(item: str) -> Dimension:
    """One ``KEY=SPEC`` of `--space` (module docstring for SPEC)."""
    key, sep, spec = item.partition("=")
    key, spec = key.strip(), spec.strip()
    if not sep or not key or not spec:
        raise ValueError(f"--space expects KEY=SPEC (a:b, a:b:log, a..b or x|y), got {item!r}")
    if "|" in spec:
        choices = tuple(_json_or_text(part.strip()) for part in spec.split("|"))
        if len(set(map(json.dumps, choices))) != len(choices):
            raise ValueError(f"--space {item}: the choices repeat")
        return Dimension(key, "categorical", choices=choices)
    log = spec.endswith(":log")
    body = spec.removesuffix(":log")
    if ".." in body:
        low_text, _, high_text = body.partition("..")
        low, high = _number(low_text, item), _number(high_text, item)
        if low != int(low) or high != int(high):
            raise ValueError(f"--space {item}: an int range a..b needs whole numbers")
        kind: Kind = "int"
    else:
        parts = body.split(":")
        if len(parts) != 2:
            raise ValueError(f"--space {item}: expected a:b, a:b:log, a..b or x|y|z, got {spec!r}")
        low, high = _number(parts[0], item), _number(parts[1], item)
        kind = "float"
    if low >= high:
        raise ValueError(f"--space {item}: the low end must be below the high end")
    if log and low <= 0:
        raise ValueError(f"--space {item}: a log range needs a positive low end")
    return Dimension(key, kind, low=low, high=high, log=log)


def parse_space(items: Iterable[str]) -> dict[str, Dimension]:
    """The search space of `--space` entries (a repeated key: the last wins)."""
    space: dict[str, Dimension] = {}
    for item in items:
        dimension = parse_dimension(item)
        space[dimension.key] = dimension
    return space


_LINK_ORDERS = "|".join(
    json.dumps(list(order)) for order in permutations(["successor", "predecessor", "conflictor"])
)
DEFAULT_SPACE_ITEMS = (
    "params.phi=1:30",
    "params.gamma=1:30",
    "params.delta=1:30",
    "params.theta=1:40",
    "params.pi=5:60",
    "options.commitment=0:3",
    "options.relevance=true|false",
    "options.merge=true|false",
    f"options.link_order={_LINK_ORDERS}",
    "options.reset=all|zero|mean",
)
"""φ, γ, δ, θ, π around the values fitted to experiment 3 (6, 9, 9, 10, 20), the commitment
bonus κ (0 commits to nothing), relevance, packet merging, the six link orders, reset."""
EXTENSION_KEYS = ("options.commitment", "options.relevance")
"""The dimensions that are this project's extensions rather than the thesis' model."""


def default_space() -> dict[str, Dimension]:
    return parse_space(DEFAULT_SPACE_ITEMS)


def decode(space: Mapping[str, Dimension], raw: Mapping[str, Any]) -> dict[str, Any]:
    """Optuna's parameter values (categoricals as JSON text) as scenario values."""
    values: dict[str, Any] = {}
    for key, value in raw.items():
        dimension = space.get(key)
        if dimension is not None and dimension.kind == "categorical":
            values[key] = json.loads(value)
        elif dimension is not None and dimension.kind == "int":
            values[key] = int(value)
        else:
            values[key] = float(value) if isinstance(value, int | float) else value
    return values


def best_set(values: Mapping[str, Any]) -> list[str]:
    """``KEY=VALUE`` strings for `--set` (JSON values: floats keep every digit)."""
    return [f"{key}={json.dumps(value, allow_nan=False)}" for key, value in values.items()]


def objective_value(result: Mapping[str, Any], seeds: int, tick_limit: int) -> float:
    """success_rate − ticks_median / (K · (L + 1)); exactly lexicographic (docstring)."""
    if seeds < 1 or tick_limit < 0:
        raise ValueError("seeds must be at least 1 and the tick limit not negative")
    median = result["ticks_median"]
    rate = float(result["success_rate"])
    if median is None:
        return rate
    return rate - float(median) / (seeds * (tick_limit + 1))


def suggest(trial: Any, space: Mapping[str, Dimension]) -> dict[str, Any]:
    """Draw every dimension from an `optuna.Trial`; the decoded scenario values."""
    raw: dict[str, Any] = {}
    for key, d in space.items():
        if d.kind == "categorical":
            raw[key] = trial.suggest_categorical(key, [json.dumps(c) for c in d.choices])
        elif d.kind == "int":
            raw[key] = trial.suggest_int(key, int(d.low), int(d.high), log=d.log)
        else:
            raw[key] = trial.suggest_float(key, d.low, d.high, log=d.log)
    return decode(space, raw)


def make_sampler(name: str, seed: int, space: Mapping[str, Dimension]) -> Any:
    """A seeded Optuna sampler (the same seed draws the same trials in a fresh study)."""
    import optuna

    if name == "tpe":
        return optuna.samplers.TPESampler(seed=seed)
    if name == "random":
        return optuna.samplers.RandomSampler(seed=seed)
    if name == "cmaes":
        return optuna.samplers.CmaEsSampler(seed=seed, warn_independent_sampling=False)
    if name == "grid":
        return optuna.samplers.GridSampler({k: d.grid() for k, d in space.items()}, seed=seed)
    raise ValueError(f"unknown sampler {name!r}; expected one of {', '.join(SAMPLERS)}")


def open_study(name: str, storage: str | None, sampler: Any) -> Any:
    """A maximising study, created or joined (several processes may share one RDB storage)."""
    import optuna

    rdb: Any = None
    if storage is not None:
        engine_kwargs: dict[str, Any] = {}
        if storage.startswith("sqlite"):  # processes wait for each other's writes
            engine_kwargs = {"connect_args": {"timeout": 60}}
        rdb = _retry(lambda: optuna.storages.RDBStorage(storage, engine_kwargs=engine_kwargs))
    return _retry(
        lambda: optuna.create_study(
            study_name=name,
            storage=rdb,
            sampler=sampler,
            direction="maximize",
            load_if_exists=True,
        )
    )


def _retry(make: Callable[[], T], attempts: int = 5) -> T:
    """`make()`, again after a short wait if a process starting at the same moment won the
    race to create the storage's tables or the study (Optuna's schema set-up is not atomic)."""
    from sqlalchemy.exc import SQLAlchemyError

    for attempt in range(attempts):
        try:
            return make()
        except SQLAlchemyError:
            if attempt == attempts - 1:
                raise
            time.sleep(0.2 * (attempt + 1))
    raise AssertionError("unreachable")


def summary(study: Any, space: Mapping[str, Dimension], storage: str | None) -> dict[str, Any]:
    """The document of `dbn tune --json` for the study's best completed trial."""
    import optuna

    done = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    document: dict[str, Any] = {
        "trials": len(done),
        "study": study.study_name,
        "storage": storage,
        "best_params": None,
        "best_set": None,
        "best_success_rate": None,
        "best_ticks_median": None,
        "best_value": None,
        "best_trial": None,
    }
    if done:
        best = study.best_trial
        values = decode(space, best.params)
        document.update(
            best_params=values,
            best_set=best_set(values),
            best_success_rate=best.user_attrs["success_rate"],
            best_ticks_median=best.user_attrs["ticks_median"],
            best_value=best.value,
            best_trial=best.number,
        )
    return document
