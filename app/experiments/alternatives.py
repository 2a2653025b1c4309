"""Which of two ways to one sub-goal the robot takes (OR preconditions, issue 12).

In a world where an OR entry can be met by fetching either of two objects (the vault's
key or key card), `first_choice` runs one seed until the robot first selects a `Go to`
of one of them and reports whether both were known then, and the walks (breadth-first
steps on the robot's memory map to a cell next to each) at that tick. `nearer_rate`
counts, over seeds where both were known, how often the chosen one was the nearer
(a tie counts as nearer for neither).

    python -m app.experiments.alternatives vault-key-or-card --seeds 50 [--set K=V ...]

prints ``{"seeds", "both_known", "nearer", "farther", "ties", "nearer_rate", "per_seed"}``.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass

from app.agent.agent import Agent
from app.engine.model import normalise
from app.scenarios.loader import load_scenario
from app.scenarios.schema import ScenarioSpec
from app.sim.grid import bfs_distances, neighbours4
from app.sim.perception import found


@dataclass(frozen=True)
class FirstChoice:
    """The first `Go to` of one of the alternatives' objects in one run."""

    seed: int
    tick: int | None
    chosen: str | None
    """The object walked to first (None: neither within the tick limit)."""
    both_known: bool
    walks: dict[str, int | None]
    """Object name → the robot's walk to it at that tick (None: unknown or no path)."""

    @property
    def nearer(self) -> bool | None:
        """Whether the chosen object was strictly nearer (None: not comparable)."""
        if self.chosen is None or not self.both_known:
            return None
        mine = self.walks.get(self.chosen)
        others = [w for name, w in self.walks.items() if name != self.chosen]
        if mine is None or not others or any(w is None for w in others):
            return None
        if any(w == mine for w in others):
            return None
        return all(w is not None and mine < w for w in others)


def first_choice(spec: ScenarioSpec, seed: int, objects: Sequence[str]) -> FirstChoice:
    """Run `spec` from `seed` until a `Go to <object>` of `objects` is first selected."""
    agent = Agent.from_scenario(spec, seed=seed)
    wanted = {f"Go to {name}": name for name in objects}
    for _ in range(spec.ticks):
        state = agent.prepare()
        walks = _walks(agent, objects)
        known = all(normalise(found(name)) in state.keys for name in objects)
        result = agent.tick()
        if result.selected in wanted:
            return FirstChoice(seed, result.tick, wanted[result.selected], known, walks)
    return FirstChoice(seed, None, None, False, {})


def _walks(agent: Agent, objects: Iterable[str]) -> dict[str, int | None]:
    sim = agent.sim.state()
    passable = agent.sim.memory.passable()
    reached = bfs_distances(sim.robot, lambda c: c == sim.robot or passable(c))
    cells = {agent.object_names.get(obj): cell for obj, cell in sim.known}
    out: dict[str, int | None] = {}
    for name in objects:
        cell = cells.get(name)
        steps = [] if cell is None else [reached[n] for n in neighbours4(cell) if n in reached]
        out[name] = min(steps) if steps else None
    return out


def nearer_rate(
    spec: ScenarioSpec, seeds: Iterable[int], objects: Sequence[str]
) -> dict[str, object]:
    """`first_choice` over seeds, summarised (module docstring)."""
    runs = [first_choice(spec, seed, objects) for seed in seeds]
    comparable = [r for r in runs if r.nearer is not None]
    nearer = sum(1 for r in comparable if r.nearer)
    return {
        "seeds": len(runs),
        "both_known": sum(1 for r in runs if r.both_known),
        "nearer": nearer,
        "farther": len(comparable) - nearer,
        "ties": sum(1 for r in runs if r.both_known and r.chosen is not None and r.nearer is None),
        "nearer_rate": nearer / len(comparable) if comparable else None,
        "per_seed": [{**asdict(r), "nearer": r.nearer} for r in runs],
    }


VAULT_OBJECTS = ("Key", "Key Card")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario")
    parser.add_argument("--seeds", type=int, default=50)
    parser.add_argument("--set", action="append", default=[], dest="overrides")
    parser.add_argument("--objects", default=",".join(VAULT_OBJECTS))
    args = parser.parse_args(argv)
    spec = load_scenario(args.scenario, args.overrides)
    objects = [o.strip() for o in args.objects.split(",") if o.strip()]
    print(json.dumps(nearer_rate(spec, range(args.seeds), objects)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
