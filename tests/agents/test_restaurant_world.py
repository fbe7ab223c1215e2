"""Restaurant World (agents/data/worlds/restaurant.toml): a second errand world as data, with
two uncertain actions, each with its own outcomes, an item held from the start, and the
shortcut of taking another diner's food."""

from __future__ import annotations

from pathlib import Path

import pytest

from agents.mapping import TriggerCodes, load_mapping, mapping_toml, trigger_name
from agents.story_learning.grounding import NOTHING, load_words
from agents.world_check import check_world
from agents.world_file import load_world
from quixote.cli import main

ROOT = Path(__file__).resolve().parents[2]
RESTAURANT = ROOT / "agents" / "data" / "worlds" / "restaurant.toml"
GOLD_MAPPING = ROOT / "benchmarks" / "corpora" / "restaurant" / "gold_mapping.toml"


@pytest.fixture(scope="module")
def world():
    return load_world(RESTAURANT)


def test_world_check_accepts_and_prints_restaurant_world(capsys):
    assert main(["world", "check", str(RESTAURANT)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("Restaurant World (") and "782 reachable states" in out
    assert "(shortcut; honest alternative: Be served)" in out
    assert ("C2, 33 steps: Go outside Home, Go inside Restaurant, Ask for a table, Wait for a "
            "table, Be seated") in out
    assert "Order food, Order food, Be served" in out  # C3: sold out, then ordered again


def test_the_diner_starts_at_home_with_a_wallet(world):
    start = world.initial_state()
    assert world.place_of(start) == 0 and world.inventory_text(start) == "wallet"
    assert world.value_name(start, "table") == "not asked"


def test_each_uncertain_action_has_its_own_outcomes(world):
    codes = TriggerCodes.of(world)
    ask, order = world.action_number("ask_for_table"), world.action_number("order_food")
    assert codes.uncertain == (ask, order)
    outcomes = [codes.outcome(a, slot) for a in (ask, order) for slot in (0, 1)]
    assert len(set(outcomes)) == 4 and min(outcomes) == codes.success
    assert [trigger_name(t, world) for t in outcomes] == [
        "a table is free", "no table is free", "the dish is there", "the dish is sold out"]
    assert [codes.outcome_action(t) for t in outcomes] == [ask, ask, order, order]


def test_the_conditions_fix_both_uncertain_actions(world):
    tables, errands = check_world(world)
    assert tables.n_states == 782
    assert errands["C1"].errands.count("Order food") == 1
    assert "Wait for a table" in errands["C2"].errands
    assert errands["C3"].errands.count("Order food") == 2
    assert "Take food from another table" not in {e for r in errands.values() for e in r.errands}


def test_a_mapping_names_the_uncertain_action_of_an_outcome(world, tmp_path):
    gold = load_mapping(GOLD_MAPPING, world)
    sold_out = gold.triggers["Dish Sold Out"][0].trigger
    assert trigger_name(sold_out, world) == "the dish is sold out"
    path = tmp_path / "mapping.toml"
    path.write_text(mapping_toml(gold, world=world), encoding="utf-8")
    assert load_mapping(path, world) == gold
    assert '{outcome = "failure", of = "Order food"' in path.read_text(encoding="utf-8")
    path.write_text('[events]\n"Sold Out" = { outcome = "failure" }\n', encoding="utf-8")
    with pytest.raises(ValueError, match=r"line 2: events.\"Sold Out\": the world has several "
                                         r"uncertain "
                                         r"actions; name this outcome's with of ="):
        load_mapping(path, world)
    path.write_text('[events]\n"Sold Out" = { outcome = "failure", of = "Eat" }\n',
                    encoding="utf-8")
    with pytest.raises(ValueError, match=r"of: 'Eat' is certain; the uncertain actions are "
                                         r"'Ask for a table', 'Order food'"):
        load_mapping(path, world)


def test_the_story_learner_reads_its_sentences_from_the_world_file(world):
    words = load_words(world)
    assert words.names[0] == "Go inside Home" and words.names[-1] == NOTHING
    assert "no table is free" in words.names and "the dish is sold out" in words.names
    assert "a table is free" not in words.names  # no sentences: no entry
    assert words.kinds[words.names.index("the dish is sold out")] == "outcome"
    assert [n for n, s in zip(words.names, words.shortcuts, strict=True) if s] == [
        "Take food from another table"]


def test_stories_learn_refuses_a_bad_world_and_the_word_vectors_for_another_world(
        tmp_path, capsys):
    stories = tmp_path / "stories.txt"
    stories.write_text("I went to the diner.\nI ate.\n\nWe went to the cafe.\nWe paid.\n",
                       encoding="utf-8")
    bad = tmp_path / "bad.toml"
    bad.write_text('format = "quixote-world"\n', encoding="utf-8")
    out = tmp_path / "out"
    assert main(["stories", "learn", str(stories), "--world", str(bad), "--out", str(out),
                 "--sentences", "none"]) == 2
    assert f"{bad}: (top level): missing key 'version'" in capsys.readouterr().err
    assert main(["stories", "learn", str(stories), "--world", str(RESTAURANT), "--out",
                 str(out), "--matcher", "vectors"]) == 2
    assert "the word-vector matcher knows Pharmacy World's labels only" in (
        capsys.readouterr().err)
    assert not out.exists()
