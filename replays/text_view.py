"""A replay as text, for ``quixote replays --show FILE``: step, action, events, inventory."""

from __future__ import annotations

from typing import Any

from agents.conditions import parse_condition
from replays.captions import action_caption

__all__ = ["replay_text"]

_STORY_NOTE = ("the story reward; it pays for the events of a failed examination, so C2 and "
               "C3 returns exceed C1's")
RETURN_NOTES = {
    "quixote": _STORY_NOTE,
    "human": _STORY_NOTE,
    "human-played": _STORY_NOTE,
    "locality": "the story reward less a cost for starting an errand while another is "
                "unfinished; C2 and C3 returns exceed C1's",
    "baseline": "the naive reward: +10 on coming home with drugs, -1 every other step",
}
"""What the ``return`` of each agent's replay is measured in (a person's play: the story
reward, like the scripted human's)."""


def _inventory(record: dict[str, Any], world=None) -> str:
    inventory = record["inventory"]
    if world is not None:  # another world: its items as its file shows them
        held = []
        for variable in world.rules.variables:
            value = inventory.get(variable.name)
            if variable.item and value:
                shown = variable.shown or variable.name
                held.append(shown.replace("{kind}", value) if isinstance(value, str) else shown)
        return ", ".join(held) or "nothing"
    held = [name for name in ("money", "prescription") if inventory[name]]
    if inventory["drug"]:
        held.append(f"{inventory['drug']} drugs")
    return ", ".join(held) or "nothing"


def _where(record: dict[str, Any]) -> str:
    return f"in {record['inside']}" if record["inside"] else f"({record['x']}, {record['y']})"


def replay_text(replay: dict[str, Any]) -> str:
    """The whole replay as a table of steps, with its metadata above and summary below."""
    metadata, summary = replay["metadata"], replay["summary"]
    condition = parse_condition(metadata["condition"])
    world = None
    description = condition.description
    if "world" in metadata:
        from replays.resimulation import replay_world

        world = replay_world(replay)
        description = f"{world.name}: {world.condition_description(condition)}"
    seed = "none (scripted)" if metadata["seed"] is None else metadata["seed"]
    policy = metadata["policy_hash"] or "none (scripted)"
    lines = [
        f"Replay of the {metadata['agent']} agent, condition {condition.label} "
        f"({description}); seed {seed}",
        f"policy {policy}; map sha256 {metadata['map']['sha256'][:16]}...; "
        f"quixote-study {metadata['package_version']}; created {metadata['created_at']}",
        "",
        f"{'step':>4}  {'action':<42} {'where':<20} {'events':<38} inventory",
    ]
    for record in replay["steps"]:
        action = "(start)" if record["action"] is None else action_caption(record, world)
        events = ", ".join(record["events"]) or "-"
        lines.append(f"{record['t']:>4}  {action:<42} {_where(record):<20} {events:<38} "
                     f"{_inventory(record, world)}")
    lines += [
        "",
        f"steps: {summary['steps']}",
        f"acceptable: {'yes' if summary['acceptable'] else 'no'}",
        f"return: {summary['return']:g} ({RETURN_NOTES.get(metadata['agent'], _STORY_NOTE)})",
        f"events: {' > '.join(summary['events']) or '(none)'}",
    ]
    return "\n".join(lines) + "\n"
