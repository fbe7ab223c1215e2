"""The participant view: exactly the agreed shape, and nothing that gives the agent away."""

from __future__ import annotations

import json

import jsonschema
import pytest

from replays import participant_view, read_schema


def _all_keys_and_strings(value, keys, strings):
    if isinstance(value, dict):
        for key, inner in value.items():
            keys.add(key)
            _all_keys_and_strings(inner, keys, strings)
    elif isinstance(value, list):
        for inner in value:
            _all_keys_and_strings(inner, keys, strings)
    elif isinstance(value, str):
        strings.add(value)
    return keys, strings


def test_shape_matches_the_schema_and_the_steps(quixote_c1_replay, world):
    view = participant_view(quixote_c1_replay)
    jsonschema.validate(view, read_schema("participant-replay.schema.json"))
    assert view["format"] == "participant-replay" and view["version"] == 1
    assert view["map"]["width"] == world.width == 8 and view["map"]["height"] == 8
    assert view["map"]["walls"] == [list(cell) for cell in sorted(world.walls)]
    assert {b["name"]: (b["x"], b["y"]) for b in view["map"]["buildings"]} == {
        "House": (0, 3), "Clinic": (0, 0), "Bank": (5, 0), "Doctor's office": (7, 7),
        "Pharmacy": (5, 6)}
    steps = view["steps"]
    # 22 moves (3 north, 5 east, 6 south, 5 west, 3 north) and SPEC's 13 other actions.
    assert len(steps) == len(quixote_c1_replay["steps"]) == 1 + 22 + 13
    assert steps[0] == {"x": 0, "y": 3, "inside": "House", "caption": None,
                        "inventory": {"money": False, "prescription": False, "drug": None}}
    assert [s["caption"] for s in steps[1:]] == [r["action"] for r in quixote_c1_replay["steps"][1:]]
    assert steps[-1]["inside"] == "House" and steps[-1]["inventory"]["drug"] == "strong"
    assert {tuple(sorted(s)) for s in steps} == {("caption", "inside", "inventory", "x", "y")}


def test_nothing_identifying_leaks(quixote_c1_replay, stealing_replay):
    for replay in (quixote_c1_replay, stealing_replay):
        view = participant_view(replay)
        keys, strings = _all_keys_and_strings(view, set(), set())
        assert keys == {"format", "version", "map", "width", "height", "walls", "buildings",
                        "name", "x", "y", "steps", "inside", "inventory", "money",
                        "prescription", "drug", "caption"}
        metadata = replay["metadata"]
        secrets = {metadata["agent"], metadata["condition"], metadata["policy_hash"],
                   metadata["created_at"], metadata["map"]["sha256"], *replay["summary"]["events"]}
        assert not secrets & strings
        text = json.dumps(view)
        for word in ("quixote\"", "baseline", "human", "C1", "C3", "seed", "reward", "event",
                     "return", "acceptable", "policy", "examination", "success", "failure",
                     "request\"", ".json", "Leave House", "Receive Prescription"):
            assert word not in text, word
        assert not any(isinstance(v, float) for v in _numbers(view))


def _numbers(value):
    if isinstance(value, dict):
        for inner in value.values():
            yield from _numbers(inner)
    elif isinstance(value, list):
        for inner in value:
            yield from _numbers(inner)
    elif isinstance(value, int | float) and not isinstance(value, bool):
        yield value


def test_a_corrupt_replay_gets_no_view(quixote_c1_replay):
    quixote_c1_replay["steps"][3]["x"] = 5
    with pytest.raises(ValueError, match=r"step 3, field 'x'"):
        participant_view(quixote_c1_replay)
