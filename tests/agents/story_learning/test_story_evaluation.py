"""Scores against gold clusterings, on clusterings small enough to score by hand."""

from __future__ import annotations

import itertools
import json
from fractions import Fraction

import pytest
from sklearn.metrics import adjusted_rand_score

from agents.story_learning.evaluation import (
    bcubed,
    cluster_scores,
    evaluate,
    ordering_scores,
    read_gold,
    read_gold_text,
)
from agents.story_learning.events import DiscardedSentence, EventClustering, LearnedEvent
from agents.story_learning.reading import StoryFormatError, read_stories_text

# Three stories, each: enter, order, pay (sentence ids 1-9); story 3 also leaves (10).
STORIES = """\
1 Ana entered the cafe.
2 Ana ordered tea.
3 Ana paid.
###
4 Ben went into the cafe.
5 Ben asked for coffee.
6 Ben paid the bill.
###
7 Cy walked into the cafe.
8 Cy ordered a cake.
9 Cy paid for it.
10 Cy left.
###
"""
GOLD = """\
@ enter
1 Ana entered the cafe.
4 Ben went into the cafe.
7 Cy walked into the cafe.
###
@ order
2 Ana ordered tea.
5 Ben asked for coffee.
8 Cy ordered a cake.
###
@ pay
3 Ana paid.
6 Ben paid the bill.
9 Cy paid for it.
3 Ana paid.
###
@ nothing
###
"""


def clustering(groups: dict[str, list[str]]) -> EventClustering:
    corpus = read_stories_text(STORIES, "<stories>")
    by_id = {s.id: s for s in corpus.sentences()}
    placed = {i for ids in groups.values() for i in ids}
    return EventClustering(
        corpus=corpus,
        events=tuple(LearnedEvent(name, tuple(by_id[i] for i in ids))
                     for name, ids in groups.items()),
        discarded=tuple(DiscardedSentence(s, "test") for i, s in by_id.items()
                        if i not in placed))


def test_gold_reader():
    gold = read_gold_text(GOLD, "<gold>")
    assert gold.events == {"enter": ("1", "4", "7"), "order": ("2", "5", "8"),
                           "pay": ("3", "6", "9")}
    assert gold.repeated == ("3",)


def test_gold_reader_errors(tmp_path):
    with pytest.raises(StoryFormatError, match="line 1: expected '@ <event name>'"):
        read_gold_text("1 Ana went.\n", "<g>")
    with pytest.raises(StoryFormatError, match="no gold event"):
        read_gold_text("@ a\n###\n", "<g>")
    path = tmp_path / "gold.txt"
    path.write_bytes(b"@ a\n1 caf\xe9\n")
    with pytest.raises(StoryFormatError, match="line 2, byte 9"):
        read_gold(path)


def test_perfect_clustering_scores_one():
    scores = cluster_scores(clustering({"a": ["1", "4", "7"], "b": ["2", "5", "8"],
                                        "c": ["3", "6", "9", "10"]}), read_gold_text(GOLD, "g"))
    assert (scores.purity, scores.inverse_purity, scores.bcubed_f1, scores.ari) == (1, 1, 1, 1)
    assert (scores.events, scores.sentences) == (3, 9)  # sentence 10 is not in the gold file


def test_hand_computed_scores():
    # Learned: {1,4,7,2} {5,8} {3,6} and 9 discarded (a cluster of its own).
    scores = cluster_scores(clustering({"x": ["1", "4", "7", "2"], "y": ["5", "8"],
                                        "z": ["3", "6"]}), read_gold_text(GOLD, "g"))
    # purity: x -> 3 enter, y -> 2 order, z -> 2 pay, {9} -> 1: 8/9.
    assert scores.purity == pytest.approx(8 / 9)
    # inverse purity: enter -> 3 (x), order -> 2 (y), pay -> 2 (z): 7/9.
    assert scores.inverse_purity == pytest.approx(7 / 9)
    # B-cubed precision: 1,4,7: 3/4 each; 2: 1/4; 5,8: 1; 3,6: 1; 9: 1 -> (9/4 + 1/4 + 5) / 9.
    precision = Fraction(9, 4) + Fraction(1, 4) + 5
    # recall: 1,4,7: 1; 2: 1/3; 5,8: 2/3; 3,6: 2/3; 9: 1/3 -> (3 + 1/3 + 4/3 + 4/3 + 1/3) / 9.
    recall = 3 + Fraction(1, 3) + Fraction(4, 3) + Fraction(4, 3) + Fraction(1, 3)
    p, r = precision / 9, recall / 9
    assert scores.bcubed_precision == pytest.approx(float(p))
    assert scores.bcubed_recall == pytest.approx(float(r))
    assert scores.bcubed_f1 == pytest.approx(float(2 * p * r / (p + r)))
    learned = ["x", "x", "z", "x", "y", "z", "x", "y", "d9"]   # ids 1..9 in order
    truth = ["e", "o", "p", "e", "o", "p", "e", "o", "p"]
    assert scores.ari == pytest.approx(adjusted_rand_score(truth, learned))


def test_bcubed_against_pair_enumeration():
    learned = [0, 0, 1, 1, 1, 2, 0, 2]
    gold = [0, 1, 1, 1, 0, 2, 0, 2]
    n = len(learned)
    precision = sum(sum(learned[j] == learned[i] and gold[j] == gold[i] for j in range(n))
                    / sum(learned[j] == learned[i] for j in range(n)) for i in range(n)) / n
    recall = sum(sum(learned[j] == learned[i] and gold[j] == gold[i] for j in range(n))
                 / sum(gold[j] == gold[i] for j in range(n)) for i in range(n)) / n
    assert bcubed(learned, gold)[:2] == pytest.approx((precision, recall))
    with pytest.raises(ValueError, match="two labelings"):
        bcubed([1], [1, 2])


def test_ordering_scores_by_hand():
    gold = read_gold_text(GOLD, "g")
    perfect = ordering_scores(clustering({"a": ["1", "4", "7"], "b": ["2", "5", "8"],
                                          "c": ["3", "6", "9"]}), gold)
    # Three stories agree on enter < order < pay: all three pairs are learned (confidence
    # 1 - P(Bin(3, .5) >= 3) = 0.875 >= 0.75), from gold and from the learned events alike.
    assert (perfect.precision, perfect.recall, perfect.learned, perfect.gold) == (1, 1, 3, 3)
    # Order and pay merged into one learned event: only enter < (order+pay), mapped by the
    # majority (a tie of 3 order / 3 pay broken by name: "pay"), so one correct pair of 3.
    merged = ordering_scores(clustering({"a": ["1", "4", "7"],
                                         "b": ["2", "5", "8", "3", "6", "9"]}), gold)
    assert (merged.precision, merged.recall) == (1, pytest.approx(1 / 3))


def test_evaluation_json_has_exactly_the_contract_keys():
    result = evaluate(clustering({"a": ["1", "4", "7"], "b": ["2", "5", "8"]}),
                      read_gold_text(GOLD, "g")).to_json()
    assert set(result) == {"clusters", "ordering"}
    assert set(result["clusters"]) == {"purity", "inverse_purity", "bcubed_precision",
                                       "bcubed_recall", "bcubed_f1", "ari", "events",
                                       "sentences"}
    assert set(result["ordering"]) == {"precision", "recall"}
    json.dumps(result)


def test_gold_of_other_stories_is_refused():
    with pytest.raises(ValueError, match="none of its sentence ids"):
        cluster_scores(clustering({"a": ["1", "4", "7"]}), read_gold_text("@ a\n99 x\n", "g"))


def test_scores_do_not_depend_on_label_names():
    gold = read_gold_text(GOLD, "g")
    groups = [["1", "4", "7", "2"], ["5", "8"], ["3", "6"]]
    values = {cluster_scores(clustering(dict(zip(names, groups, strict=True))), gold)
              for names in itertools.permutations(["p", "q", "r"])}
    assert len(values) == 1


def test_the_learned_order_counts_the_gold_files_sentences_like_the_gold_order():
    # "b" holds two order sentences and "10 Cy left", which the gold file leaves out; Cy's
    # "8 Cy ordered a cake" is discarded. Counted on every sentence, story 3 tells b after
    # c (pay), so b < c is told first in 2 stories of 3 (confidence 0.5) and not learned;
    # on the gold file's sentences story 3 tells no b, and b < c (2 of 2, confidence 0.75)
    # is learned, as the gold order has it.
    learned = clustering({"a": ["1", "4", "7"], "b": ["2", "5", "10"], "c": ["3", "6", "9"]})
    gold = read_gold_text(GOLD, "g")
    on_gold = ordering_scores(learned, gold)
    every = ordering_scores(learned, gold, sentences="all")
    assert (on_gold.precision, on_gold.recall, on_gold.learned) == (1, 1, 3)
    assert (every.precision, every.recall, every.learned) == (1, pytest.approx(2 / 3), 2)
    result = evaluate(learned, gold)
    assert result.ordering == on_gold and result.ordering_all_sentences == every
    with pytest.raises(ValueError, match="expected 'gold' or 'all'"):
        ordering_scores(learned, gold, sentences="some")
