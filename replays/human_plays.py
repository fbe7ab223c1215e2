"""People's play-throughs of a world as replays, and the folder that holds them.

A person's play becomes a replay in the ordinary format (version 1): its ``agent`` is
``person-<id>``, where ``<id>`` is the first 16 hex digits of the participant's pseudonym
(a keyed hash; never the raw id), ``seed`` and ``policy_hash`` are null, each step's story
events come from the scenario's mapping (the hand-made one for Pharmacy World) and its
reward from Quixote's story reward (the scripted human is scored the same way), so a play
and an agent's rollout read alike. A play of another world than Pharmacy World records its
world file (``metadata.world``), as every replay of that world does. Like every replay it is
re-simulated when loaded.

A plays folder (``quixote humans --out DIR``) holds one replay per play and ``plays.json``:
``{"format": "quixote-plays", "version": 1, "plays": [{"file", "sha256", "player",
"condition", "outcome", "steps", "fastest_step_seconds", "too_fast"}, ...]}``
(``too_fast``: a step came sooner than a person acts, by the study server's clock; an index
without it, from before, has none), and for a player with a PROLIFIC_PID
``"prolific_attempts"``: how many sessions that Prolific ID started (more than 1: a play
from a repeated Prolific ID). :func:`load_plays` reads it back, checking every file's
hash and re-simulating every replay; the errand sequences are read off the replays, not off
the index. A play too fast is no person's: the data-driven human agent
(:func:`played_sequences`) leaves it out unless asked.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from agents.conditions import parse_condition
from agents.errands import errand_sequence, most_common_sequence, simulate_labels
from agents.rollout import RolloutStep, judge_steps, translate
from agents.scenario import Scenario
from agents.world_tables import SUCCESS
from replays.recording import replay_from_rollout
from replays.replay_format import loads_replay, replay_bytes

__all__ = [
    "PLAYS_FORMAT",
    "PLAYS_INDEX",
    "HumanPlay",
    "PlayedRollout",
    "load_plays",
    "person_agent",
    "played_sequences",
    "replay_of_play",
    "write_plays",
]

PLAYS_FORMAT = "quixote-plays"
PLAYS_INDEX = "plays.json"
PERSON_PREFIX = "person-"


def person_agent(pseudonym: str) -> str:
    """The replay's agent for a player: ``person-`` and 16 hex digits of the pseudonym."""
    if not isinstance(pseudonym, str) or len(pseudonym) < 16:
        raise ValueError(f"pseudonym {pseudonym!r} is too short; expected a keyed hash of at "
                         "least 16 hex digits")
    return PERSON_PREFIX + pseudonym[:16].lower()


@dataclass(frozen=True)
class PlayedRollout:
    """A play in the shape :func:`replays.recording.replay_from_rollout` records."""

    agent: str
    condition: str
    steps: tuple[RolloutStep, ...]
    events: tuple[str, ...]
    acceptable: bool
    total_return: float


def replay_of_play(labels: Sequence[str], condition: str, agent: str,
                   scenario: Scenario | None = None,
                   created_at: str | None = None) -> dict[str, Any]:
    """The validated replay of a play (its full action labels, in order)."""
    scenario = scenario or Scenario()
    condition = parse_condition(condition)
    mdp = scenario.story_mdp
    p = 0
    steps = []
    for before, action, after, full in simulate_labels(scenario.world_map, condition, labels):
        examination = None
        slot = SUCCESS
        if mdp.examination[p, action]:
            slot = scenario.world_map.forced_outcome(condition, before, action)
            examination = "success" if slot == SUCCESS else "failure"
        if mdp.mask[p, action]:
            reward = float(mdp.reward[p, action, slot])
            p = int(mdp.next_state[p, action, slot])
        else:  # changed nothing: the step costs a step, as every step that advances no story
            reward = -1.0
        events = translate(scenario.mapping, before, action, scenario.world_map,
                           examination) if after != before else ()
        steps.append(RolloutStep(before, action, full, after, events, reward, examination))
    steps, acceptable, _ = judge_steps(tuple(steps), scenario.tree, scenario.mapping,
                                       scenario.world_map)
    terminated = bool(mdp.terminal[p])
    played = PlayedRollout(agent, condition.label, steps, tuple(e for s in steps for e in s.events),
                           acceptable and terminated, sum(s.reward for s in steps))
    return replay_from_rollout(played, scenario.world_map, seed=None, policy_hash=None,
                               created_at=created_at)


@dataclass(frozen=True)
class HumanPlay:
    """One play read back from a plays folder."""

    player: str
    """The replay's agent, ``person-<id>``."""
    condition: str
    labels: tuple[str, ...]
    errands: tuple[str, ...]
    home: bool
    """Whether it ended at the world's goal (Pharmacy World's: home with drugs)."""
    outcome: str
    """``home``, ``step_limit`` or ``gave_up``."""
    too_fast: bool = False
    """A step came sooner than a person acts (the index's ``too_fast``)."""
    world: str = "Pharmacy World"
    """The name of the world played."""


def write_plays(items: Iterable[tuple[dict[str, Any], str, dict[str, Any]]],
                out_dir: str | Path) -> dict:
    """Write each ``(replay, outcome, pace)`` and ``plays.json`` into ``out_dir``; the index.
    ``pace`` holds ``fastest_step_seconds`` and ``too_fast``, and may hold
    ``prolific_attempts`` (None: left out), copied into the index."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    entries = []
    for replay, outcome, pace in items:
        metadata = replay["metadata"]
        name = f"{metadata['agent']}-{metadata['condition']}.json"
        data = replay_bytes(replay)
        (out_dir / name).write_bytes(data)
        entries.append({"file": name, "sha256": hashlib.sha256(data).hexdigest(),
                        "player": metadata["agent"], "condition": metadata["condition"],
                        "outcome": outcome, "steps": replay["summary"]["steps"],
                        "fastest_step_seconds": pace["fastest_step_seconds"],
                        "too_fast": bool(pace["too_fast"]),
                        **({"prolific_attempts": pace["prolific_attempts"]}
                           if pace.get("prolific_attempts") is not None else {})})
    index = {"format": PLAYS_FORMAT, "version": 1, "plays": entries}
    (out_dir / PLAYS_INDEX).write_text(json.dumps(index, indent=1) + "\n", encoding="utf-8")
    return index


def load_plays(folder: str | Path) -> list[HumanPlay]:
    """Every play of a plays folder, each replay's hash checked and the replay re-simulated."""
    folder = Path(folder)
    index_path = folder / PLAYS_INDEX if folder.is_dir() else folder
    if not index_path.is_file():
        raise FileNotFoundError(f"{str(folder)!r} has no {PLAYS_INDEX}; make one with "
                                "`quixote humans --db URL --out DIR`")
    try:
        index = json.loads(index_path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as error:
        raise ValueError(f"{index_path}: not JSON ({error.msg}, line {error.lineno})") from None
    if not isinstance(index, dict) or index.get("format") != PLAYS_FORMAT:
        raise ValueError(f"{index_path}: format {index.get('format') if isinstance(index, dict) else index!r} "
                         f"is not {PLAYS_FORMAT!r}")
    plays = []
    for entry in index["plays"]:
        path = index_path.parent / entry["file"]
        if path.resolve().parent != index_path.parent.resolve():
            raise ValueError(f"{index_path}: file {entry['file']!r} is outside the folder")
        data = path.read_bytes()
        if hashlib.sha256(data).hexdigest() != entry["sha256"]:
            raise ValueError(f"{path}: its sha256 differs from {PLAYS_INDEX}'s; the file "
                             "changed after it was exported")
        replay = loads_replay(data, path)
        metadata = replay["metadata"]
        if not metadata["agent"].startswith(PERSON_PREFIX):
            raise ValueError(f"{path}: agent {metadata['agent']!r} is no person's play")
        labels = tuple(r["action"] for r in replay["steps"][1:])
        world = _world_of(replay)
        steps = simulate_labels(world, metadata["condition"], labels)
        home = bool(steps) and world.is_terminal(steps[-1][2])
        plays.append(HumanPlay(metadata["agent"], metadata["condition"], labels,
                               errand_sequence(world, metadata["condition"], labels),
                               home, entry.get("outcome", "home" if home else "gave_up"),
                               bool(entry.get("too_fast", False)), world.name))
    return plays


def _world_of(replay: dict[str, Any]):
    from replays.resimulation import replay_world

    return replay_world(replay)


def played_sequences(plays: Iterable[HumanPlay],
                     include_too_fast: bool = False) -> dict[str, tuple[str, ...]]:
    """Per condition, the most common errand sequence of the plays that got home (a play too
    fast for a person left out unless ``include_too_fast``)."""
    by_condition: dict[str, list[tuple[str, ...]]] = {}
    for play in plays:
        if play.home and (include_too_fast or not play.too_fast):
            by_condition.setdefault(play.condition, []).append(play.errands)
    return {condition: most_common_sequence(sequences)
            for condition, sequences in sorted(by_condition.items())}
