"""Loading scenarios: built-ins by name (package data) or any JSON file by path.

`apply_overrides` implements `--set KEY=VALUE`: KEY is a dotted path into the scenario
document, VALUE is parsed as JSON when it can be (numbers, booleans, lists) and taken as
a string otherwise; the result is validated again.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from importlib import resources
from pathlib import Path
from typing import Any

from app.scenarios.schema import ScenarioSpec

_BUILTIN = "builtin"
MAX_SCENARIO_BYTES = 2_000_000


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
            raise ValueError(f"{ref}: scenario file larger than {MAX_SCENARIO_BYTES} bytes")
        text = path.read_text(encoding="utf-8")
    else:
        raise FileNotFoundError(
            f"no built-in scenario or file named {ref!r}; built-ins: {', '.join(builtin_names())}"
        )
    try:
        document = json.loads(text)
    except RecursionError:
        raise ValueError(f"{ref}: the scenario nests too deeply to be read") from None
    if not isinstance(document, dict):
        raise ValueError(f"{ref}: a scenario must be a JSON object")
    return document


def load_scenario(ref: str, overrides: Iterable[str] = ()) -> ScenarioSpec:
    """Load, apply `--set` overrides, validate."""
    return ScenarioSpec.model_validate(apply_overrides(load_document(ref), overrides))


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
