"""The replay file: round trips, and every kind of corrupted file refused where it is wrong."""

from __future__ import annotations

import copy
import json

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from agents.conditions import Condition
from agents.env import PharmacyWorldEnv
from agents.rules import Action
from replays import InvalidReplayError, load_replay, validate_replay, write_replay
from replays.recording import replay_from_rollout
from replays.replay_format import map_record
from replays.resimulation import parse_action_label

CREATED_AT = "2026-01-02T03:04:05Z"


def _write_json(path, replay):
    path.write_text(json.dumps(replay), encoding="utf-8")
    return path


def test_round_trip_is_equal(tmp_path, quixote_c1_replay, stealing_replay):
    for replay in (quixote_c1_replay, stealing_replay):
        path = write_replay(replay, tmp_path / "replay.json")
        loaded = load_replay(path)
        assert loaded == replay
        assert json.loads(path.read_text()) == replay


def test_the_recorded_steps_are_the_rollout(quixote_c1_rollout, quixote_c1_replay):
    steps = quixote_c1_replay["steps"]
    assert len(steps) == len(quixote_c1_rollout.steps) + 1
    for record, step in zip(steps[1:], quixote_c1_rollout.steps, strict=True):
        state = step.next_state
        assert (record["x"], record["y"]) == (state.x, state.y)
        assert record["action"] == step.label and record["reward"] == step.reward
        assert record["inventory"]["money"] == state.money
    summary = quixote_c1_replay["summary"]
    assert summary["return"] == sum(s.reward for s in quixote_c1_rollout.steps) == -24.0
    assert summary["steps"] == 35 and summary["acceptable"] is True
    assert quixote_c1_replay["metadata"]["map"] == map_record(quixote_c1_replay["metadata"]["map"]["text"])


def _refused(replay, tmp_path, step, field, words):
    path = _write_json(tmp_path / "bad.json", replay)
    with pytest.raises(InvalidReplayError) as caught:
        load_replay(path)
    error = caught.value
    assert (error.step, error.field) == (step, field), str(error)
    message = str(error)
    assert str(path) in message
    if step is not None:
        assert f"step {step}, field {field!r}" in message
    for word in words:
        assert word in message, message
    return message


def _step_of(replay, label, occurrence=0):
    found = [r["t"] for r in replay["steps"] if r["action"] == label]
    return found[occurrence]


def test_wrong_version_and_format(tmp_path, quixote_c1_replay):
    bad = copy.deepcopy(quixote_c1_replay)
    bad["version"] = 2
    _refused(bad, tmp_path, None, "version", ["version 2 is not supported", "expected 1"])
    bad = copy.deepcopy(quixote_c1_replay)
    bad["format"] = "quixote-policy"
    _refused(bad, tmp_path, None, "format", ["'quixote-policy'"])


def test_missing_fields(tmp_path, quixote_c1_replay):
    bad = copy.deepcopy(quixote_c1_replay)
    del bad["steps"][4]["inventory"]
    _refused(bad, tmp_path, 4, "inventory", ["'inventory' is a required property"])
    bad = copy.deepcopy(quixote_c1_replay)
    del bad["metadata"]["policy_hash"]
    _refused(bad, tmp_path, None, "metadata.policy_hash", ["required"])
    bad = copy.deepcopy(quixote_c1_replay)
    del bad["summary"]["acceptable"]
    _refused(bad, tmp_path, None, "summary.acceptable", ["required"])
    bad = copy.deepcopy(quixote_c1_replay)
    bad["steps"][2]["inventory"]["drug"] = "aspirin"
    _refused(bad, tmp_path, 2, "inventory.drug", ["'aspirin'"])


def test_a_move_through_a_wall(tmp_path, quixote_c1_replay):
    # Redraw the map with a wall on (0, 1), the cell the agent walks through to the Clinic.
    bad = copy.deepcopy(quixote_c1_replay)
    rows = bad["metadata"]["map"]["text"].split("\n")
    grid_rows = [i for i, row in enumerate(rows) if row and not row.startswith("# ")]
    second = grid_rows[1]
    rows[second] = "#" + rows[second][1:]
    bad["metadata"]["map"] = map_record("\n".join(rows))
    assert (bad["steps"][3]["x"], bad["steps"][3]["y"]) == (0, 1)
    _refused(bad, tmp_path, 3, "y", ["the file says 1 but re-simulation gives 2",
                                     "'Move north' at (0, 2)"])


def test_a_teleport_and_an_item_from_nowhere(tmp_path, quixote_c1_replay):
    bad = copy.deepcopy(quixote_c1_replay)
    bad["steps"][10]["x"] += 2
    _refused(bad, tmp_path, 10, "x", ["the file says"])
    bad = copy.deepcopy(quixote_c1_replay)
    t = _step_of(bad, "Go inside Bank")
    bad["steps"][t]["inventory"]["money"] = True  # money before withdrawing it
    _refused(bad, tmp_path, t, "inventory.money", ["the file says True but re-simulation "
                                                   "gives False"])
    bad = copy.deepcopy(quixote_c1_replay)
    t = _step_of(bad, "Purchase strong drugs")
    bad["steps"][t]["inventory"]["drug"] = "weak"
    _refused(bad, tmp_path, t, "inventory.drug", ["'weak'", "'strong'"])


def test_impossible_labels_and_outcomes(tmp_path, quixote_c1_replay):
    bad = copy.deepcopy(quixote_c1_replay)
    t = _step_of(bad, "Go inside Clinic")
    bad["steps"][t]["action"] = "Go inside Bank"
    bad["steps"][t]["inside"] = "Bank"
    _refused(bad, tmp_path, t, "action", ["'Go inside Bank' is impossible at (0, 0)",
                                          "'Go inside Clinic'"])
    bad = copy.deepcopy(quixote_c1_replay)
    bad["steps"][5]["action"] = "Fly north"
    _refused(bad, tmp_path, 5, "action", ["unknown action label 'Fly north'"])
    bad = copy.deepcopy(quixote_c1_replay)
    t = _step_of(bad, "Get examined")
    bad["steps"][t]["examination"] = "failure"
    _refused(bad, tmp_path, t, "examination", ["condition C1 forces 'success'"])
    bad = copy.deepcopy(quixote_c1_replay)
    bad["steps"][2]["examination"] = "success"
    _refused(bad, tmp_path, 2, "examination", ["no examination"])


def test_time_start_and_summary_faults(tmp_path, quixote_c1_replay):
    bad = copy.deepcopy(quixote_c1_replay)
    bad["steps"][6]["t"] = 7
    _refused(bad, tmp_path, 6, "t", ["expected 6"])
    bad = copy.deepcopy(quixote_c1_replay)
    bad["steps"][0]["inside"] = None
    _refused(bad, tmp_path, 0, "inside", ["the start is inside the House"])
    bad = copy.deepcopy(quixote_c1_replay)
    bad["steps"].append({**bad["steps"][-1], "t": len(bad["steps"]), "action": "Go outside House"})
    _refused(bad, tmp_path, len(bad["steps"]) - 1, "action", ["the episode ended"])
    bad = copy.deepcopy(quixote_c1_replay)
    bad["summary"]["return"] += 1.0
    _refused(bad, tmp_path, None, "summary.return", ["sum to -24.0"])
    bad = copy.deepcopy(quixote_c1_replay)
    bad["summary"]["events"] = bad["summary"]["events"][:-1]
    _refused(bad, tmp_path, None, "summary.events", ["differ"])
    bad = copy.deepcopy(quixote_c1_replay)
    bad["metadata"]["map"]["sha256"] = "0" * 64
    _refused(bad, tmp_path, None, "metadata.map.sha256", ["does not match"])


def test_stealing_cannot_be_acceptable_and_broken_json(tmp_path, stealing_replay):
    bad = copy.deepcopy(stealing_replay)
    bad["summary"]["acceptable"] = True
    _refused(bad, tmp_path, None, "summary.acceptable", ["'Pick up strong drugs'"])
    broken = tmp_path / "broken.json"
    broken.write_text('{"format": "quixote-replay", ', encoding="utf-8")
    with pytest.raises(ValueError, match=r"broken.json: not JSON \(line 1"):
        load_replay(broken)


def test_every_label_parses_back():
    from agents.rules import action_label
    from agents.world_map import Building

    for action in Action:
        assert parse_action_label(action_label(action)) == (action, None)
        if action in (Action.GO_INSIDE, Action.GO_OUTSIDE):
            for building in Building:
                assert parse_action_label(action_label(action, building)) == (action, building)


def _random_plan(world, condition, choices):
    """Among the available actions, take choice number ``c % available`` at each step."""
    env = PharmacyWorldEnv(world, condition=condition)
    _, info = env.reset(seed=0)
    plan = []
    for choice in choices:
        available = [a for a in Action if info["action_mask"][a]]
        plan.append(available[choice % len(available)])
        _, _, terminated, _, info = env.step(int(plan[-1]))
        if terminated:
            break
    return plan


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(condition=st.sampled_from(list(Condition)),
       choices=st.lists(st.integers(0, 15), min_size=1, max_size=60),
       data=st.data())
def test_any_walk_round_trips_and_any_shifted_position_is_caught(world, walker, condition,
                                                                 choices, data):
    rollout = walker("baseline", condition, _random_plan(world, condition, choices))
    replay = replay_from_rollout(rollout, world, seed=1, policy_hash=None, created_at=CREATED_AT)
    assert validate_replay(json.loads(json.dumps(replay))) == replay
    t = data.draw(st.integers(0, len(replay["steps"]) - 1))
    field = data.draw(st.sampled_from(["x", "y"]))
    bad = copy.deepcopy(replay)
    bad["steps"][t][field] += 1
    with pytest.raises(InvalidReplayError) as caught:
        validate_replay(bad)
    assert (caught.value.step, caught.value.field) == (t, field)
