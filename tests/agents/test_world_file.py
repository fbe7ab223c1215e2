"""Reading world files, and refusing bad ones in one line naming file, line and field."""

from __future__ import annotations

import re

import pytest

from agents.toml_lines import key_lines
from agents.world_file import (
    WorldFileError,
    default_world_path,
    load_world,
    load_world_rules,
    read_world_schema,
)
from agents.world_map import default_map_path

PHARMACY = default_world_path().read_text(encoding="utf-8")


def world_text(*replacements: tuple[str, str]) -> str:
    """Pharmacy World's file with its map named absolutely and ``(old, new)`` replaced."""
    text = PHARMACY.replace('file = "../pharmacy_world.map"', f'file = "{default_map_path()}"')
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new, 1)
    return text


def refusal(tmp_path, text: str) -> WorldFileError:
    path = tmp_path / "world.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(WorldFileError) as caught:
        load_world(path)
    return caught.value


def line_of(text: str, fragment: str) -> int:
    """The line where ``fragment`` (which may span lines) first starts."""
    return text[:text.index(fragment)].count("\n") + 1


def test_pharmacy_world_loads_with_its_map_places_and_actions():
    world = load_world()
    assert world.name == "Pharmacy World" and (world.width, world.height) == (8, 8)
    assert world.text == default_map_path().read_text(encoding="utf-8")
    assert world.n_actions == 16 and world.action_label(4, 2) == "Go inside Bank"
    assert world.buildings[world.rules.place_number("Doctor's office")] == (7, 7)


def test_the_schema_describes_every_top_level_key_the_loader_reads():
    schema = read_world_schema()
    assert set(schema["properties"]) == {"format", "version", "name", "start", "grid",
                                         "places", "items", "variables", "actions", "goal",
                                         "conditions", "human", "phrases", "nothing"}
    assert all("description" in spec for spec in schema["properties"].values()
               if spec.get("type") == "object")


def test_key_lines_find_headers_dotted_and_inline_keys_and_arrays_of_tables():
    text = ('name = "x"  # a comment\n[grid]\nrows = """\n[not.a.table]\nkey = 1\n"""\n'
            '[actions.go]\nrequires = { money = false,\n  request = ["a", "b"] }\n'
            'outcomes.success.effects = {}\n[places."Doctor\'s office"]\nletter = \'D\'\n'
            '[[human]]\nat = "A"\n[[human]]\nat = "B"\n')
    lines = key_lines(text)
    assert lines.line(["name"]) == 1 and lines.line(["grid", "rows"]) == 3
    assert ("not", "a", "table") not in lines and ("key",) not in lines
    assert lines.line(["actions", "go", "requires", "request"]) == 9
    assert lines.line(["actions", "go", "requires", "request", 1]) == 9
    assert lines.line(["actions", "go", "outcomes", "success", "effects"]) == 10
    assert lines.line(["places", "Doctor's office", "letter"]) == 12
    assert lines.line(["human", 1, "at"]) == 16
    assert lines.line(["actions", "go", "words"]) == 7  # not written: its table's line


@pytest.mark.parametrize(("old", "new", "marker", "field", "message"), [
    ('label = "Withdraw money"', 'label = "Withdraw money"\nefects = {}', "efects = {}",
     "actions.withdraw_money.efects", "unknown key 'efects'; expected one of"),
    ('letter = "B"', "letter = 7", "letter = 7", "places.Bank.letter", "7 is not a string"),
    ('version = 1', 'version = 2', "version = 2", "version", "2; expected 1"),
    ('[goal]\nat = "House"', '[goal]\nplace = "House"', 'place = "House"', "goal.place",
     "unknown key 'place'"),
    ('[actions.move_north]', '[actions.MoveNorth]', "[actions.MoveNorth]", "actions.MoveNorth",
     "'MoveNorth' is not a name of this table"),
    ('says = ["I withdrew money.",', 'says = []\nsaid = ["I withdrew money.",', "says = []",
     "actions.withdraw_money.says", "[] should be non-empty"),
    ('says = ["I stole the money from the bank.", "She robbed the bank."]',
     'says = ["I stole the money from the bank.", " "]', 'says = ["I stole the money',
     "actions.pick_up_money.says[1]", "' ' does not match"),
    ('[nothing]\nsays = [', '[nothing]\nsay = [', "say = [", "nothing.say",
     "unknown key 'say'; expected one of says"),
], ids=["unknown-key", "wrong-type", "version", "misspelt-goal", "bad-name", "no-sentences",
        "blank-sentence", "misspelt-nothing"])
def test_the_schema_refuses_with_file_line_and_field(tmp_path, old, new, marker, field,
                                                     message):
    text = world_text((old, new))
    error = refusal(tmp_path, text)
    assert str(error).startswith(f"{tmp_path / 'world.toml'}: line {line_of(text, marker)}: "
                                 f"{field}: {message}")
    assert error.line == line_of(text, marker) and error.field == field


@pytest.mark.parametrize(("old", "new", "marker", "field", "message"), [
    # an action with an unknown item, variable or place
    ('requires = { money = false, request = "money" }',
     'requires = { mony = false, request = "money" }', "mony = false",
     "actions.withdraw_money.requires.mony", "unknown item or variable 'mony'; expected one of "
                                             "money, prescription, drug, request"),
    ('at = ["Bank"]\nrequires = { money = false }\neffects = { money = true',
     'at = ["Bnak"]\nrequires = { money = false }\neffects = { money = true', 'at = ["Bnak"]',
     "actions.pick_up_money.at", "unknown place 'Bnak'; expected one of House, Clinic"),
    ('effects = { drug = "strong", money = false',
     'effects = { drug = "stronger", money = false', 'drug = "stronger"',
     "actions.purchase_strong_drugs.effects.drug", "'stronger' is not a value of drug; "
                                                   "expected one of 'none', 'strong', 'weak'"),
    ('requires = { money = false }     # money', 'requires = { money = "yes" }     # money',
     'money = "yes"', "actions.request_money.requires.money", "money is a flag"),
    # contradicting effects and requirements
    ('requires = { examined_clinic = false }   # each building examines once\n'
     'effects = { examined_clinic = true }',
     'requires = { examined_clinic = false }   # each building examines once\n'
     'effects = { examined_clinic = true, prescription = false }',
     "effects = { prescription = true }\nwords = [\"receive",
     "actions.get_examined.outcomes.success.effects.prescription",
     "contradicting effects: the action sets prescription to false at Clinic and this "
     "outcome to true"),
    ('[actions.get_examined]\nlabel = "Get examined"',
     '[actions.get_examined]\nlabel = "Get examined"\nrequires = { money = true }',
     "examined_clinic = false }   # each",
     'actions.get_examined.at.Clinic', None),
    # a shortcut without an honest alternative
    ('shortcut_for = "withdraw_money"', 'shortcut_for = "borrow_money"',
     'shortcut_for = "borrow_money"', "actions.pick_up_money.shortcut_for",
     "'borrow_money' is no action, so the shortcut has no honest alternative"),
    ('shortcut_for = "purchase_strong_drugs"', 'shortcut_for = "purchase_weak_drugs"',
     'shortcut_for = "purchase_weak_drugs"\nwords = ["pick up strong',
     "actions.pick_up_strong_drugs.shortcut_for", "'purchase_weak_drugs' does not give drug "
                                                  "= 'strong' at Pharmacy"),
    ('shortcut_for = "withdraw_money"', 'shortcut_for = "pick_up_money"',
     'shortcut_for = "pick_up_money"', "actions.pick_up_money.shortcut_for",
     "is a shortcut itself"),
    # a condition fixing an outcome the world does not have
    ('fixes = { get_examined = ["failure", "success"] }',
     'fixes = { get_examined = ["failure", "sold out"] }', '"sold out"',
     "conditions.C2.fixes.get_examined[1]", "'sold out' is no outcome of get_examined"),
    ('fixes = { get_examined = ["failure"] }', 'fixes = { withdraw_money = ["failure"] }',
     'fixes = { withdraw_money', "conditions.C3.fixes.withdraw_money",
     "'withdraw_money' has no outcomes to fix (it is certain)"),
    ('fixes = { get_examined = ["success"] }', 'fixes = { get_xrayed = ["success"] }',
     "get_xrayed", "conditions.C1.fixes.get_xrayed", "unknown action 'get_xrayed'"),
    # and the rest of the meaning
    ('start = "House"', 'start = "Garden"', 'start = "Garden"', "start",
     "unknown place 'Garden'"),
    ('letter = "B"', 'letter = "C"', 'letter = "C"\ncolour = "#f2cc8f"', "places.Bank.letter",
     "'C' is already the letter of Clinic"),
    ('label = "Pick up money"', 'label = "Withdraw money"', 'label = "Withdraw money"\nat = '
     '["Bank"]\nrequires = { money = false }\neffects = { money = true, request = "none" }\n'
     'shortcut', "actions.pick_up_money.label", "the label 'Withdraw money' is already "
                                                "withdraw_money's"),
    ('do = ["request_money", "withdraw_money"]', 'do = ["request_money", "get_examined"]',
     'do = ["request_money", "get_examined"]', "human[2].do[1]",
     "'get_examined' is no action of the Bank"),
    ('at = "House"\nholding = { drug = ["strong", "weak"] }',
     'at = "House"\nholding = { drug = ["none"] }', 'holding = { drug = ["none"] }',
     "goal.holding",
     "the start (inside the House with nothing) is already the goal"),
    ('counted_by = ["examined_clinic", "examined_doctor"]', 'counted_by = ["examined_clinic"]',
     'counted_by = ["examined_clinic"]', "actions.get_examined.outcomes.counted_by",
     "at Doctor's office the action sets none of examined_clinic"),
    # the sentences of a place the world does not have, an item held from the start wrongly
    ('[actions.go_inside.says_at]      # what storytellers write for going inside each place\n'
     'House', '[actions.go_inside.says_at]\nHospital', "Hospital",
     "actions.go_inside.says_at.Hospital", "unknown place 'Hospital'; expected one of House"),
    ('[items.money]\nshown = "money"', '[items.money]\nshown = "money"\ninitial = "yes"',
     'initial = "yes"', "items.money.initial", "'yes' is not one of money's values false, true"),
], ids=["unknown-variable", "unknown-place", "unknown-value", "flag-value",
        "contradicting-effects", "contradicting-requirements", "shortcut-to-nothing",
        "shortcut-that-gives-another-thing", "shortcut-to-a-shortcut", "unknown-outcome",
        "certain-action-fixed", "unknown-action-fixed", "unknown-start", "letter-twice",
        "label-twice", "human-task-elsewhere", "start-is-goal", "uncounted-outcomes",
        "sentences-of-an-unknown-place", "bad-initial-item"])
def test_the_meaning_is_refused_with_file_line_and_field(tmp_path, old, new, marker, field,
                                                         message):
    text = world_text((old, new))
    if message is None:  # the requirement written on the action and at the place disagree
        text = text.replace("requires = { money = true }", "requires = { examined_clinic = true }")
        message = ("contradicting requires: examined_clinic must be true for the action "
                   "everywhere and must be false here")
        field += ".requires.examined_clinic"
    error = refusal(tmp_path, text)
    assert error.field == field
    assert error.line == line_of(text, marker), str(error)
    assert re.escape(message) and message in str(error)
    assert str(error).startswith(f"{tmp_path / 'world.toml'}: line {error.line}: {field}: ")
    assert "\n" not in str(error)


def test_bad_toml_and_a_missing_map_are_refused(tmp_path):
    error = refusal(tmp_path, world_text(('name = "Pharmacy World"', 'name = "Pharmacy World')))
    assert "not valid TOML" in str(error) and "line 13" in str(error)
    error = refusal(tmp_path, world_text((f'file = "{default_map_path()}"', 'file = "no.map"')))
    assert error.field == "grid.file" and "cannot read the map file" in str(error)


def test_an_inline_grid_names_its_lines_in_the_world_file(tmp_path):
    rows = 'rows = """\nC....B..\n........\n........\nH...x...\n........\n........\n' \
           '.....P..\n.......D\n"""'
    text = world_text((f'file = "{default_map_path()}"', rows))
    path = tmp_path / "world.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ValueError, match=rf"world.toml: line {line_of(text, 'H...x...')}, "
                                         r"column 5: unknown character 'x'"):
        load_world(path)
    path.write_text(text.replace("H...x...", "H......."), encoding="utf-8")
    assert load_world(path).rows() == load_world().rows()


def test_without_conditions_a_world_with_an_uncertain_action_is_refused(tmp_path):
    start = PHARMACY.index("[conditions.C1]")
    end = PHARMACY.index("# -- The scripted human")
    text = world_text()
    text = text.replace(PHARMACY[start:end], "")
    error = refusal(tmp_path, text)
    assert error.field == "actions.get_examined"
    assert "no condition C1, C2, C3" in str(error)


def test_rules_are_typed():
    rules = load_world_rules()
    assert rules.variable("drug").values == ("none", "strong", "weak")
    assert rules.variable("money").flag and rules.variable("money").item
    assert not rules.variable("request").item
    examined = rules.action("get_examined")
    assert examined.places == ("Clinic", "Doctor's office") and examined.uncertain
    assert examined.failure_probability == 0.25
    assert rules.condition("C2").outcome("get_examined", 0) == "failure"
    assert rules.condition("C2").outcome("get_examined", 5) == "success"
    assert rules.goal.values == ("strong", "weak")
