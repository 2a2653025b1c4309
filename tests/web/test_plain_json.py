"""`convert.plain_json` (the orjson round trip the runner uses on every tick's result)
gives exactly what `convert.jsonable` gives, for anything a tick or a view may hold."""

from __future__ import annotations

import dataclasses
import enum
import math
from typing import Any

from hypothesis import given
from hypothesis import strategies as st

from app.agent.agent import Agent
from app.scenarios.loader import load_scenario
from app.web.convert import jsonable, plain_json


class Colour(enum.Enum):
    RED = "red"
    BLUE = 2


class Kind(enum.StrEnum):
    GOAL = "goal"


@dataclasses.dataclass(frozen=True)
class Point:
    x: int
    y: float
    label: tuple[str, ...] = ()


scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
    st.sampled_from([Colour.RED, Colour.BLUE, Kind.GOAL]),
    st.builds(
        Point, st.integers(-5, 5), st.floats(allow_nan=False), st.tuples(st.text(max_size=3))
    ),
)
keys = st.one_of(st.text(max_size=5), st.just(Kind.GOAL), st.integers(-3, 3))
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4),
        st.lists(inner, max_size=4).map(tuple),
        st.dictionaries(keys, inner, max_size=4),
        st.frozensets(st.integers(-3, 3), max_size=3),
    ),
    max_leaves=20,
)


@given(values)
def test_plain_json_when_any_value_then_equals_jsonable(value: Any) -> None:
    assert plain_json(value) == jsonable(value)


def test_plain_json_when_ticks_of_real_agents_then_equals_jsonable() -> None:
    for scenario in ("dbn-cake", "warehouse-slippery"):
        agent = Agent.from_scenario(load_scenario(scenario), seed=2)
        for _ in range(60):
            result = agent.tick().as_dict()
            assert plain_json(result) == jsonable(result)


def test_plain_json_when_not_finite_then_null() -> None:
    assert plain_json({"a": [math.inf, -math.inf, math.nan, 1.5]}) == {"a": [None, None, None, 1.5]}
