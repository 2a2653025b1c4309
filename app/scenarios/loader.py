"""Loading scenarios: built-ins by name (package data) or any JSON file by path.

`apply_overrides` implements `--set KEY=VALUE`: KEY is a dotted path into the scenario
document, VALUE is parsed as JSON when it can be (numbers, booleans, lists) and taken as
a string otherwise; the result is validated again.

Whatever is wrong with a scenario is raised as one `ScenarioError` naming the file (or
built-in) and each problem at its JSON path (`goals.0.motivation: Input should be ...`),
so the command line can tell a bad input file (exit 1) from a usage error (exit 2).
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from importlib import resources
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from app.scenarios.schema import ScenarioSpec

_BUILTIN = "builtin"
MAX_SCENARIO_BYTES = 2_000_000


class ScenarioError(ValueError):
    """A scenario that cannot be used: where it came from and each problem at its JSON path."""

    def __init__(self, ref: str, problems: list[tuple[str, str]]) -> None:
        self.ref = ref
        self.problems = problems
        lines = [f"{path}: {message}" if path else message for path, message in problems]
        super().__init__(f"{ref}: " + ("\n  ".join(["", *lines]) if len(lines) > 1 else lines[0]))

    @classmethod
    def from_validation(cls, ref: str, error: ValidationError, prefix: str = "") -> ScenarioError:
        return cls(
            ref,
            [
                (
                    ".".join([prefix, *map(str, item["loc"])] if prefix else map(str, item["loc"])),
                    item["msg"],
                )
                for item in error.errors()
            ],
        )


def builtin_names() -> list[str]:
    """Names of the scenarios shipped inside the package, sorted."""
    folder = resources.files("app.scenarios").joinpath(_BUILTIN)
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".json"))


def load_document(ref: str) -> dict[str, Any]:
    """The raw JSON document of a built-in name or a file path."""
    path = Path(ref)
    if ref in builtin_names():
        text = resources.files("app.scenarios").joinpath(_BUILTIN, f"{ref}.json").read_text()
    elif path.is_file():
        if path.stat().st_size > MAX_SCENARIO_BYTES:
            raise ScenarioError(
                ref, [("", f"scenario file larger than {MAX_SCENARIO_BYTES} bytes")]
            )
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError as error:
            raise ScenarioError(ref, [("", f"not UTF-8 text: {error}")]) from None
    else:
        raise FileNotFoundError(
            f"no built-in scenario or file named {ref!r}; built-ins: {', '.join(builtin_names())}"
        )
    try:
        document = json.loads(text)
    except json.JSONDecodeError as error:
        where = f"line {error.lineno} column {error.colno}"
        raise ScenarioError(ref, [(where, f"not valid JSON: {error.msg}")]) from None
    except RecursionError:
        raise ScenarioError(ref, [("", "JSON nested too deeply")]) from None
    if not isinstance(document, dict):
        raise ScenarioError(ref, [("", "a scenario must be a JSON object")])
    return document


def load_scenario(ref: str, overrides: Iterable[str] = ()) -> ScenarioSpec:
    """Load, apply `--set` overrides, validate; `ScenarioError` says what is wrong where."""
    document = apply_overrides(load_document(ref), overrides)  # a bad --set is a usage error
    try:
        spec = ScenarioSpec.model_validate(document)
    except ValidationError as error:
        raise ScenarioError.from_validation(ref, error) from None
    if spec.world is not None:
        check_world(ref, spec.world)
    return spec


def check_world(ref: str, world: dict[str, Any]) -> None:
    """The grid world must validate and its map must parse (at load, not at the first tick)."""
    from app.agent.world_spec import WorldSpec  # the world's schema lives with the agent

    try:
        WorldSpec.model_validate(world).to_config()
    except ValidationError as error:
        raise ScenarioError.from_validation(ref, error, prefix="world") from None
    except ValueError as error:
        raise ScenarioError(ref, [("world", str(error))]) from None


def apply_overrides(document: dict[str, Any], overrides: Iterable[str]) -> dict[str, Any]:
    """A copy of `document` with each ``a.b.c=value`` set; list items by index (``goals.0``)."""
    doc: dict[str, Any] = json.loads(json.dumps(document))
    for item in overrides:
        key, sep, raw = item.partition("=")
        if not sep or not key:
            raise ValueError(f"--set expects KEY=VALUE, got {item!r}")
        try:
            value: Any = json.loads(raw)
        except json.JSONDecodeError:
            value = raw
        parts = key.split(".")
        node: Any = doc
        for i, part in enumerate(parts):
            last = i == len(parts) - 1
            if isinstance(node, list):
                try:
                    index = int(part)
                    node[index]  # noqa: B018
                except (ValueError, IndexError):
                    raise ValueError(f"--set {key}: {part!r} is not an index of the list") from None
                if last:
                    node[index] = value
                else:
                    node = node[index]
            elif isinstance(node, dict):
                if last:
                    node[part] = value
                else:
                    node = node.setdefault(part, {})
            else:
                raise ValueError(f"--set {key}: {'.'.join(parts[:i])} is not an object or list")
    return doc
