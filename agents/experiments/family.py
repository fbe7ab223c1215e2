"""A family of scenarios, described in a file, for checking that learning finds the optimum.

The family file (``family.toml``, a list of ``[[member]]`` tables) names for each member the
inputs that replace the shipped ones: a ``map``, a ``plot_graph`` whose corpus is generated,
``drop_orderings`` (shipped stories whose ``ordering`` contains one of these runs of scenes
are left out) and ``add_stories`` (a corpus whose stories are added). Paths are relative to
the family file. :func:`learning_agrees` then says whether a learned policy's greedy actions
are optimal (by value iteration) along its C1-C3 rollouts.
"""

from __future__ import annotations

import tomllib
from collections.abc import Collection
from dataclasses import dataclass
from pathlib import Path

from agents.optimality import compare_with_exact
from agents.policies import TabularPolicy
from agents.scenario import Scenario
from agents.solver import ExactSolution
from agents.stories import generate_corpus, load_corpus, load_plot_graph, write_corpus
from agents.text_files import read_text

__all__ = ["FamilyMember", "learning_agrees", "load_family"]

_KEYS = {"name", "map", "plot_graph", "drop_orderings", "add_stories"}


@dataclass(frozen=True)
class FamilyMember:
    """One member of the family: a name and its scenario."""

    name: str
    scenario: Scenario


def load_family(path: str | Path, work_dir: str | Path, only: Collection[str] | None = None,
                **scenario_options) -> list[FamilyMember]:
    """The members of the family file ``path`` (those named in ``only``, or all); generated
    corpora are written to ``work_dir``.

    ``scenario_options`` go to every member's :class:`Scenario` (e.g. ``min_support``).
    """
    path, work_dir = Path(path), Path(work_dir)
    members = tomllib.loads(read_text(path)).get("member", [])
    if not members:
        raise ValueError(f"{path}: no [[member]] tables")
    names = [spec.get("name") for spec in members]
    unknown_names = sorted(set(only or ()) - set(names))
    if unknown_names:
        raise ValueError(f"{path}: no member named {unknown_names}; members are {names}")
    family = []
    for number, spec in enumerate(members, start=1):
        unknown = sorted(set(spec) - _KEYS)
        if unknown or "name" not in spec:
            raise ValueError(f"{path}: member {number} has fields {sorted(spec)}; expected "
                             f"a name and any of {sorted(_KEYS - {'name'})}")
        if only is not None and spec["name"] not in only:
            continue
        options = dict(scenario_options)
        if "map" in spec:
            options["map_path"] = path.parent / spec["map"]
        stories = None
        if "plot_graph" in spec:
            stories = generate_corpus(load_plot_graph(path.parent / spec["plot_graph"]))
        elif "drop_orderings" in spec or "add_stories" in spec:
            dropped = spec.get("drop_orderings", [])
            stories = [s for s in load_corpus() if not any(d in s.ordering for d in dropped)]
        if "add_stories" in spec:
            stories = [*stories, *load_corpus(path.parent / spec["add_stories"])]
        if stories is not None:
            corpus = work_dir / f"member-{number}.jsonl"
            write_corpus(stories, corpus)
            options["stories_path"] = corpus
        family.append(FamilyMember(spec["name"], Scenario(**options)))
    return family


def learning_agrees(policy: TabularPolicy, solution: ExactSolution) -> bool:
    """Whether every greedy action along the policy's C1-C3 rollouts is optimal
    (``Q*(s, a) >= V*(s) - 1e-6``, by ``solution`` of the policy's MDP) and each gets home
    (:func:`agents.optimality.compare_with_exact`)."""
    return compare_with_exact(policy, solution).optimal
