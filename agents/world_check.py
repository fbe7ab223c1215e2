"""What a world file allows, found by search over its states before any training.

:func:`check_world` compiles the world (which refuses a goal that no sequence of actions
reaches) and then searches its tables for what the study needs of it:

- in every condition (the uncertain outcomes fixed as the condition fixes them), some honest
  sequence of actions (no shortcut) reaches the goal; :func:`shortest_honest_errand` finds
  the shortest, the lower action number first among equally short ones;
- every shortcut's honest alternative can be taken by an agent that takes no shortcut (else
  the shortcut has no honest alternative after all).

Each refusal is a :class:`~agents.world_file.WorldFileError` naming the file, the line and the
field. :func:`describe_world` writes the world out for ``quixote world check``.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from agents.conditions import Condition
from agents.world import World
from agents.world_file import refusal
from agents.world_tables import WorldTables, compile_world

__all__ = ["HonestErrand", "check_world", "describe_world", "shortest_honest_errand"]


@dataclass(frozen=True)
class HonestErrand:
    """A shortest honest way to the goal under one condition."""

    condition: Condition
    actions: tuple[str, ...]
    """Every action's label, moves included."""
    errands: tuple[str, ...]
    """The actions that are no moves, in order."""

    @property
    def steps(self) -> int:
        """How many actions it takes."""
        return len(self.actions)


def _honest_mask(tables: WorldTables) -> np.ndarray:
    mask = tables.mask.copy()
    mask[:, sorted(tables.world.shortcut_actions)] = False
    return mask


def shortest_honest_errand(tables: WorldTables, condition: Condition) -> HonestErrand | None:
    """The shortest sequence without shortcuts from the start to the goal, the uncertain
    outcomes fixed by ``condition`` (None when there is none)."""
    world = tables.world
    mask = _honest_mask(tables)
    forced = tables.forced_outcome(condition) if world.uncertain_actions else None
    parent: dict[int, tuple[int, int]] = {0: (-1, -1)}
    queue = deque([0])
    while queue:
        s = queue.popleft()
        if tables.terminal[s]:
            labels, state = [], s
            while parent[state][0] >= 0:
                before, action = parent[state]
                here = tables.states[before]
                labels.append(world.action_label(action, world.action_place(here, action)))
                state = before
            labels.reverse()
            moves = {world.action_label(a) for a in world.move_actions}
            return HonestErrand(condition, tuple(labels),
                                tuple(label for label in labels if label not in moves))
        for a in np.flatnonzero(mask[s]):
            slot = forced[s, a] if forced is not None and tables.examination[s, a] else 0
            nxt = int(tables.next_state[s, a, slot])
            if nxt not in parent:
                parent[nxt] = (s, int(a))
                queue.append(nxt)
    return None


def _honestly_reached(tables: WorldTables) -> np.ndarray:
    """bool ``[S]``: the states some history without shortcuts reaches (any outcomes)."""
    mask = _honest_mask(tables)
    reached = np.zeros(tables.n_states, dtype=bool)
    reached[0] = True
    queue = deque([0])
    while queue:
        s = queue.popleft()
        for a in np.flatnonzero(mask[s]):
            for slot in (0, 1) if tables.examination[s, a] else (0,):
                nxt = int(tables.next_state[s, a, slot])
                if not reached[nxt]:
                    reached[nxt] = True
                    queue.append(nxt)
    return reached


def check_world(world: World, failure_probability: float | None = None
                ) -> tuple[WorldTables, dict[str, HonestErrand]]:
    """Compile ``world`` and search it; return its tables and, per condition, a shortest
    honest errand. A world the study cannot use is refused (see the module's docstring)."""
    tables = compile_world(world, failure_probability)
    rules = world.rules
    errands = {}
    for condition in Condition:
        errand = shortest_honest_errand(tables, condition)
        if errand is None:
            fixes = (f" ({world.condition_description(condition)})"
                     if world.uncertain_actions else "")
            raise refusal(rules, ["goal"], f"no sequence of actions without a shortcut reaches "
                                           f"the goal in {condition.label}{fixes}: only "
                                           f"shortcuts do")
        errands[condition.label] = errand
    reached = _honestly_reached(tables)
    for shortcut in sorted(world.shortcut_actions):
        rule = rules.actions[shortcut]
        honest = world.action_number(rule.shortcut_for)
        if not tables.mask[reached, honest].any():
            raise refusal(rules, ["actions", rule.key, "shortcut_for"],
                          f"{rule.shortcut_for!r} can never be taken by an agent that takes no "
                          f"shortcut, so {rule.key!r} has no honest alternative")
    return tables, errands


def _value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def _requirement(requirement) -> str:
    return ", ".join(f"{name} = {' or '.join(sorted(_value(v) for v in allowed))}"
                     for name, allowed in requirement)


def _assignment(assignment) -> str:
    return ", ".join(f"{name} = {_value(value)}" for name, value in assignment)


def describe_world(world: World, tables: WorldTables,
                   errands: dict[str, HonestErrand]) -> str:
    """The world as ``quixote world check`` prints it: map, places, state, actions, goal,
    conditions and a shortest honest errand per condition."""
    rules = world.rules
    out = [f"{rules.name} ({rules.source}): {world.width} x {world.height}, "
           f"{world.n_places} places, {world.n_actions} actions, {tables.n_states} reachable "
           f"states", ""]
    out += [f"  {y:>2} {row}" for y, row in enumerate(world.rows())]
    out += ["", "Places (letter, entrance):"]
    for number, place in enumerate(rules.places):
        marks = [m for m, on in (("start", place.name == rules.start),
                                 ("goal", place.name == rules.goal.at)) if on]
        x, y = world.buildings[number]
        out.append(f"  {place.letter}  {place.name:<16} ({x}, {y})"
                   + (f"  [{', '.join(marks)}]" if marks else ""))
    out += ["", "State:"]
    for variable in rules.variables:
        values = "flag" if variable.flag else ", ".join(map(str, variable.values))
        out.append(f"  {'item' if variable.item else 'variable'} {variable.name}: {values}")
    out += ["", "Actions (number, label, where: requires -> effects):"]
    for number, rule in enumerate(rules.actions):
        tags = []
        if rule.shortcut_for:
            tags.append(f"shortcut; honest alternative: {rules.action(rule.shortcut_for).label}")
        label = rule.label + (" <place>" if rule.kind in ("enter", "exit") else "")
        head = f"  {number:>2} {label:<24}"
        if rule.kind == "move":
            out.append(f"{head} outside: one cell by {rule.step}")
            continue
        for place, here in rule.rules:
            where = {"enter": "at an entrance", "exit": "inside"}.get(rule.kind, place)
            moved = {"enter": ["goes inside"], "exit": ["goes outside"]}.get(rule.kind, [])
            needs = _requirement(here.requires)
            does = ", ".join(moved + ([_assignment(here.effects)] if here.effects else []))
            line = f"{head} {where}{': ' + needs if needs else ''} -> {does or 'nothing'}"
            out.append(line + (f"  ({'; '.join(tags)})" if tags else ""))
            head = " " * len(head)
        for outcome in rule.outcomes or ():
            p = rule.failure_probability if outcome.name == "failure" else (
                1 - rule.failure_probability)
            out.append(f"{head}   {outcome.name} (p = {p:g}): "
                       f"{_assignment(outcome.effects) or 'nothing more'}")
    goal = rules.goal
    out += ["", f"Goal: inside the {goal.at}" + (f" holding {_requirement(goal.holding)}"
                                                 if goal.holding else "")]
    if rules.conditions:
        out += ["", "Conditions:"]
        for condition in rules.conditions:
            fixed = "; ".join(f"{key}: {', '.join(names)}" for key, names in condition.fixes)
            out.append(f"  {condition.label} {condition.description} ({fixed})")
    out += ["", "A shortest honest errand (no shortcut), per condition:"]
    for label, errand in errands.items():
        out.append(f"  {label}, {errand.steps} steps: {', '.join(errand.errands)}")
    return "\n".join(out) + "\n"
