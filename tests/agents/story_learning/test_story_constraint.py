"""The story constraint of average linkage and the parse's contrasts, on sentences written for
these tests; the linkage cross-checked against a direct (slow) greedy merge."""

from __future__ import annotations

from dataclasses import replace
from itertools import combinations

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.spatial.distance import pdist, squareform

from agents.story_learning.clustering import cluster_events, sentence_space
from agents.story_learning.clustering_config import ClusteringConfig
from agents.story_learning.linkage import average_linkage_labels
from agents.story_learning.parsing import parse_sentences
from agents.story_learning.reading import read_stories_text

# Every story goes into the shop and comes out of it: both sentences share "shop", so
# without the constraint they are one event.
SHOP = "\n\n".join(f"""\
{name} walked into the shop.
{name} waited for a while.
{name} walked out of the shop.""" for name in ("Ana", "Ben", "Cleo", "Dan", "Eve", "Finn"))


def _greedy(distance, weights, stories, threshold, max_shared, min_shared):
    """Merge the closest allowed pair (mean pairwise distance of sentences) while within the
    cut, by brute force: the definition the compiled loop must agree with."""
    clusters = [[i] for i in range(len(distance))]
    while True:
        best = None
        for a, b in combinations(range(len(clusters)), 2):
            ca, cb = clusters[a], clusters[b]
            wa, wb = weights[ca], weights[cb]
            d = (wa[:, None] * wb[None, :] * distance[np.ix_(ca, cb)]).sum() / (wa.sum()
                                                                                 * wb.sum())
            sa, sb = set(np.flatnonzero(stories[ca].sum(0))), set(np.flatnonzero(
                stories[cb].sum(0)))
            shared = len(sa & sb)
            if shared >= min_shared and shared > max_shared * min(len(sa), len(sb)):
                continue
            if d <= threshold and (best is None or d < best[0]):
                best = (d, a, b)
        if best is None:
            break
        _, a, b = best
        clusters[a] += clusters.pop(b)
    labels = np.empty(len(distance), dtype=np.int64)
    for c, members in enumerate(clusters):
        labels[members] = c
    return labels


def _same_partition(a, b) -> bool:
    return len(set(zip(a.tolist(), b.tolist(), strict=True))) == len(set(a.tolist())) \
        == len(set(b.tolist()))


@pytest.mark.parametrize("seed", range(4))
def test_constrained_linkage_is_the_greedy_definition(seed):
    rng = np.random.default_rng(seed)
    n, m = 40, 70 + seed  # more than 64 stories: two words a bitset
    distance = squareform(pdist(rng.normal(size=(n, 3))))
    weights = rng.integers(1, 4, size=n).astype(float)
    stories = (rng.random((n, m)) < 0.04).astype(float)
    stories[np.arange(n), rng.integers(m, size=n)] = 1.0
    for max_shared, min_shared in ((0.3, 1), (0.5, 2), (1.0, 1)):
        labels = average_linkage_labels(distance, 1.6, weights, sp.csr_matrix(stories),
                                        max_shared, min_shared)
        reference = _greedy(distance, weights, stories, 1.6, max_shared, min_shared)
        assert _same_partition(labels, reference)
    # the constraint changes something here, or the cross-check proves little
    assert not _same_partition(average_linkage_labels(distance, 1.6, weights,
                                                      sp.csr_matrix(stories), 0.3),
                               average_linkage_labels(distance, 1.6, weights))


def test_two_points_of_one_story_never_merge():
    distance = np.array([[0.0, 0.1, 0.9], [0.1, 0.0, 0.9], [0.9, 0.9, 0.0]])
    stories = sp.csr_matrix(np.array([[1, 0], [1, 0], [0, 1]]))
    assert average_linkage_labels(distance, 1.0).tolist() == [0, 0, 0]
    # 0 and 1 are told by one story: 0 joins 2 instead, and {0, 2} may not take 1 either
    assert average_linkage_labels(distance, 1.0, None, stories, 0.5).tolist() == [0, 1, 0]


def test_bad_constraint_arguments():
    with pytest.raises(ValueError, match="max_shared_stories must be in"):
        average_linkage_labels(np.zeros((2, 2)), 1.0, max_shared_stories=1.5)
    with pytest.raises(ValueError, match="needs stories"):
        average_linkage_labels(np.zeros((2, 2)), 1.0, max_shared_stories=0.5)
    with pytest.raises(ValueError, match="min_shared_stories"):
        ClusteringConfig(min_shared_stories=0)


def test_going_in_and_out_are_two_events(spacy_parser):
    shop = read_stories_text(SHOP, "<shop>")
    unconstrained = replace(ClusteringConfig(), max_shared_stories=1.0, same_story_penalty=0.0,
                            position_penalty=0.0)
    merged = cluster_events(shop, unconstrained, parser=spacy_parser)
    split = cluster_events(shop, replace(unconstrained, max_shared_stories=0.2),
                           parser=spacy_parser)

    def shop_events(clustering):
        return [{s.text.split(maxsplit=1)[1] for s in e.sentences} for e in clustering.events
                if any("shop" in s.text for s in e.sentences)]

    assert shop_events(merged) == [{"walked into the shop.", "walked out of the shop."}]
    assert sorted(shop_events(split), key=sorted) == [{"walked into the shop."},
                                                      {"walked out of the shop."}]


def test_negation_complement_and_adjectives_from_the_parse(spacy_parser):
    gave, would_not, refused, strong, weak = parse_sentences(
        ["The nurse gave him a ticket.", "The nurse would not give him a ticket.",
         "The nurse declined to give him a ticket.", "He bought the red apples.",
         "He bought some green apples."], ["1"] * 5, spacy_parser)
    assert not gave.negated and would_not.negated and not refused.negated
    assert refused.verb == "decline" and refused.complement == "give"
    assert strong.modifiers == ("red",) and weak.modifiers == ("green",)
    assert gave.key != would_not.key


def test_contrasts_split_events_that_share_their_words(spacy_parser):
    text = "\n\n".join(
        f"{name} went to the market.\n"
        f"{name} bought the {'red' if i % 2 else 'green'} apples.\n"
        f"The clerk {'gave' if i % 3 else 'would not give'} {name} a receipt.\n"
        f"{name} went home."
        for i, name in enumerate(("Ana", "Ben", "Cleo", "Dan", "Eve", "Finn", "Gus", "Hal",
                                  "Ida", "Jo", "Kim", "Lu")))
    corpus = read_stories_text(text, "<market>")
    plain = replace(ClusteringConfig(), contrast_penalty=0.0)
    space = sentence_space(corpus, plain, spacy_parser)
    added = space.distance(ClusteringConfig()) - space.distance(plain)
    point = {s.text.split(maxsplit=1)[1]: space.point_of[i]
             for i, s in enumerate(space.sentences)}
    red, green = point["bought the red apples."], point["bought the green apples."]
    gave, refused = point["clerk gave Ben a receipt."], point["clerk would not give Ana a receipt."]
    home = point["went home."]
    assert added[red, green] == pytest.approx(0.3) and added[gave, refused] == pytest.approx(0.3)
    assert added[red, home] == added[gave, home] == added[red, gave] == pytest.approx(0.0)

    def groups(clustering):
        return sorted(sorted({s.text.split()[2] if "clerk" in s.text else s.text.split()[3]
                              for s in e.sentences})
                      for e in clustering.events
                      if any("apples" in s.text or "receipt" in s.text for s in e.sentences))

    assert groups(cluster_events(corpus, plain, space=space)) == [["gave", "would"],
                                                                 ["green", "red"]]
    strong = replace(ClusteringConfig(), contrast_penalty=1.0)
    assert groups(cluster_events(corpus, strong, space=space)) == [["gave"], ["green"],
                                                                  ["red"], ["would"]]
