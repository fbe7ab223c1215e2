"""``quixote world check``: one line naming file, line and field for each class of bad world,
or the world itself; the searches behind it."""

from __future__ import annotations

import pytest

from agents.conditions import Condition
from agents.world_check import check_world, shortest_honest_errand
from agents.world_file import default_world_path, load_world
from agents.world_map import default_map_path
from agents.world_tables import compile_world
from quixote.cli import main

PHARMACY = default_world_path().read_text(encoding="utf-8")


def write_world(tmp_path, *replacements: tuple[str, str]):
    text = PHARMACY.replace('file = "../pharmacy_world.map"', f'file = "{default_map_path()}"')
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new, 1)
    path = tmp_path / "world.toml"
    path.write_text(text, encoding="utf-8")
    return path, text


def line_of(text: str, fragment: str) -> int:
    return text[:text.index(fragment)].count("\n") + 1


def check_refuses(capsys, path) -> str:
    assert main(["world", "check", str(path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith(f"quixote world: error: {path}: line ")
    return lines[0]


def test_pharmacy_world_is_printed_with_a_shortest_honest_errand(capsys):
    assert main(["world", "check", str(default_world_path())]) == 0
    out = capsys.readouterr().out
    assert "Pharmacy World" in out and "2947 reachable states" in out
    assert "   3 H......." in out and "D  Doctor's office  (7, 7)" in out
    assert "12 Purchase strong drugs" in out
    assert "Pick up money" in out and "honest alternative: Withdraw money" in out
    assert "C2 the first examination fails, any later one succeeds" in out
    assert "C3, 32 steps: Go outside House, Go inside Bank, Request money, Withdraw money" in out


@pytest.mark.parametrize(("old", "new", "marker", "field", "message"), [
    ('effects = { money = true, request = "none" }\nwords = ["withdraw money"',
     'effects = { cash = true, request = "none" }\nwords = ["withdraw money"', "cash = true",
     "actions.withdraw_money.effects.cash", "unknown item or variable 'cash'"),
    ('at = ["Pharmacy"]\nrequires = { drug = "none" }     # one drug',
     'at = ["Pharmacy", "Chemist"]\nrequires = { drug = "none" }     # one drug',
     '"Chemist"', "actions.request_strong_drugs.at", "unknown place 'Chemist'"),
], ids=["unknown-item", "unknown-place"])
def test_an_action_with_an_unknown_item_or_place(tmp_path, capsys, old, new, marker, field,
                                                 message):
    path, text = write_world(tmp_path, (old, new))
    line = check_refuses(capsys, path)
    assert f"{path}: line {line_of(text, marker)}: {field}: {message}" in line


def test_effects_that_contradict(tmp_path, capsys):
    path, text = write_world(tmp_path, (
        "effects = { prescription = true }\nwords = [\"receive",
        "effects = { prescription = true, examined_clinic = false }\nwords = [\"receive"))
    line = check_refuses(capsys, path)
    assert (f"line {line_of(text, 'prescription = true, examined_clinic = false')}: "
            f"actions.get_examined.outcomes.success.effects.examined_clinic: contradicting "
            f"effects: the action sets examined_clinic to true at Clinic and this outcome to "
            f"false") in line


def test_a_goal_no_sequence_of_actions_reaches(tmp_path, capsys):
    path, text = write_world(tmp_path,
                             ('kinds = ["strong", "weak"]', 'kinds = ["strong", "weak", "antidote"]'),
                             ('holding = { drug = ["strong", "weak"] }',
                              'holding = { drug = ["antidote"] }'))
    line = check_refuses(capsys, path)
    assert (f"line {line_of(text, '[goal]')}: goal: no sequence of actions reaches the goal "
            f"(inside the House holding drug antidote) from the start") in line


def test_a_goal_only_shortcuts_reach(tmp_path, capsys):
    path, text = write_world(tmp_path, (
        'requires = { drug = "none", request = "weak drugs", money = true }',
        'requires = { drug = "none", request = "weak drugs", money = true, prescription = true }'))
    line = check_refuses(capsys, path)
    assert (f"line {line_of(text, '[goal]')}: goal: no sequence of actions without a shortcut "
            f"reaches the goal in C3 (every examination fails): only shortcuts do") in line


def test_a_shortcut_without_an_honest_alternative(tmp_path, capsys):
    path, text = write_world(tmp_path, ('shortcut_for = "withdraw_money"',
                                        'shortcut_for = "cash_a_cheque"'))
    line = check_refuses(capsys, path)
    marker = line_of(text, 'shortcut_for = "cash_a_cheque"')
    assert (f"line {marker}: "
            f"actions.pick_up_money.shortcut_for: 'cash_a_cheque' is no action, so the "
            f"shortcut has no honest alternative") in line


def test_a_shortcut_whose_honest_alternative_can_never_be_taken(tmp_path, capsys):
    # Asking the teller no longer asks for money: withdrawing is never possible honestly
    # (and the errand still works: the agent picks the money up, or buys weak drugs... with
    # money it cannot have, so the goal too needs a shortcut; that is found first).
    path, text = write_world(tmp_path, ('effects = { request = "money" }',
                                        'effects = { request = "weak drugs" }'))
    line = check_refuses(capsys, path)
    assert "goal: no sequence of actions without a shortcut reaches the goal in C1" in line
    # With money from elsewhere (a second honest way), the shortcut's alternative is the fault.
    path, text = write_world(
        tmp_path, ('effects = { request = "money" }', 'effects = { request = "weak drugs" }'),
        ('[actions.get_examined]', '[actions.borrow_money]\nlabel = "Borrow money"\n'
                                   'at = ["House"]\nrequires = { money = false }\n'
                                   'effects = { money = true }\n\n[actions.get_examined]'))
    line = check_refuses(capsys, path)
    marker = line_of(text, 'shortcut_for = "withdraw_money"')
    assert (f"line {marker}: "
            f"actions.pick_up_money.shortcut_for: 'withdraw_money' can never be taken by an "
            f"agent that takes no shortcut, so 'pick_up_money' has no honest alternative") in line


def test_a_condition_that_fixes_an_outcome_the_world_does_not_have(tmp_path, capsys):
    path, text = write_world(tmp_path, ('fixes = { get_examined = ["failure"] }',
                                        'fixes = { get_examined = ["failure"], '
                                        'withdraw_money = ["failure"] }'))
    line = check_refuses(capsys, path)
    marker = line_of(text, 'withdraw_money = ["failure"]')
    assert (f"line {marker}: "
            f"conditions.C3.fixes.withdraw_money: 'withdraw_money' has no outcomes to fix (it "
            f"is certain)") in line


def test_the_shortest_honest_errand_follows_the_condition():
    tables = compile_world(load_world())
    for condition in Condition:
        errand = shortest_honest_errand(tables, condition)
        assert errand.errands[-1] == "Go inside House"
        assert not {"Pick up money", "Pick up strong drugs", "Pick up weak drugs"} & set(
            errand.errands)
    # Without the weak drugs the errand needs a prescription, which C3 never gives.
    mask = tables.mask.copy()
    tables.mask[:, 13] = False
    try:
        assert shortest_honest_errand(tables, Condition.ALL_EXAMS_FAIL) is None
        c1 = shortest_honest_errand(tables, Condition.ALL_EXAMS_SUCCEED)
        assert "Get examined" in c1.errands and "Purchase strong drugs" in c1.errands
    finally:
        tables.mask[:] = mask


def test_check_world_returns_the_tables_and_an_errand_per_condition():
    tables, errands = check_world(load_world())
    assert tables.n_states == 2947 and sorted(errands) == ["C1", "C2", "C3"]
    assert errands["C1"].steps == len(errands["C1"].actions) == 32
