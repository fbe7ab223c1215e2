"""The world a workbench project's events become actions of: one of the shipped world files
(``agents/data/worlds/``), named when the project is created and stored in its state
(``state["world"]``, the file's name; absent in a project made before worlds were named:
Pharmacy World).

A :class:`ProjectWorld` holds what every stage needs of one world: the world and its
compiled tables, the sentences its events are grounded in, what its actions need and give,
the labels an event may map to, and, for Pharmacy World, the shipped scenario whose
hand-made corpus and mapping judge its agents. It is made once per process per world
(:meth:`~study_server.workbench.resources.WorkbenchResources.world`).
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import cached_property
from importlib import resources
from pathlib import Path
from typing import Any

from agents.mapping import EventMapping, Trigger, TriggerCodes, action_label_triggers, trigger_name
from agents.world_file import default_world_path, is_default_world

__all__ = ["DEFAULT_WORLD", "ProjectWorld", "project_world_name", "shipped_worlds",
           "world_path"]

DEFAULT_WORLD = default_world_path().name
"""Pharmacy World's file name, the world of a project that names none."""


def _folder() -> Path:
    return Path(str(resources.files("agents") / "data" / "worlds"))


def shipped_worlds() -> dict[str, str]:
    """File name -> the world's name, of every shipped world file, Pharmacy World first."""
    # the world files are read when the index page first lists them, not at import
    from agents.world_file import load_world_rules

    names = sorted(p.name for p in _folder().glob("*.toml"))
    names.sort(key=lambda n: n != DEFAULT_WORLD)
    return {name: load_world_rules(_folder() / name).name for name in names}


def world_path(name: Any) -> Path:
    """The shipped world file called ``name``, else ValueError naming the choices."""
    known = sorted(p.name for p in _folder().glob("*.toml"))
    if not isinstance(name, str) or name not in known:
        raise ValueError(f"world {name!r} is not a shipped world file; expected one of "
                         f"{known!r} (agents/data/worlds/)")
    return _folder() / name


def project_world_name(state: Mapping[str, Any]) -> str:
    """The world file a project state names (Pharmacy World when it names none)."""
    return state.get("world") or DEFAULT_WORLD


class ProjectWorld:
    """One shipped world, as the workbench's stages use it; each part made when first used."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.path = world_path(name)
        self.is_pharmacy = is_default_world(self.path)
        """Pharmacy World: its agents are judged against its hand-made corpus and mapping,
        and its events may be matched by the word-vector matcher."""

    @cached_property
    def tables(self):
        """The world compiled (:func:`agents.story_learning.pipeline.learning_world`)."""
        # the pipeline's world, built when a project of this world is first derived
        from agents.story_learning.pipeline import learning_world

        return learning_world(None if self.is_pharmacy else self.path)[0]

    @property
    def world(self):
        """The :class:`~agents.world.World` (its rules on its grid)."""
        return self.tables.world

    @property
    def title(self) -> str:
        """``Pharmacy World``, ``Restaurant World``."""
        return self.world.name

    @cached_property
    def words(self):
        """The sentences its events are grounded in (:func:`~agents.story_learning.grounding.load_words`)."""
        # the grounding's tables, built when first grounded
        from agents.story_learning.grounding import load_words

        return load_words(self.world)

    @cached_property
    def needs(self):
        """What each action needs and gives (:class:`~agents.story_learning.world_needs.WorldNeeds`)."""
        # the matcher's knowledge of the world, built when first matched
        from agents.story_learning.world_needs import WorldNeeds

        return WorldNeeds(self.tables)

    @cached_property
    def triggers(self):
        """:func:`agents.product.world_triggers` of the world."""
        # the solver's tables, built at the first verdict
        from agents.product import world_triggers

        return world_triggers(self.tables)

    @cached_property
    def judge(self):
        """Pharmacy World's shipped scenario (its full tree and hand-made mapping judge every
        agent); None for another world, whose agents are judged as ``quixote stories learn``
        judges them (:func:`agents.story_learning.agent_check.policy_checks`)."""
        # the shipped scenario, built at the first verdict
        from agents.scenario import Scenario

        return Scenario() if self.is_pharmacy else None

    @cached_property
    def codes(self) -> TriggerCodes:
        """How the world numbers its triggers."""
        return TriggerCodes.of(self.world)

    @cached_property
    def labels(self) -> dict[str, tuple[int, ...]]:
        """Every label an event may map to -> its triggers: the world's actions (no moves),
        then the outcomes of its uncertain actions (``examination succeeds``)."""
        world, codes = self.world, self.codes
        moves = frozenset(world.move_actions)
        out = {label: tuple(triggers) for label, triggers in action_label_triggers(world).items()
               if not any(codes.split(t)[0] in moves for t in triggers)}
        for action in sorted(world.uncertain_actions):
            for slot in (0, 1):
                trigger = codes.outcome(action, slot)
                out.setdefault(trigger_name(trigger, world), (trigger,))
        return out

    def label_of(self, trigger: int) -> str:
        """The label a choice names ``trigger`` by."""
        for label, triggers in self.labels.items():
            if trigger in triggers:
                return label
        return trigger_name(trigger, self.world)

    def mapping(self, triggers: Mapping[str, tuple[Trigger, ...]],
                removed: tuple[str, ...] = ()) -> EventMapping:
        """An :class:`EventMapping` of this world."""
        entering = frozenset(i for i, a in enumerate(self.world.rules.actions)
                             if a.kind == "enter")
        return EventMapping(dict(triggers), tuple(removed), self.codes, entering)
