"""The engine's vocabulary as enums, in one place."""

from enum import StrEnum


class LinkType(StrEnum):
    """The six link types of §2.2.4.2 (Maes 1991, Tyrrell 1994)."""

    PREDECESSOR = "predecessor"
    """A → B: X false, X ∈ pre(A), X ∈ add(B); energy flows from A to B (B can help A)."""
    SUCCESSOR = "successor"
    """A → B: X false, X ∈ add(A), X ∈ pre(B), A executable (A can help B)."""
    CONFLICTOR = "conflictor"
    """A → B: X true, X ∈ pre(A), X ∈ del(B); A inhibits B (B would undo A's condition)."""
    ENVIRONMENT = "environment"
    """Proposition X → A: X true and X ∈ pre(A)."""
    GOAL = "goal"
    """Goal Y → A: motivation > 0, Y not yet true, Y ∈ add(A)."""
    PROTECTED_GOAL = "protected_goal"
    """Goal Y → A (inhibitory): motivation > 0, Y true, Y ∈ del(A)."""


class GoalStatus(StrEnum):
    """A goal's life cycle (§3.4, §3.5, §5.1.3)."""

    NEW = "new"
    """Discovered, waiting for a person's approval."""
    ACTIVE = "active"
    """Takes part in the network."""
    COMPLETED = "completed"
    """Its condition was achieved."""
    CANCELLED = "cancelled"
    """Withdrawn by a person; leaves the network with the behaviours serving only it."""
    FAILED = "failed"
    """Made no progress while tried (table 3-1); out of the network like a cancelled goal
    until it is retried (`app.agent.progress`)."""


class Strategy(StrEnum):
    """Activation-spreading strategies, selectable by name."""

    MAES = "maes"
    """Maes' original algorithm (§2.2.4.2.3, eq. (1))."""
    TYRRELL = "tyrrell"
    """Tyrrell's averaged division rule, eq. (2) and (3), and table 2-1's variants."""
    GOAL_DIVISION = "goal_division"
    """The thesis' MAX(M, G) division rule, eq. (4) and (5), §4.1."""
    SEQUENTIAL = "sequential"
    """Energy transfer with behaviours firing one after another (§4.3)."""
    PACKETS = "packets"
    """The data-packet approach (§4.3.1)."""


class FiringOrder(StrEnum):
    """Order in which behaviours fire in the `sequential` strategy (§4.3)."""

    FIXED = "fixed"
    """An explicit list of node names."""
    RANDOM = "random"
    """A seeded random permutation each iteration."""
    DFS = "dfs"
    """Depth-first along the links, from the goals' targets."""


class ResetPolicy(StrEnum):
    """What happens to activation after a behaviour is selected (§2.2.4.5)."""

    ZERO = "zero"
    """The selected behaviour's activation is set to 0 (Maes)."""
    ALL = "all"
    """All activation in the network is removed."""
    MEAN = "mean"
    """The selected behaviour is set to the mean activation of the network."""
    NONE = "none"
    """Activation is kept unchanged."""


class Division(StrEnum):
    """How a link family's input is divided by M, the receiver's inputs of that type (table 2-1)."""

    ON = "on"
    """Divide by M (Maes 1989)."""
    OFF = "off"
    """Do not divide by M."""
    AVERAGE = "average"
    """Average of both, ½(x + x/M): Tyrrell's rule, eq. (2) and (3)."""


class GoalCount(StrEnum):
    """How G, the number of goals a behaviour can achieve, is counted for eq. (4)/(5)."""

    ACYCLIC = "acyclic"
    """Goal membership not carried around loops (`links.acyclic_goal_counts`)."""
    FULL = "full"
    """Every goal reachable along predecessor links (`links.goals_by_behaviour`)."""
