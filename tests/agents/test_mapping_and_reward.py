"""The event-to-action mapping and the story reward rule, and their compiled tables."""

from __future__ import annotations

import numpy as np
import pytest

from agents.mapping import (
    OUTCOME_FAILURE,
    OUTCOME_SUCCESS,
    action_trigger,
    load_mapping,
    trigger_name,
)
from agents.product import world_triggers
from agents.reward import StoryReward, advance_story, node_triggers
from agents.rules import Action
from agents.tree import TrajectoryTree
from agents.world_map import Building

CLINIC_EXAM = action_trigger(Action.GET_EXAMINED, Building.CLINIC)
DOCTOR_EXAM = action_trigger(Action.GET_EXAMINED, Building.DOCTORS_OFFICE)


def test_hand_made_mapping():
    mapping = load_mapping()
    assert len(mapping.events) == 16
    assert [trigger_name(t.trigger) for t in mapping.triggers["Get Examined"]] == [
        "Get examined @ Clinic", "Get examined @ Doctor's office"]
    assert mapping.events_of_trigger(OUTCOME_FAILURE) == ("Not Receive Prescription",)
    assert mapping.events_of_trigger(action_trigger(Action.GO_INSIDE, Building.BANK)) == (
        "Go To Bank",)
    assert mapping.events_of_trigger(action_trigger(Action.REQUEST_MONEY, Building.BANK)) == ()


@pytest.mark.parametrize(("line", "message"), [
    ('"Go Home" = { action = "Fly home" }', "unknown action label 'Fly home'"),
    ('"Go Home" = { action = "Get examined", at = ["Bank"] }', "does not exist in the Bank"),
    ('"Go Home" = { outcome = "maybe" }', "outcome 'maybe'"),
    ('"Go Home" = { action = "Move north" }', "moves are no story events"),
    ('"Go Home" = { }', "give exactly one of"),
])
def test_bad_mappings_are_refused(tmp_path, line, message):
    path = tmp_path / "m.toml"
    path.write_text("[events]\n" + line + "\n")
    with pytest.raises(ValueError, match=message):
        load_mapping(path)


def test_the_go_to_event_fixes_where_get_examined_happens():
    mapping = load_mapping()
    tree = TrajectoryTree.from_stories([
        ("Go To Clinic", "Get Examined", "Not Receive Prescription",
         "Go To Doctor's Office", "Get Examined")])
    triggers = node_triggers(tree, mapping)
    first = tree.follow(["Go To Clinic", "Get Examined"])
    second = tree.follow(["Go To Clinic", "Get Examined", "Not Receive Prescription",
                          "Go To Doctor's Office", "Get Examined"])
    assert [t.trigger for t in triggers[first]] == [CLINIC_EXAM]
    assert [t.trigger for t in triggers[second]] == [DOCTOR_EXAM]


def test_reward_rule():
    mapping = load_mapping()
    stories = [("Go To Clinic", "Get Examined", "Receive Prescription"),
               ("Go To Clinic", "Receive Prescription")]
    tree = TrajectoryTree.from_stories(stories)
    triggers = node_triggers(tree, mapping)
    reward = StoryReward(event_reward=10.0, step_reward=-1.0)
    clinic = tree.follow(["Go To Clinic"])
    # Both triggers of an examination advance: 10 x (importance 0.5 + importance 1.0).
    node, paid = advance_story(tree, triggers, clinic, (CLINIC_EXAM, OUTCOME_SUCCESS), reward)
    assert node == tree.follow(stories[0]) and paid == pytest.approx(15.0)
    # The exam is skipped when it is not a child; the outcome still advances.
    only = TrajectoryTree.from_stories([stories[1]])
    node, paid = advance_story(only, node_triggers(only, mapping), only.follow(["Go To Clinic"]),
                               (CLINIC_EXAM, OUTCOME_SUCCESS), reward)
    assert node == only.follow(stories[1]) and paid == pytest.approx(10.0)
    # Nothing advances: the step cost, and the node stays.
    assert advance_story(tree, triggers, clinic, (OUTCOME_FAILURE,), reward) == (clinic, -1.0)
    # Doctor's exam after Go To Clinic: not this story's place.
    assert advance_story(tree, triggers, clinic, (DOCTOR_EXAM,), reward) == (clinic, -1.0)


def test_product_tables_follow_the_rule_everywhere(scenario):
    mdp = scenario.story_mdp
    tree, world = scenario.tree, scenario.world
    triggers = node_triggers(tree, scenario.mapping)
    seq_ids, sequences = world_triggers(world)
    rng = np.random.default_rng(0)
    checked = 0
    for p in rng.choice(mdp.n_states, size=3000, replace=False):
        w, n = mdp.world_state[p], mdp.node[p]
        for a in np.flatnonzero(mdp.mask[p]):
            for o in range(2):
                node, paid = advance_story(tree, triggers, n, sequences[seq_ids[w, a, o]],
                                           scenario.story_reward)
                q = mdp.next_state[p, a, o]
                assert mdp.world_state[q] == world.next_state[w, a, o]
                assert mdp.node[q] == node and mdp.reward[p, a, o] == paid
                checked += 1
    assert checked > 10_000
    assert mdp.tree.n_nodes == 764 and mdp.n_states > 10 * world.n_states


def test_a_bad_mapping_is_refused_naming_the_file_the_line_and_the_field(tmp_path):
    path = tmp_path / "m.toml"
    path.write_text('[events]\n"Go To Bank" = { action = "Go inside Bank" }\n'
                    '"Go Home" = { outcome = "maybe" }\n')
    with pytest.raises(ValueError) as refused:
        load_mapping(path)
    assert str(refused.value) == (f"{path}: line 3: events.\"Go Home\": outcome 'maybe'; "
                                  "expected 'success' or 'failure'")
    path.write_text('[events]\n"Go Home" = [\n  { action = "Go inside House" },\n'
                    '  { outcome = "maybe" },\n]\n')
    with pytest.raises(ValueError) as refused:  # an element of a list, at its own line
        load_mapping(path)
    assert str(refused.value).startswith(f"{path}: line 4: events.\"Go Home\"[1]: ")
    path.write_text('[events]\nA = { action = "Go inside Bank" }\n[removed]\nevents = ["A"]\n')
    with pytest.raises(ValueError, match=r"m\.toml: line 4: removed\.events: event\(s\) \['A'\]"):
        load_mapping(path)
