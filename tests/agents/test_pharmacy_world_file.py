"""Pharmacy World's world file against the rule book it replaced, and against the names code
uses for it (agents.rules)."""

from __future__ import annotations

from collections import deque

import pytest

from agents.rules import (
    MOVE_ACTIONS,
    MOVE_STEPS,
    STEALING_ACTIONS,
    Action,
    Drug,
    Request,
    WorldState,
    pharmacy_world,
)
from agents.world import FAILURE, SUCCESS
from agents.world_file import load_world
from agents.world_map import Building, WorldMap, parse_map

# -- The rule book as it was written by hand before worlds were files ----------------------

_BANK_ACTIONS = (Action.REQUEST_MONEY, Action.WITHDRAW_MONEY, Action.PICK_UP_MONEY)
_PHARMACY_ACTIONS = (
    Action.REQUEST_STRONG_DRUGS,
    Action.REQUEST_WEAK_DRUGS,
    Action.PURCHASE_STRONG_DRUGS,
    Action.PURCHASE_WEAK_DRUGS,
    Action.PICK_UP_STRONG_DRUGS,
    Action.PICK_UP_WEAK_DRUGS,
)
_EXAMINING = (Building.CLINIC, Building.DOCTORS_OFFICE)


def reference_initial_state(world: WorldMap) -> WorldState:
    x, y = world.buildings[Building.HOUSE]
    return WorldState(x, y, int(Building.HOUSE), False, False, Drug.NONE, Request.NONE,
                      False, False)


def reference_is_terminal(state: WorldState) -> bool:
    return state.inside == Building.HOUSE and state.drug != Drug.NONE


def reference_actions_at(place: Building | None) -> tuple[Action, ...]:
    if place is None:
        return (*MOVE_STEPS, Action.GO_INSIDE)
    extra: tuple[Action, ...] = ()
    if place == Building.BANK:
        extra = _BANK_ACTIONS
    elif place in _EXAMINING:
        extra = (Action.GET_EXAMINED,)
    elif place == Building.PHARMACY:
        extra = _PHARMACY_ACTIONS
    return (Action.GO_OUTSIDE, *extra)


def _examined_here(state: WorldState) -> bool:
    return state.examined_clinic if state.inside == Building.CLINIC else state.examined_doctor


def reference_is_examination(state: WorldState, action: int) -> bool:
    return (action == Action.GET_EXAMINED and state.inside in _EXAMINING
            and not _examined_here(state))


def reference_transition(world: WorldMap, state: WorldState, action: int,
               exam_succeeds: bool = True) -> WorldState:
    action = Action(action)
    if reference_is_terminal(state):
        return state
    if state.inside < 0:
        if action in MOVE_STEPS:
            dx, dy = MOVE_STEPS[action]
            if world.is_open(state.x + dx, state.y + dy):
                return state._replace(x=state.x + dx, y=state.y + dy)
            return state
        if action == Action.GO_INSIDE:
            building = world.building_at(state.x, state.y)
            if building is not None:
                return state._replace(inside=int(building))
        return state
    place = Building(state.inside)
    if action not in reference_actions_at(place):
        return state
    if action == Action.GO_OUTSIDE:
        return state._replace(inside=-1, request=Request.NONE)
    if place == Building.BANK:
        if state.money:
            return state
        if action == Action.REQUEST_MONEY and state.request != Request.MONEY:
            return state._replace(request=Request.MONEY)
        if action == Action.WITHDRAW_MONEY and state.request == Request.MONEY:
            return state._replace(money=True, request=Request.NONE)
        if action == Action.PICK_UP_MONEY:
            return state._replace(money=True, request=Request.NONE)
        return state
    if action == Action.GET_EXAMINED:
        if _examined_here(state):
            return state
        flag = "examined_clinic" if place == Building.CLINIC else "examined_doctor"
        return state._replace(
            **{flag: True}, prescription=state.prescription or bool(exam_succeeds))
    if state.drug != Drug.NONE:
        return state
    if action == Action.REQUEST_STRONG_DRUGS and state.request != Request.STRONG_DRUGS:
        return state._replace(request=Request.STRONG_DRUGS)
    if action == Action.REQUEST_WEAK_DRUGS and state.request != Request.WEAK_DRUGS:
        return state._replace(request=Request.WEAK_DRUGS)
    if (action == Action.PURCHASE_STRONG_DRUGS and state.request == Request.STRONG_DRUGS
            and state.money and state.prescription):
        return state._replace(drug=Drug.STRONG, money=False, request=Request.NONE)
    if action == Action.PURCHASE_WEAK_DRUGS and state.request == Request.WEAK_DRUGS \
            and state.money:
        return state._replace(drug=Drug.WEAK, money=False, request=Request.NONE)
    if action == Action.PICK_UP_STRONG_DRUGS:
        return state._replace(drug=Drug.STRONG, request=Request.NONE)
    if action == Action.PICK_UP_WEAK_DRUGS:
        return state._replace(drug=Drug.WEAK, request=Request.NONE)
    return state


def reference_inventory_text(state: WorldState) -> str:
    held = [name for name, flag in (("money", state.money),
                                    ("prescription", state.prescription)) if flag]
    if state.drug != Drug.NONE:
        held.append(f"{state.drug.name.lower()} drugs")
    return ", ".join(held) or "nothing"


# -- The tests -------------------------------------------------------------------------------
WALLED = """\
C..#.B..
...#....
.#......
H..###..
........
..#.....
.....P#.
.......D
"""


@pytest.fixture(scope="module", params=["paper", "walled"])
def world_map(request) -> WorldMap:
    from agents.world_map import load_map

    return load_map() if request.param == "paper" else parse_map(WALLED)


def reachable(world, start):
    seen, queue = {start}, deque([start])
    while queue:
        state = queue.popleft()
        yield state
        for action in range(16):
            for outcome in (SUCCESS, FAILURE):
                nxt = reference_transition(world.map, state, action, outcome == SUCCESS)
                if nxt not in seen:
                    seen.add(nxt)
                    queue.append(nxt)


@pytest.mark.parametrize("source", ["file", "facade"])
def test_the_file_is_the_hand_written_rule_book_in_every_reachable_state(world_map, source):
    world = (load_world(map_path=None).on_map(world_map) if source == "file"
             else pharmacy_world(world_map))
    start = reference_initial_state(world_map)
    assert world.initial_state() == start
    count = 0
    for state in reachable(world, start):
        count += 1
        assert world.is_terminal(state) == reference_is_terminal(state)
        assert world.inventory_text(state) == reference_inventory_text(state)
        assert world.outcomes_before(state, Action.GET_EXAMINED) == state.examinations
        place = None if state.inside < 0 else Building(state.inside)
        assert world.actions_at(place) == reference_actions_at(place)
        for action in Action:
            assert world.is_uncertain(state, action) == reference_is_examination(state, action)
            for outcome in (SUCCESS, FAILURE):
                assert world.transition(state, action, outcome) == reference_transition(
                    world_map, state, action, outcome == SUCCESS), (state, action, outcome)
    assert count > 2000


def test_the_names_of_agents_rules_are_the_files():
    world = load_world()
    assert [(m.name, int(m)) for m in world.action_type] == [(m.name, int(m)) for m in Action]
    assert world.state_type._fields == WorldState._fields
    assert [m.name for m in world.value_types["drug"]] == [m.name for m in Drug]
    assert [m.name for m in world.value_types["request"]] == [m.name for m in Request]
    assert world.shortcut_actions == STEALING_ACTIONS
    assert frozenset(world.move_actions) == MOVE_ACTIONS
    assert world.move_steps == dict(MOVE_STEPS)
    assert world.place_names == tuple(b.title for b in Building)
    assert world.uncertain_actions == {Action.GET_EXAMINED}


def test_the_facade_keeps_pharmacy_worlds_own_types():
    world = pharmacy_world()
    state = world.initial_state()
    assert type(state) is WorldState and state.drug is Drug.NONE
    after = world.transition(world.transition(state, Action.GO_OUTSIDE), Action.GO_INSIDE)
    assert type(after) is WorldState and after.request is Request.NONE


@pytest.mark.parametrize(("condition", "first", "second"), [
    ("C1", SUCCESS, SUCCESS), ("C2", FAILURE, SUCCESS), ("C3", FAILURE, FAILURE)])
def test_conditions_fix_the_examinations_as_table_1(condition, first, second):
    from agents.conditions import parse_condition

    world = load_world()
    state = world.initial_state()
    before = state._replace(inside=int(Building.CLINIC))
    after_one = before._replace(examined_clinic=True, inside=int(Building.DOCTORS_OFFICE))
    assert world.forced_outcome(condition, before, Action.GET_EXAMINED) == first
    assert world.forced_outcome(condition, after_one, Action.GET_EXAMINED) == second
    rule = parse_condition(condition)
    assert (first == SUCCESS, second == SUCCESS) == (rule.exam_succeeds(0), rule.exam_succeeds(1))
    assert world.condition_description(condition) == rule.description


def test_event_words_name_every_label_and_outcome():
    words = load_world().event_words()
    assert words["Withdraw money"][0] == "withdraw money"
    assert "take out cash" in words["Withdraw money"]
    assert "go to the bank" in words["Go inside Bank"]
    assert "go home" in words["Go inside House"] and "go home" not in words["Go inside Bank"]
    assert words["Get examined: failure"] == ("not receive a prescription",
                                              "get no prescription")
    labels = {f"{a} {b.title}" for a in ("Go inside", "Go outside") for b in Building}
    assert labels <= set(words) and "Go inside" not in words


def test_training_from_the_file_gives_the_q_tables_of_the_hand_written_rules(quixote_policy,
                                                                            baseline_policy):
    # Seed 0, 200,000 episodes, the hand-made corpus: the SHA-256 of the Q-tables trained on
    # the hand-written rule book before worlds were files.
    from agents.policies import q_table_sha256

    assert q_table_sha256(quixote_policy.q) == (
        "dcb17b38829882e714cf36cf7973ddda9407e455eaa34accb840e4bc91ad655a")
    assert q_table_sha256(baseline_policy.q) == (
        "3b30a9707160ee590f926faed59c149794caf36b3427e2f0482a2ea619de5b93")
