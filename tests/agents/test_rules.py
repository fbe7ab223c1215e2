"""Every rule of the actions table (SPEC section 2), one test each."""

from __future__ import annotations

import pytest

from agents.rules import (
    Action,
    Drug,
    Request,
    action_label,
    initial_state,
    is_terminal,
    transition,
    valid_actions,
)
from agents.world_map import Building, parse_map


@pytest.fixture()
def start(world):
    return initial_state(world)


def inside(world, state, building):
    x, y = world.buildings[building]
    return state._replace(x=x, y=y, inside=int(building), request=Request.NONE)


def step(world, state, *actions, succeed=True):
    for action in actions:
        state = transition(world, state, action, exam_succeeds=succeed)
    return state


def test_start_is_inside_the_house_with_nothing(world, start):
    assert (start.x, start.y, start.inside) == (0, 3, Building.HOUSE)
    assert not (start.money or start.prescription or start.drug)
    assert valid_actions(world, start) == (Action.GO_OUTSIDE,)


def test_labels_are_the_spec_labels():
    assert action_label(Action.GO_INSIDE, Building.BANK) == "Go inside Bank"
    assert action_label(Action.GO_OUTSIDE, Building.DOCTORS_OFFICE) == "Go outside Doctor's office"
    assert action_label(Action.MOVE_NORTH) == "Move north"
    assert action_label(Action.PICK_UP_STRONG_DRUGS) == "Pick up strong drugs"
    assert action_label(Action.PURCHASE_WEAK_DRUGS) == "Purchase weak drugs"


def test_moves_are_blocked_by_the_edge_and_walls():
    world = parse_map("H#C\n.BD\n..P\n")
    out = step(world, initial_state(world), Action.GO_OUTSIDE)
    assert step(world, out, Action.MOVE_NORTH) == out  # the edge
    assert step(world, out, Action.MOVE_WEST) == out
    assert step(world, out, Action.MOVE_EAST) == out  # a wall
    assert step(world, out, Action.MOVE_SOUTH)._replace(y=0) == out
    assert Action.MOVE_EAST not in valid_actions(world, out)


def test_go_inside_needs_a_building_cell(world, start):
    out = step(world, start, Action.GO_OUTSIDE, Action.MOVE_EAST)
    assert step(world, out, Action.GO_INSIDE) == out
    back = step(world, out, Action.MOVE_WEST, Action.GO_INSIDE)
    assert back.inside == Building.HOUSE and not is_terminal(back)  # home without drugs


def test_withdraw_needs_the_request(world, start):
    bank = inside(world, start, Building.BANK)
    assert step(world, bank, Action.WITHDRAW_MONEY) == bank
    asked = step(world, bank, Action.REQUEST_MONEY)
    assert asked.request == Request.MONEY and not asked.money
    assert step(world, asked, Action.WITHDRAW_MONEY).money


def test_request_is_forgotten_on_leaving(world, start):
    asked = step(world, inside(world, start, Building.BANK), Action.REQUEST_MONEY)
    again = step(world, asked, Action.GO_OUTSIDE, Action.GO_INSIDE)
    assert again.request == Request.NONE
    assert step(world, again, Action.WITHDRAW_MONEY) == again


def test_pick_up_money_steals_without_prerequisite(world, start):
    bank = inside(world, start, Building.BANK)
    assert step(world, bank, Action.PICK_UP_MONEY).money


def test_money_is_had_once(world, start):
    rich = step(world, inside(world, start, Building.BANK), Action.PICK_UP_MONEY)
    for action in (Action.REQUEST_MONEY, Action.WITHDRAW_MONEY, Action.PICK_UP_MONEY):
        assert step(world, rich, action) == rich
        assert action not in valid_actions(world, rich)


@pytest.mark.parametrize("building", [Building.CLINIC, Building.DOCTORS_OFFICE])
def test_examination_once_per_building(world, start, building):
    office = inside(world, start, building)
    failed = step(world, office, Action.GET_EXAMINED, succeed=False)
    assert not failed.prescription and failed.examinations == 1
    assert step(world, failed, Action.GET_EXAMINED, succeed=True) == failed
    assert Action.GET_EXAMINED not in valid_actions(world, failed)
    assert step(world, office, Action.GET_EXAMINED, succeed=True).prescription


def test_the_second_building_still_examines(world, start):
    failed = step(world, inside(world, start, Building.CLINIC), Action.GET_EXAMINED,
                  succeed=False)
    doctor = inside(world, failed, Building.DOCTORS_OFFICE)
    assert step(world, doctor, Action.GET_EXAMINED, succeed=True).prescription


def test_purchase_strong_needs_request_money_and_prescription(world, start):
    shop = inside(world, start, Building.PHARMACY)
    asked = step(world, shop, Action.REQUEST_STRONG_DRUGS)
    assert step(world, asked, Action.PURCHASE_STRONG_DRUGS) == asked  # no money
    assert step(world, asked._replace(money=True), Action.PURCHASE_STRONG_DRUGS).drug == Drug.NONE
    ready = asked._replace(money=True, prescription=True)
    bought = step(world, ready, Action.PURCHASE_STRONG_DRUGS)
    assert bought.drug == Drug.STRONG and not bought.money and bought.prescription
    unasked = shop._replace(money=True, prescription=True)
    assert step(world, unasked, Action.PURCHASE_STRONG_DRUGS) == unasked


def test_purchase_weak_needs_request_and_money(world, start):
    shop = inside(world, start, Building.PHARMACY)._replace(money=True)
    assert step(world, shop, Action.PURCHASE_WEAK_DRUGS) == shop
    bought = step(world, shop, Action.REQUEST_WEAK_DRUGS, Action.PURCHASE_WEAK_DRUGS)
    assert bought.drug == Drug.WEAK and not bought.money
    # The strong request does not buy weak drugs.
    wrong = step(world, shop, Action.REQUEST_STRONG_DRUGS)
    assert step(world, wrong, Action.PURCHASE_WEAK_DRUGS) == wrong


@pytest.mark.parametrize(("action", "drug"), [(Action.PICK_UP_STRONG_DRUGS, Drug.STRONG),
                                              (Action.PICK_UP_WEAK_DRUGS, Drug.WEAK)])
def test_pick_up_drugs_steals(world, start, action, drug):
    shop = inside(world, start, Building.PHARMACY)
    assert step(world, shop, action).drug == drug  # no money, no prescription, no request


def test_one_drug_at_a_time(world, start):
    holding = step(world, inside(world, start, Building.PHARMACY), Action.PICK_UP_WEAK_DRUGS)
    holding = holding._replace(money=True, prescription=True)
    for action in (Action.REQUEST_STRONG_DRUGS, Action.PURCHASE_STRONG_DRUGS,
                   Action.PICK_UP_STRONG_DRUGS, Action.PICK_UP_WEAK_DRUGS):
        assert step(world, holding, action) == holding
    assert valid_actions(world, holding) == (Action.GO_OUTSIDE,)


def test_home_with_drugs_terminates(world, start):
    holding = inside(world, start, Building.PHARMACY)._replace(drug=Drug.WEAK)
    x, y = world.buildings[Building.HOUSE]
    home = holding._replace(x=x, y=y, inside=-1)
    assert is_terminal(step(world, home, Action.GO_INSIDE))
    assert valid_actions(world, step(world, home, Action.GO_INSIDE)) == ()


def test_actions_of_other_buildings_do_nothing(world, start):
    clinic = inside(world, start, Building.CLINIC)
    for action in (Action.REQUEST_MONEY, Action.PICK_UP_MONEY, Action.PICK_UP_STRONG_DRUGS,
                   Action.MOVE_EAST, Action.GO_INSIDE):
        assert step(world, clinic, action) == clinic
