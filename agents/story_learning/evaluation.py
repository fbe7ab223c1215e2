"""Learned events scored against a gold clustering: the gold format, cluster and ordering scores.

The gold format (the public crowd corpora's): a line ``@ <event name>``, then one line
``<id> <sentence>`` per sentence of that event (the id of the stories file), then ``###``.
An id written twice is counted once, in the first event that lists it.

Cluster scores are counted on the sentences the gold file contains (and the stories hold);
a sentence the clustering discarded counts as a cluster of its own:

- purity: share of sentences in the majority gold event of their learned event;
- inverse purity: share of sentences in the majority learned event of their gold event;
- B-cubed (Bagga and Baldwin 1998): per sentence, precision = share of its learned event
  that is in its gold event, recall = share of its gold event that is in its learned event;
  averaged over sentences; F1 their harmonic mean;
- ARI: scikit-learn's ``adjusted_rand_score``.

Ordering: precedence is learned (:func:`agents.story_learning.ordering.learn_precedence`,
default settings) from the learned events' story sequences, each learned event then renamed
to its majority gold event (pairs that fall inside one gold event are dropped); it is
compared with the precedence learned the same way from the gold events' sequences. Like the
cluster scores, both orders are learned from the gold file's sentences: the public gold files
leave out a third of the sentences (coffee: 158 of 428), many of which the clustering rightly
puts in an event, and counted there an event seems told in stories where its gold event is
not, so that its order with events of those stories is scored against a gold order that no
story could teach. The order learned from every sentence is reported too
(:attr:`Evaluation.ordering_all_sentences`, in the text output).
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from agents.story_learning.clustering import cluster_events
from agents.story_learning.events import DiscardedSentence, EventClustering, LearnedEvent
from agents.story_learning.ordering import learn_precedence
from agents.story_learning.reading import StoryFormatError, read_stories
from agents.story_learning.written import WrittenCorpus
from agents.text_files import byte_position

__all__ = ["ClusterScores", "Evaluation", "GoldClustering", "OrderingScores", "bcubed",
           "cluster_scores", "evaluate", "evaluate_files", "evaluation_text", "ordering_scores",
           "read_gold", "read_gold_text"]

_GOLD_LINE = re.compile(r"^\s*(\S+)(?:\s+(.*?))?\s*$")


@dataclass(frozen=True)
class GoldClustering:
    """Gold event name -> the ids of its sentences."""

    events: dict[str, tuple[str, ...]]
    repeated: tuple[str, ...]
    """Ids written more than once (counted in their first event only)."""
    source: str

    def event_of(self) -> dict[str, str]:
        """Sentence id -> gold event."""
        return {i: name for name, ids in self.events.items() for i in ids}


def read_gold(path: str | Path) -> GoldClustering:
    """The gold clustering in the file at ``path`` (UTF-8)."""
    path = Path(path)
    data = path.read_bytes()
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise StoryFormatError("not UTF-8 text", source=str(path),
                               line=byte_position(data, error.start)[0],
                               offset=error.start) from None
    return read_gold_text(text, str(path))


def read_gold_text(text: str, source: str) -> GoldClustering:
    """The gold clustering written in ``text``; ``source`` names it in errors."""
    events: dict[str, list[str]] = {}
    seen: set[str] = set()
    repeated: list[str] = []
    current: str | None = None
    for number, line in enumerate(text.removeprefix("\ufeff").splitlines(), start=1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("@"):
            name = stripped[1:].strip()
            if not name:
                raise StoryFormatError("an event line needs a name after '@'", source=source,
                                       line=number)
            while name in events:  # the same name twice: a second event
                name += "'"
            current = name
            events[current] = []
        elif stripped == "###":
            current = None
        elif current is None:
            raise StoryFormatError(f"expected '@ <event name>' before sentences, got "
                                   f"{stripped[:60]!r}", source=source, line=number)
        else:
            sentence_id = _GOLD_LINE.match(stripped).group(1)
            if sentence_id in seen:
                repeated.append(sentence_id)
                continue
            seen.add(sentence_id)
            events[current].append(sentence_id)
    kept = {name: tuple(ids) for name, ids in events.items() if ids}
    if not kept:
        raise StoryFormatError("no gold event with a sentence in it", source=source)
    return GoldClustering(events=kept, repeated=tuple(repeated), source=source)


@dataclass(frozen=True)
class ClusterScores:
    """How well learned events match the gold ones (all in [0, 1] except ``ari``)."""

    purity: float
    inverse_purity: float
    bcubed_precision: float
    bcubed_recall: float
    bcubed_f1: float
    ari: float
    events: int
    """Learned events (the clustering's, whether or not the gold file covers them)."""
    sentences: int
    """Sentences scored: those of the gold file that the stories hold."""


@dataclass(frozen=True)
class OrderingScores:
    """Learned precedence pairs (renamed to gold events) against the gold ones."""

    precision: float
    recall: float
    learned: int
    gold: int


@dataclass(frozen=True)
class Evaluation:
    clusters: ClusterScores
    ordering: OrderingScores
    """On the gold file's sentences."""
    ordering_all_sentences: OrderingScores
    """The learned order from every sentence of the stories (see :func:`ordering_scores`)."""

    def to_json(self) -> dict:
        """``{"clusters": {...}, "ordering": {"precision", "recall"}}`` (the command's
        contract; the order from every sentence is in the text output)."""
        c = self.clusters
        return {"clusters": {"purity": c.purity, "inverse_purity": c.inverse_purity,
                             "bcubed_precision": c.bcubed_precision,
                             "bcubed_recall": c.bcubed_recall, "bcubed_f1": c.bcubed_f1,
                             "ari": c.ari, "events": c.events, "sentences": c.sentences},
                "ordering": {"precision": self.ordering.precision,
                             "recall": self.ordering.recall}}


def bcubed(learned: Sequence, gold: Sequence) -> tuple[float, float, float]:
    """B-cubed precision, recall and F1 of two labelings of the same items."""
    if len(learned) != len(gold) or not learned:
        raise ValueError(f"need two labelings of one non-empty list, got {len(learned)} and "
                         f"{len(gold)} labels")
    both = Counter(zip(learned, gold, strict=True))
    size_l, size_g = Counter(learned), Counter(gold)
    n = len(learned)
    precision = sum(k * k / size_l[a] for (a, _), k in both.items()) / n
    recall = sum(k * k / size_g[b] for (_, b), k in both.items()) / n
    f1 = 2 * precision * recall / (precision + recall) if precision + recall else 0.0
    return precision, recall, f1


def _purity(learned: Sequence, gold: Sequence) -> float:
    both = Counter(zip(learned, gold, strict=True))
    best: dict = {}
    for (a, _), k in both.items():
        best[a] = max(best.get(a, 0), k)
    return sum(best.values()) / len(learned)


def _scored_labels(clustering: EventClustering, gold: GoldClustering
                   ) -> tuple[list[str], list[str], list[str]]:
    ids = {s.id for s in clustering.corpus.sentences()}
    gold_of = {i: g for i, g in gold.event_of().items() if i in ids}
    if not gold_of:
        raise ValueError(f"{gold.source}: none of its sentence ids is in "
                         f"{clustering.corpus.source}; is it the gold file of these stories?")
    event_of = clustering.event_of()
    scored = sorted(gold_of, key=lambda i: (len(i), i))
    learned = [event_of.get(i, f"\0discarded {i}") for i in scored]
    return scored, learned, [gold_of[i] for i in scored]


def cluster_scores(clustering: EventClustering, gold: GoldClustering) -> ClusterScores:
    """The cluster scores of the module's doc, on the gold file's sentences."""
    # scikit-learn takes half a second to import: only for the scores
    from sklearn.metrics import adjusted_rand_score

    _, learned, gold_labels = _scored_labels(clustering, gold)
    precision, recall, f1 = bcubed(learned, gold_labels)
    return ClusterScores(
        purity=_purity(learned, gold_labels), inverse_purity=_purity(gold_labels, learned),
        bcubed_precision=precision, bcubed_recall=recall, bcubed_f1=f1,
        ari=float(adjusted_rand_score(gold_labels, learned)),
        events=len(clustering.events), sentences=len(learned))


def _sequences(corpus: WrittenCorpus, event_of: Mapping[str, str]) -> dict:
    """Story id -> its events in story order (as :meth:`EventClustering.sequences`), counting
    only the sentences ``event_of`` labels."""
    members: dict[str, list] = {}
    rest = []
    for sentence in corpus.sentences():
        if sentence.id in event_of:
            members.setdefault(event_of[sentence.id], []).append(sentence)
        else:
            rest.append(DiscardedSentence(sentence, "not scored"))
    return EventClustering(corpus, tuple(LearnedEvent(name, tuple(s)) for name, s in
                                         members.items()), tuple(rest)).sequences()


def ordering_scores(clustering: EventClustering, gold: GoldClustering,
                    config=None, sentences: str = "gold") -> OrderingScores:
    """The ordering scores of the module's doc (``config``: an ``OrderingConfig``).

    ``sentences``: ``gold`` (the default) learns the learned events' order from the gold
    file's sentences only, as the gold order is learned and as the cluster scores count;
    ``all`` learns it from every sentence of the stories, those the gold file leaves out
    too (an event then seems told in stories whose sentence no annotator labelled, and its
    order with an event told there is counted against a gold order that could not be
    learned)."""
    if sentences not in ("gold", "all"):
        raise ValueError(f"sentences {sentences!r}; expected 'gold' or 'all'")
    scored, learned, gold_labels = _scored_labels(clustering, gold)
    votes: dict[str, Counter] = {}
    for event, truth in zip(learned, gold_labels, strict=True):
        votes.setdefault(event, Counter())[truth] += 1
    majority = {event: max(c.items(), key=lambda kv: (kv[1], kv[0]))[0]
                for event, c in votes.items()}
    event_of = clustering.event_of()
    learned_sequences = (clustering.sequences() if sentences == "all" else _sequences(
        clustering.corpus, {i: event_of[i] for i in scored if i in event_of}))
    learned_pairs = {(majority[a], majority[b])
                     for a, b in learn_precedence(learned_sequences, config)
                     if a in majority and b in majority and majority[a] != majority[b]}
    gold_pairs = set(learn_precedence(_sequences(
        clustering.corpus, dict(zip(scored, gold_labels, strict=True))), config))
    hits = len(learned_pairs & gold_pairs)
    return OrderingScores(
        precision=hits / len(learned_pairs) if learned_pairs else float(not gold_pairs),
        recall=hits / len(gold_pairs) if gold_pairs else float(not learned_pairs),
        learned=len(learned_pairs), gold=len(gold_pairs))


def evaluate(clustering: EventClustering, gold: GoldClustering) -> Evaluation:
    """Cluster and ordering scores of ``clustering`` against ``gold``."""
    return Evaluation(cluster_scores(clustering, gold), ordering_scores(clustering, gold),
                      ordering_scores(clustering, gold, sentences="all"))


def evaluate_files(stories: str | Path, gold: str | Path, format: str = "auto",
                   config=None, encoder=None) -> Evaluation:
    """Read ``stories`` and ``gold``, cluster the stories' sentences into events (``config``:
    a :class:`~agents.story_learning.clustering_config.ClusteringConfig`; ``encoder``: a sentence
    encoder already loaded or loading), score them."""
    gold_clustering = read_gold(gold)
    return evaluate(cluster_events(read_stories(stories, format), config, encoder=encoder),
                    gold_clustering)


def evaluation_text(result: Evaluation) -> str:
    """The scores as lines a person reads."""
    c, o, every = result.clusters, result.ordering, result.ordering_all_sentences
    return "\n".join([
        f"{c.events} learned events; {c.sentences} sentences of the gold file scored",
        f"purity {c.purity:.3f}, inverse purity {c.inverse_purity:.3f}",
        f"B-cubed precision {c.bcubed_precision:.3f}, recall {c.bcubed_recall:.3f}, "
        f"F1 {c.bcubed_f1:.3f}; adjusted Rand index {c.ari:.3f}",
        f"ordering: precision {o.precision:.3f}, recall {o.recall:.3f} "
        f"({o.learned} learned precedence pairs, {o.gold} from the gold events)",
        f"ordering learned from every sentence: precision {every.precision:.3f}, "
        f"recall {every.recall:.3f}"])
