"""What people did when they played a world, per condition.

For each condition: how many plays, how they ended (home, step limit, given up), the
distinct errand sequences (non-move actions that changed the world, :mod:`agents.errands`)
with their counts, how many players stole (took one of the world's shortcuts, Pharmacy
World's ``Pick up ...``, and it changed something),
and how many wandered: took more steps than the shortest walk of their own errand sequence
(:func:`agents.errands.walk_errands`), with the mean of those extra steps.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from typing import Any

from agents.errands import walk_errands
from agents.rules import as_world
from agents.world import World
from agents.world_map import WorldMap

__all__ = ["extra_steps", "summarise_plays", "summary_text"]


def extra_steps(world: World | WorldMap, condition: str, labels: tuple[str, ...],
                errands: tuple[str, ...]) -> int:
    """Steps a play took above the shortest walk of its own errand sequence."""
    return len(labels) - len(walk_errands(world, condition, errands))


def summarise_plays(plays: Iterable, world: World | WorldMap) -> dict[str, Any]:
    """``{condition: {...}}`` for plays with ``condition``, ``labels``, ``errands``,
    ``outcome`` (:class:`replays.human_plays.HumanPlay`) in ``world`` (a map: Pharmacy
    World on it)."""
    world = as_world(world)
    summary: dict[str, Any] = {}
    for play in plays:
        entry = summary.setdefault(play.condition, {
            "plays": 0, "home": 0, "step_limit": 0, "gave_up": 0, "stole": 0, "wandered": 0,
            "extra_steps": [], "sequences": Counter()})
        entry["plays"] += 1
        entry[play.outcome] += 1
        if any(world.parse_label(e)[0] in world.shortcut_actions for e in play.errands):
            entry["stole"] += 1
        extra = extra_steps(world, play.condition, play.labels, play.errands)
        entry["wandered"] += extra > 0
        entry["extra_steps"].append(extra)
        entry["sequences"][play.errands] += 1
    for entry in summary.values():
        extras = entry.pop("extra_steps")
        entry["mean_extra_steps"] = sum(extras) / len(extras)
        counts = entry.pop("sequences")
        entry["sequences"] = [{"errands": list(s), "count": n}
                              for s, n in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))]
    return dict(sorted(summary.items()))


def summary_text(summary: dict[str, Any]) -> str:
    """The summary as lines for people."""
    lines = []
    for condition, entry in summary.items():
        lines.append(f"{condition}: {entry['plays']} plays: {entry['home']} home, "
                     f"{entry['step_limit']} at the step limit, {entry['gave_up']} gave up; "
                     f"{entry['stole']} stole; {entry['wandered']} wandered "
                     f"(mean {entry['mean_extra_steps']:.1f} steps above the shortest path)")
        for sequence in entry["sequences"]:
            lines.append(f"  {sequence['count']:>3} x {' > '.join(sequence['errands']) or '(none)'}")
    return "\n".join(lines) + ("\n" if lines else "no finished plays\n")
