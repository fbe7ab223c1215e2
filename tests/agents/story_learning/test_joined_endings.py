"""Stories joined at an uncertain outcome: one writer's beginning, another's ending, only where
no story tells that outcome after that beginning, and only as far as the world can act them
out."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from agents.mapping import PHARMACY_CODES, EventMapping, Trigger, load_mapping
from agents.story_learning.joined_endings import joined_endings, outcome_events

OUTCOME = {"yes": (None, 0), "no": (None, 1)}
WRITTEN = Path(__file__).resolve().parents[3] / "benchmarks" / "corpora" / "dev"


def test_a_beginning_that_met_one_outcome_gets_the_endings_told_after_the_other():
    stories = [
        ("out", "clinic", "exam", "yes", "pharmacy", "home"),            # success at the clinic
        ("out", "office", "exam", "no", "clinic", "exam", "yes", "home"),
        ("out", "bank", "clinic", "exam", "no", "pharmacy", "home"),
    ]
    joined = joined_endings(stories, OUTCOME)
    made = {j.events for j in joined}
    # story 0's beginning, refused: the two endings told after a refusal, the second without
    # going to the clinic again, which no story tells twice
    assert ("out", "clinic", "exam", "no", "exam", "yes", "home") in made
    assert ("out", "clinic", "exam", "no", "pharmacy", "home") in made
    # story 1's second examination, refused, and story 2's, given a prescription
    assert ("out", "office", "exam", "no", "clinic", "exam", "no", "pharmacy", "home") in made
    assert ("out", "bank", "clinic", "exam", "yes", "pharmacy", "home") in made
    for j in joined:  # each is the beginning up to the action, then the other's ending
        ending = stories[j.ending]
        assert j.events == stories[j.beginning][:j.joined_after] + tuple(
            ending[k] for k in j.ending_kept)
        assert j.ending_kept == tuple(k for k in range(j.ending_from, len(ending))
                                      if ending[k] in {"exam", "no"}
                                      or ending[k] not in stories[j.beginning][:j.joined_after])
        assert OUTCOME[stories[j.ending][j.ending_from]] != OUTCOME[
            stories[j.beginning][j.joined_after]]
    assert not made & set(stories)
    assert len(made) == len(joined)


def test_nothing_is_joined_where_the_stories_already_tell_both_outcomes_or_none():
    both = [("exam", "yes", "buy"), ("exam", "no", "home")]
    assert joined_endings(both, OUTCOME) == []
    untold = [("exam", "yes", "buy"), ("exam", "buy"), ("walk", "exam", "no", "home")]
    assert [j.events for j in joined_endings(untold, OUTCOME)] == [("walk", "exam", "yes",
                                                                    "buy")]
    assert joined_endings([("exam", "yes", "buy")], OUTCOME) == []  # nobody told a refusal


def test_outcome_events_are_those_whose_every_trigger_is_one_outcome():
    codes = PHARMACY_CODES
    mapping = EventMapping({"given": (Trigger(codes.success),),
                            "refused": (Trigger(codes.failure),),
                            "either": (Trigger(codes.success), Trigger(codes.failure)),
                            "walk": (Trigger(codes.action(0, None)),)}, ())
    assert outcome_events(mapping, codes) == {"given": (None, 0), "refused": (None, 1)}


@pytest.fixture(scope="module")
def learned_terse(tmp_path_factory):
    from quixote.cli import main

    folder = tmp_path_factory.mktemp("terse")
    blocks = []  # the writer's stories as they would have typed them
    for line in (WRITTEN / "terse" / "stories.jsonl").read_text(encoding="utf-8").splitlines():
        story = json.loads(line)
        texts = [s["text"] for s in story["sentences"]]
        blocks.append(("\n" if story["layout"] == "lines" else " ").join(texts))
    (folder / "stories.txt").write_text("\n\n".join(blocks) + "\n", encoding="utf-8")
    out = folder / "learned"
    assert main(["stories", "learn", str(folder / "stories.txt"), "--out", str(out)]) == 0
    return out


def _in_order(part, whole):
    """Whether ``part`` is ``whole`` with some of its items left out."""
    rest = iter(whole)
    return all(item in rest for item in part)


def test_the_joined_stories_are_in_the_clean_corpus_in_the_writers_sentences(learned_terse):
    lines = [json.loads(line) for line in
             (learned_terse / "stories.jsonl").read_text(encoding="utf-8").splitlines()]
    kept = {line["written_story"]: line for line in lines if "+" not in line["written_story"]}
    joined = [line for line in lines if "+" in line["written_story"]]
    assert joined and lines[:len(kept)] == list(kept.values())  # after the kept ones
    removed = set(load_mapping(learned_terse / "mapping.toml").removed)  # left out of both
    for line in joined:
        first, second = (kept[s.strip()] for s in line["written_story"].split("+"))
        told = [tuple(pair) for pair in line["events"]]
        head, tail = ([tuple(pair) for pair in story["events"] if pair[0] not in removed]
                      for story in (first, second))
        # the beginning's first k tellings, then the ending's from the outcome on, a step the
        # beginning told left out where no story tells it twice
        assert any(told[:k] == head[:k] and _in_order(told[k:], tail)
                   for k in range(1, len(told)))
    report = (learned_terse / "report.md").read_text(encoding="utf-8")
    assert f"| stories joined at an uncertain outcome (in `stories.jsonl` after the kept " \
           f"ones) | {len(joined)} |" in report


def test_on_a_development_corpus_the_exact_agent_no_longer_steals(learned_terse):
    said = (learned_terse / "warnings.txt").read_text(encoding="utf-8")
    assert "steals" not in said
    report = (learned_terse / "report.md").read_text(encoding="utf-8")
    assert "| C3 | yes | yes | no |" in report
