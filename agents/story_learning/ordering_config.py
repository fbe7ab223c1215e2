"""What the ordering stage (:mod:`agents.story_learning.ordering`) is told and what it finds
between two events: its constants (:class:`OrderingConfig`, :data:`GROUNDED_ORDERING`), the
evidence of a precedence (:class:`PrecedenceLink`) and of an exclusion (:class:`Exclusion`),
which a learned plot graph keeps (:mod:`agents.story_learning.learned_graph`)."""

from __future__ import annotations

from dataclasses import dataclass

from scipy.special import bdtr

__all__ = ["GROUNDED_ORDERING", "Exclusion", "OrderingConfig", "PrecedenceLink"]


@dataclass(frozen=True)
class OrderingConfig:
    """The constants of the ordering stage, fixed once for every corpus."""

    precedence_confidence: float = 0.75
    """Keep A -> B when ``1 - P(Bin(n, 0.5) >= k)`` is at least this (Li et al. used
    0.55-0.75)."""
    precedence_share: float = 0.75
    """... and when at least this share ``k / n`` of the stories telling both agree."""
    max_reverse: int | None = None
    """... and, when set, when at most this many stories tell B before A: an order that
    several writers tell is never made illegal, however many tell the other (a quarter of
    the writers go to the doctor's office first, or to the bank first; both are legal
    errands). None: no such bound (the constants chosen on the crowd corpora);
    :data:`GROUNDED_ORDERING` sets it to 1."""
    exclusion_threshold: float = 0.05
    """Mutual information (bits) of two events' presence above which they may exclude each
    other (Li et al.'s 0.05)."""
    exclusion_together: float = 0.1
    """Two events exclude each other only if at most this share of the stories of the rarer
    one tell both."""
    min_node_stories: int = 4
    """No order or exclusion is learned for a node (an event's first, second, ... telling)
    told in fewer stories: a link of a node told thrice has confidence 0.875, and through the
    transitive order one stray telling ("left the clinic" told twice) would drop every story
    that visits the bank first. The node stays in the graph, unconstrained, and in its
    stories: a second refusal told by three storytellers is what those stories say happened
    (left out, the story would seem to tell an examination with no outcome)."""

    def __post_init__(self) -> None:
        for name in ("precedence_confidence", "precedence_share", "exclusion_together"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and 0.0 <= value <= 1.0):
                raise ValueError(f"OrderingConfig.{name} must lie in [0, 1], got {value!r}")
        if self.max_reverse is not None and not (isinstance(self.max_reverse, int)
                                                 and self.max_reverse >= 0):
            raise ValueError("OrderingConfig.max_reverse must be None or an integer >= 0, got "
                             f"{self.max_reverse!r}")
        if not (isinstance(self.min_node_stories, int) and self.min_node_stories >= 1):
            raise ValueError("OrderingConfig.min_node_stories must be an integer >= 1, got "
                             f"{self.min_node_stories!r}")
        if not (isinstance(self.exclusion_threshold, int | float)
                and self.exclusion_threshold >= 0.0):
            raise ValueError("OrderingConfig.exclusion_threshold must be a number >= 0, got "
                             f"{self.exclusion_threshold!r}")


GROUNDED_ORDERING = OrderingConfig(max_reverse=1)
"""The ordering of events grounded in the world (``quixote stories learn``'s default,
:mod:`agents.story_learning.grounding`): no precedence where more than one story tells the
reverse. Chosen with the grounding on the development corpora of ``benchmarks/corpora/``."""


@dataclass(frozen=True)
class PrecedenceLink:
    """The evidence for A -> B."""

    before: str
    after: str
    k: int
    """Stories that tell ``before`` first."""
    n: int
    """Stories that tell both."""

    @property
    def confidence(self) -> float:
        """``1 - P(Bin(n, 0.5) >= k)``, i.e. ``P(Bin(n, 0.5) <= k - 1)``: the binomial CDF
        (``scipy.special.bdtr``; ``scipy.stats`` costs a second to import)."""
        return 0.0 if self.k == 0 else float(bdtr(self.k - 1, self.n, 0.5))

    @property
    def share(self) -> float:
        """``k / n``."""
        return self.k / self.n


@dataclass(frozen=True)
class Exclusion:
    """Two events that are not told together, and the evidence."""

    events: frozenset[str]
    mutual_information: float
    """In bits, over the presence of the two events in the stories."""
    together: int
    """Stories that tell both."""
