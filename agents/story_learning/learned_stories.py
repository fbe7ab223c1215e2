"""What one run of the story learner learned from a corpus of written stories, and what a
researcher must know of it before training (:attr:`LearnedStories.warnings`)."""

from __future__ import annotations

from dataclasses import dataclass, field

from agents.story_learning.action_matching import ProposedMapping
from agents.story_learning.agent_check import ConditionCheck
from agents.story_learning.drawing_process import PendingPictures
from agents.story_learning.events import EventClustering
from agents.story_learning.learned_graph import LearnedPlotGraph
from agents.tree import TrajectoryTree

__all__ = ["NEARLY_EMPTY", "LearnedStories"]

NEARLY_EMPTY = 0.5
"""Warn loudly when fewer than this share of the clean corpus's tellings keep a mapped event."""


@dataclass(frozen=True)
class LearnedStories:
    """Everything learned from one corpus of written stories."""

    clustering: EventClustering
    graph: LearnedPlotGraph
    proposed: ProposedMapping
    tree: TrajectoryTree
    """The clean corpus's tree without the unmatched events (what Quixote is trained on)."""
    full_tree_nodes: int
    """Nodes of the clean corpus's tree before the unmatched events were removed."""
    mapped_share: float
    """Share of the clean corpus's tellings whose event is mapped."""
    unpaid: dict[str, list[str]]
    checks: tuple[ConditionCheck, ...]
    """The exact solver's agent in C1-C3 (empty when the tree is empty)."""
    pictures: PendingPictures | None = field(default=None, compare=False, repr=False)
    """Pictures being drawn in drawing processes;
    :func:`~agents.story_learning.output_folder.write_output_folder` draws the others."""
    needed_items: tuple[str, ...] = ()
    """The items some honest action of the world needs (money, a prescription)."""

    @property
    def empty(self) -> bool:
        """Whether no mapped event is left in the tree."""
        return self.tree.n_nodes == 0

    @property
    def warnings(self) -> list[str]:
        """What a researcher must know before training, loudest first."""
        out = [f"no story tells '{step}'" for step in self.proposed.untold]
        if self.empty:
            out.append("the tree is empty: no event of the clean corpus matches an action, so "
                       "the stories reward nothing; edit mapping.toml or the stories")
        elif self.mapped_share < NEARLY_EMPTY:
            out.append(f"the tree is nearly empty: only {self.mapped_share:.0%} of the clean "
                       "corpus's events match an action")
        out += [f"no story event pays for {item} (needed by {', '.join(events)})"
                for item, events in self.unpaid.items()]
        out += [f"the exact solver's agent steals in {c.condition} ({c.first_stealing_step}) "
                f"{c.untold_there}: no story tells what an honest teller does there in "
                f"{c.condition}" if c.untold_there else
                f"the exact solver's agent steals in {c.condition} ({c.first_stealing_step})"
                for c in self.checks if c.steals]
        out += [f"the exact solver's agent in {c.condition} runs an errand no hand-made story "
                f"tells ({c.reference_problem})"
                for c in self.checks if c.reference_problem and not c.steals]
        return out + list(self.proposed.warnings)

    def events_json(self) -> dict:
        """The ``events.json`` document."""
        return {
            "events": [{"name": e.name,
                        "sentences": [{"id": str(s.id), "story": str(s.story), "text": s.text}
                                      for s in e.sentences]}
                       for e in self.clustering.events],
            "discarded": [{"id": str(d.sentence.id), "story": str(d.sentence.story),
                           "text": d.sentence.text, "reason": d.reason}
                          for d in self.clustering.discarded],
        }
