"""A story the world cannot act out with one misread telling is kept without it."""

from __future__ import annotations

from agents.scenario import Scenario
from agents.stories import Story, StoryEvent
from agents.story_learning.known_events import clustering_of_corpus
from agents.story_learning.ordering import learn_plot_graph
from agents.story_learning.pipeline import without_unactable_stories

ERRAND = ("Leave House", "Go To Clinic", "Get Examined", "Receive Prescription", "Leave Clinic",
          "Go To Bank", "Withdraw Money", "Leave Bank", "Go To Pharmacy", "Buy Strong Drugs",
          "Leave Pharmacy", "Go Home")


def _story(*names: str) -> Story:
    return Story(tuple(StoryEvent(n, n.lower() + ".") for n in names))


def test_a_story_one_telling_makes_unactable_is_kept_without_it_and_others_dropped():
    hand_made = Scenario()
    again = _story(*ERRAND, "Leave House")  # "Hooray!" read as leaving home, after coming home
    # never at the bank: leaving out the purchase leaves a story that never ends the errand,
    # and nothing left out gives the money, so no one telling repairs it
    unpaid = _story(*(e for e in ERRAND if "Bank" not in e and e != "Withdraw Money"))
    graph = learn_plot_graph(clustering_of_corpus([_story(*ERRAND)] * 8 + [again, unpaid]))
    assert [k.story for k in graph.kept] == [str(i) for i in range(1, 11)]  # the order allows
    acted = without_unactable_stories(graph, hand_made.mapping, hand_made.world)
    [out] = acted.left_out
    assert (out.story, out.node, out.text) == ("9", "Leave House (2)", "leave house.")
    assert out.reason == ("cannot be acted out: 'Leave House' can never follow 'Go Home' in "
                          "the world")
    assert {k.story: k.nodes for k in acted.kept}["9"] == ERRAND
    assert [(d.story, d.reason.split(":")[0]) for d in acted.dropped] == [
        ("10", "the world cannot act it out")]
