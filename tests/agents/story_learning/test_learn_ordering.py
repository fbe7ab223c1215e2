"""The ordering stage: precedence, exclusions and optional events learned from sequences."""

from __future__ import annotations

import math
from collections import deque
from fractions import Fraction

import numpy as np
import pytest
from scipy.stats import binom
from sklearn.metrics import mutual_info_score

from agents.stories import load_corpus, load_plot_graph
from agents.stories.plot_graph import reachability
from agents.story_learning.events import EventClustering, LearnedEvent
from agents.story_learning.ordering import (
    _path,
    _successors,
    closure,
    learn_exclusions,
    learn_optional,
    learn_plot_graph,
    learn_precedence,
    precedence_links,
    transitive_reduction,
)
from agents.story_learning.ordering_config import GROUNDED_ORDERING, OrderingConfig
from agents.story_learning.written import Sentence, WrittenCorpus, WrittenStory


def _exact_confidence(k: int, n: int) -> float:
    """1 - P(Bin(n, 1/2) >= k), summed exactly."""
    return float(sum(Fraction(math.comb(n, i), 2 ** n) for i in range(k)))


def _sequences(*stories: str) -> dict[str, tuple[str, ...]]:
    return {str(i): tuple(s.split()) for i, s in enumerate(stories)}


def test_confidence_is_the_binomial_tail_of_the_agreeing_stories():
    # A before B in 7 stories, after it in 2; C never meets B.
    seqs = _sequences(*["A B"] * 7, *["B A"] * 2, "A C")
    links = precedence_links(seqs)
    ab, ba = links[("A", "B")], links[("B", "A")]
    assert (ab.k, ab.n, ba.k, ba.n) == (7, 9, 2, 9)
    assert ab.confidence == pytest.approx(1 - binom.sf(6, 9, 0.5))
    assert ab.confidence == pytest.approx(_exact_confidence(7, 9))
    assert ba.confidence == pytest.approx(_exact_confidence(2, 9))
    assert ("B", "C") not in links and ("C", "B") not in links


@pytest.mark.parametrize(("k", "n"), [(3, 3), (4, 5), (8, 10), (2, 2), (5, 6), (9, 10),
                                      (18, 20)])
@pytest.mark.parametrize("max_reverse", [None, 1, 2])
def test_a_link_is_kept_exactly_when_confidence_share_and_reverse_allow_it(k, n, max_reverse):
    seqs = _sequences(*["A B"] * k, *["B A"] * (n - k))
    config = OrderingConfig(precedence_confidence=0.8, precedence_share=0.75,
                            max_reverse=max_reverse)
    expected = (_exact_confidence(k, n) >= 0.8 and k / n >= 0.75
                and (max_reverse is None or n - k <= max_reverse))
    assert (("A", "B") in learn_precedence(seqs, config)) is expected


def test_an_order_several_writers_tell_stays_legal_however_many_tell_the_other():
    """A quarter of the writers go to the doctor's office first: no precedence where the
    grounded pipeline orders events (the crowd-chosen default has no such bound)."""
    seqs = _sequences(*["A B"] * 30, *["B A"] * 10)
    assert precedence_links(seqs)[("A", "B")].confidence > 0.99
    assert learn_precedence(seqs, GROUNDED_ORDERING) == frozenset()
    assert learn_precedence(seqs) == {("A", "B")}
    assert learn_precedence(_sequences(*["A B"] * 30, "B A"), GROUNDED_ORDERING) == {
        ("A", "B")}
    with pytest.raises(ValueError, match="max_reverse"):
        OrderingConfig(max_reverse=-1)


def test_many_stories_make_a_weak_majority_confident_but_the_share_rejects_it():
    seqs = _sequences(*["A B"] * 58, *["B A"] * 42)
    assert precedence_links(seqs)[("A", "B")].confidence > 0.9
    assert learn_precedence(seqs) == frozenset()
    assert learn_precedence(seqs, OrderingConfig(precedence_share=0.5)) == {("A", "B")}


def test_a_cycle_is_broken_at_its_least_confident_link():
    # A<B in 6 of 6, B<C in 5 of 5, C<A in 4 of 4: all kept alone, together a cycle.
    seqs = _sequences(*["A B"] * 6, *["B C"] * 5, *["C A"] * 4)
    config = OrderingConfig(precedence_confidence=0.9)
    assert _exact_confidence(4, 4) < _exact_confidence(5, 5) < _exact_confidence(6, 6)
    assert learn_precedence(seqs, config) == {("A", "B"), ("B", "C")}


def test_transitive_reduction_keeps_what_no_path_implies():
    edges = {("a", "b"), ("b", "c"), ("a", "c"), ("c", "d"), ("a", "d"), ("e", "d")}
    assert transitive_reduction(edges) == {("a", "b"), ("b", "c"), ("c", "d"), ("e", "d")}
    assert closure(transitive_reduction(edges)) == closure(edges)


def test_exclusion_by_mutual_information_against_sklearn():
    # X in 6 stories, Y in 4, never together; Z with everything.
    seqs = _sequences(*["X Z"] * 6, *["Y Z"] * 4)
    (found,) = learn_exclusions(seqs)
    assert found.events == {"X", "Y"} and found.together == 0
    x = [1] * 6 + [0] * 4
    y = [0] * 6 + [1] * 4
    assert found.mutual_information == pytest.approx(mutual_info_score(x, y) / math.log(2))


def test_no_exclusion_for_events_told_together_or_independent():
    # P told with Q in half of Q's stories: less than chance, yet told together: not exclusive.
    seqs = _sequences(*["P Q"] * 5, *["Q"] * 5, *["P"] * 10)
    assert learn_exclusions(seqs) == frozenset()
    # Independent events: no mutual information, however lax the other test.
    seqs = _sequences("R S", "R", "S", "")
    assert learn_exclusions(seqs, OrderingConfig(exclusion_together=1.0)) == frozenset()


def test_optional_events_by_li_et_al_rule():
    # E and L exclude each other and E comes before L (through M): E is optional.
    seqs = _sequences(*["E M"] * 5, *["M L"] * 5)
    precedence = learn_precedence(seqs)
    exclusions = learn_exclusions(seqs)
    assert {frozenset(("E", "L"))} == {ex.events for ex in exclusions}
    assert learn_optional(precedence, exclusions) == ({"E"}, {"L"})
    # ... unless E also excludes F, which has a path to L: then E and F are alternatives.
    seqs = _sequences(*["E M"] * 5, *["F M L"] * 5)
    precedence = learn_precedence(seqs)
    exclusions = learn_exclusions(seqs)
    assert frozenset(("E", "F")) in {ex.events for ex in exclusions}
    assert learn_optional(precedence, exclusions) == (frozenset(), frozenset())


def _told_twice_apart(names):
    """An event told a second time becomes its own node, ``Name (2)``."""
    out, seen = [], {}
    for name in names:
        seen[name] = seen.get(name, 0) + 1
        out.append(name if seen[name] == 1 else f"{name} ({seen[name]})")
    return tuple(out)


def test_the_shipped_corpus_gives_back_the_shipped_plot_graph_s_constraints():
    stories = load_corpus()
    sequences = {str(i): _told_twice_apart(s.names) for i, s in enumerate(stories)}
    learned = closure(learn_precedence(sequences))
    exclusions = {ex.events for ex in learn_exclusions(sequences)}

    graph = load_plot_graph()
    # The shipped graph tells each of its legal orderings (load_plot_graph checks it).
    fully_told = [_told_twice_apart([e for e, _ in graph.events_of(telling.order)])
                  for telling in graph.tellings]
    events = sorted({e for told in fully_told for e in told})
    together = {(a, b) for told in fully_told for a in told for b in told if a != b}
    true_order = {(a, b) for a, b in together
                  if all(t.index(a) < t.index(b) for t in fully_told if a in t and b in t)}
    never_together = {frozenset((a, b)) for a in events for b in events
                      if a != b and (a, b) not in together}

    # Every order the plot graph imposes between events told together is recovered, and
    # nothing else; an order between events never told together is vacuous.
    assert learned & together == true_order
    assert exclusions == never_together
    assert never_together == {
        frozenset(("Buy Strong Drugs", "Buy Weak Drugs")),
        frozenset(("Buy Strong Drugs", "Not Receive Prescription (2)")),
        frozenset(("Buy Weak Drugs", "Receive Prescription")),
        frozenset(("Not Receive Prescription (2)", "Receive Prescription")),
    }
    # Not recoverable from co-occurrence: which scenes are required and the plot graph's
    # conditions (weak drugs only after two refusals) beyond the exclusions above; the
    # skipped Leave events are no "optional events" in Li et al.'s sense (they exclude
    # nothing), so that rule finds none here.
    assert learn_optional(learn_precedence(sequences),
                          learn_exclusions(sequences)) == (frozenset(), frozenset())
    # Bank before the clinic's prescription in 39 of 67 stories is "confident" but no rule.
    link = precedence_links(sequences)[("Go To Bank", "Receive Prescription")]
    assert link.confidence > 0.75 and link.share < 0.75
    assert ("Go To Bank", "Receive Prescription") not in learned


def test_bad_configuration_is_refused():
    with pytest.raises(ValueError, match="precedence_confidence"):
        OrderingConfig(precedence_confidence=1.5)
    with pytest.raises(ValueError, match="exclusion_threshold"):
        OrderingConfig(exclusion_threshold=-0.1)


def test_a_chain_contradicted_by_its_ends_is_broken_like_a_cycle():
    # A -> B and B -> C always; the stories telling A and C without B put C first in 4 of 10.
    chain = ["A B"] * 10 + ["B C"] * 10
    seqs = _sequences(*chain, *["C A"] * 4, *["A C"] * 6)
    assert precedence_links(seqs)[("A", "C")].share == pytest.approx(0.6)
    # Equal evidence on both links: the first in sorted order goes.
    assert learn_precedence(seqs) == {("B", "C")}
    # Told in the chain's order, the ends confirm it and every link stays.
    assert learn_precedence(_sequences(*chain, *["A C"] * 10)) == {("A", "B"), ("B", "C"),
                                                                    ("A", "C")}


def _squared_reachability(edges, names):
    """Reachability as this project computed it before scipy's csgraph: the adjacency matrix
    squared until it stops growing."""
    index = {name: i for i, name in enumerate(names)}
    reach = np.zeros((len(names), len(names)), dtype=bool)
    for a, b in edges:
        reach[index[a], index[b]] = True
    while True:
        paths = reach.astype(np.float32)
        grown = reach | (paths @ paths > 0)
        if np.array_equal(grown, reach):
            return reach
        reach = grown


def test_csgraph_reachability_is_the_squared_adjacency_s_on_the_shipped_graphs():
    """Every pair told together in the shipped corpus (cycles everywhere), the links learned
    from it, and the shipped plot graph's precedence: the same matrix, loops included."""
    sequences = {str(i): _told_twice_apart(s.names) for i, s in enumerate(load_corpus())}
    told_together = set(precedence_links(sequences))
    learned = learn_precedence(sequences)
    shipped = load_plot_graph().precedence
    for edges in (told_together, learned, shipped, {("a", "a"), ("a", "b")}, set()):
        names, reach = reachability(edges)
        assert names == sorted({n for edge in edges for n in edge})
        np.testing.assert_array_equal(reach, _squared_reachability(edges, names))
    names, reach = reachability(told_together)
    assert reach.diagonal().any() and not reachability(learned)[1].diagonal().any()


def _walked_path(successors, start, end):
    """One path as this project found it before scipy's csgraph: breadth first, each node's
    successors in sorted order."""
    came = {start: start}
    queue = deque([start])
    while queue:
        node = queue.popleft()
        for nxt in successors.get(node, ()):
            if nxt not in came:
                came[nxt] = node
                queue.append(nxt)
    path, node = [], end
    while node != start:
        path.append((came[node], node))
        node = came[node]
    return path[::-1]


def test_csgraph_finds_the_path_the_breadth_first_walk_found_on_the_shipped_graphs():
    """Between every two events one reaches (the learned links and every pair told together,
    cycles included): the same edges, so the same link is dropped."""
    sequences = {str(i): _told_twice_apart(s.names) for i, s in enumerate(load_corpus())}
    compared = 0
    for edges in (learn_precedence(sequences), set(precedence_links(sequences))):
        successors = _successors(edges)
        names, reach = reachability(edges)
        for i, j in zip(*np.nonzero(reach), strict=True):
            if i != j:
                start, end = names[i], names[j]
                assert _path(successors, start, end) == _walked_path(successors, start, end)
                compared += 1
    assert compared > 200


def _clustering(stories: list[str]) -> EventClustering:
    """Each story a string of one-letter events, each letter a sentence of its event."""
    corpus = WrittenCorpus(tuple(
        WrittenStory(str(i), tuple(Sentence(f"{i}.{j}", str(i), j, f"{e} happened.")
                                   for j, e in enumerate(story, start=1)))
        for i, story in enumerate(stories, start=1)), "test")
    by_event: dict[str, list[Sentence]] = {}
    for sentence in corpus.sentences():
        by_event.setdefault(sentence.text[0], []).append(sentence)
    return EventClustering(corpus, tuple(LearnedEvent(e, tuple(s)) for e, s in
                                         sorted(by_event.items())), ())


def test_a_story_is_kept_without_the_one_telling_against_the_learned_order():
    graph = learn_plot_graph(_clustering(["ABC"] * 6 + ["ACB", "CBA"]))
    assert ("A", "B") in graph.order and ("B", "C") in graph.order
    kept = {k.story: k.nodes for k in graph.kept}
    assert kept["7"] == ("A", "C")  # B, told after C against the order, left out
    [out] = graph.left_out
    assert (out.story, out.node, out.text) == ("7", "B", "B happened.")
    assert "against the learned order" in out.reason
    # no one telling left out makes "C B A" respect the order: the story is dropped
    assert [d.story for d in graph.dropped] == ["8"]


def test_of_two_tellings_against_the_order_one_of_an_event_told_again_is_left_out():
    """"Bank was not open yet, so I waited outside." read as leaving the bank (L), before the
    withdrawal (W) and the leaving told after it: L and W are each against the order W -> L
    once, and leaving out the withdrawal, the later, would keep a story that goes to the bank
    and gains nothing there. The story tells L again: that telling is left out, and the
    story keeps every step it tells."""
    graph = learn_plot_graph(_clustering(["GWLH"] * 6 + ["GLWLH"]))
    assert ("W", "L") in graph.order
    [out] = graph.left_out
    assert (out.story, out.node) == ("7", "L")
    assert {k.story: k.nodes for k in graph.kept}["7"] == ("G", "W", "L (2)", "H")
