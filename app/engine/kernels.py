"""Compiled loops for the numpy backend's plain path (`arrays._plain_plan`), via numba.

A plain decision (no OR entries, no graded observations, coefficients fixed by the
behaviour set: `maes`, `tyrrell`) is about thirty small array operations in numpy. Each
pays numpy's dispatch, and right after other work (the simulator's tick, another
network) each pays it with cold caches: at 1 000 behaviours that fixed cost is most of a
decision (README, "Warm and cold caches"). Here the same arithmetic is a few loops over
the pool's rows, compiled once per machine (numba's cache, next to `app/engine/loops.py`),
and a decision from a state makes three calls (`activate`, `step`, `best`): right after
other work even a call's first entry into numba costs tens of µs (README, "sixth pass"):

- `activate`: the truth vector of a state and the executable behaviours;
- `plan`: the masks and sums of `arrays.ArrayPlan` (which links the state makes, the
  external input e per behaviour, the conflictor pairs' coefficients and mutual pairs);
- `iterate`: α' = α + e + Σ_spread c·α(source) − Σ_pair taken, then the clamp and
  norm_π of `spreading.maes.spread_with_rule`;
- `above` and `best`: the selection's scan (every executable behaviour at the threshold,
  or only `selection.choose`'s pick when no commitment bonus applies);
- `step`: `plan` then `iterate` in one call, without the plan's row arrays (a decision's
  iterations; the plan is made as arrays only for what reads it: contributions, the
  decision record).

The loops live in `app.engine.loops`, imported on first use (importing numba takes about
half a second).

Every sum is taken in the order `np.bincount` takes it (row order per receiver, each
family summed apart and then added), so energies equal the numpy path's bit for bit,
except the normalising total (numpy sums pairwise; here in order: ≤ 1e-15 relative).

Without numba (`available()` is False) or inside `disabled()` the numpy backend uses its
array operations; tests run both against the python reference.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import ModuleType
from typing import Any

import numpy as np

_state = threading.local()
_OFF = os.environ.get("DBN_KERNELS", "1").strip().lower() in {"0", "off", "false", "no"}
"""``DBN_KERNELS=0`` turns the compiled loops off for the process (to compare)."""
_loaded: list[ModuleType | None] = []
"""`app.engine.loops`, or None when numba cannot be imported."""
_lock = threading.Lock()


_NAMES = ("activate", "plan", "iterate", "step", "above", "best")


def _loops() -> ModuleType | None:
    """`app.engine.loops` once imported; from then on this module's names are the
    compiled loops themselves (a call pays numba's dispatch only, not a wrapper's)."""
    if not _loaded:
        with _lock:
            if not _loaded:
                module: ModuleType | None = None
                try:
                    from app.engine import loops

                    module = loops
                    globals().update({name: getattr(loops, name) for name in _NAMES})
                except ImportError:  # pragma: no cover - numba is a dependency
                    pass
                _loaded.append(module)
    return _loaded[0]


def available() -> bool:
    """Whether decisions use the compiled loops: numba installed, not turned off."""
    if _OFF or getattr(_state, "off", False):
        return False
    return _loops() is not None


@contextmanager
def disabled() -> Iterator[None]:
    """Within the block (this thread), the numpy backend uses array operations only."""
    before = getattr(_state, "off", False)
    _state.off = True
    try:
        yield
    finally:
        _state.off = before


def compiled() -> list[str]:
    """The loops compiled (or loaded from the cache) in this process so far."""
    module = _loops() if _loaded else None
    if module is None:
        return []
    return [name for name in _NAMES if getattr(module, name).signatures]


def _call(name: str) -> Any:
    """Until `_loops` has run: load the loops, then call the compiled one."""

    def call(*args: Any) -> Any:
        return getattr(_loops(), name)(*args)

    call.__name__ = call.__qualname__ = name
    return call


activate = _call("activate")
plan = _call("plan")
iterate = _call("iterate")
step = _call("step")
above = _call("above")
best = _call("best")


def warm() -> None:
    """Compile (or load from the cache) every loop, on a network of one behaviour: what a
    process's first decision would otherwise wait for (about a second when compiling)."""
    if not available():
        return
    ints, none = np.zeros(1, np.int64), np.zeros(0, np.int64)
    truth, executable = activate(none, 2, ints, ints, ints)
    floats, bools = np.zeros(1), np.zeros(1, np.bool_)
    planned = (
        truth,
        executable,
        ints,
        ints,
        floats,
        ints,
        floats,
        ints,
        bools,
        ints,
        ints,
        np.zeros(2),
        ints,
        floats,
        ints,
        ints,
    )
    made = plan(*planned)
    step(
        *planned[:9],
        ints,
        ints,
        ints,
        np.zeros(2),
        ints,
        ints,
        ints,
        floats,
        ints,
        ints,
        ints,
        ints,
        floats,
        True,
        False,
        False,
        True,
        20.0,
    )
    iterate(
        floats,
        floats,
        none,
        none,
        np.zeros(0),
        ints,
        ints,
        floats,
        bools,
        True,
        False,
        ints,
        ints,
        floats,
        bools,
        ints,
        False,
        True,
        20.0,
    )
    above(made[0], executable, 0.0, 0.0)
    best(made[0], executable, 0.0, 0.0)
