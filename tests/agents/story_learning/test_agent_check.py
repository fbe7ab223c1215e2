"""The exact agent's check says where a stealing agent had left the stories: the story that
no writer told and that would teach it."""

from __future__ import annotations

from agents.scenario import Scenario
from agents.story_learning.agent_check import exact_agent_checks
from agents.tree import TrajectoryTree


def test_a_stealing_agent_is_told_where_its_stories_stop():
    hand_made = Scenario()
    honest = [s.names for s in hand_made.stories if "Buy Weak Drugs" not in s.names]
    tree = TrajectoryTree.from_stories(honest)  # no story tells both refusals to their end
    checks = {c.condition: c for c in exact_agent_checks(hand_made.world, tree,
                                                         hand_made.mapping)}
    assert not checks["C1"].steals and checks["C1"].untold_there == ""
    c3 = checks["C3"]
    assert c3.steals
    node = tree.follow(c3.stories_stop)
    assert node is not None  # the story the agent had followed
    assert c3.told_next == tuple(tree.events[c] for c in tree.children[node])
    assert c3.stories_stop.count("Not Receive Prescription") == 1  # refused once: C3 refuses
    assert "Receive Prescription" in c3.told_next                  # twice, no story goes on
    assert c3.untold_there == (f"after '{' > '.join(c3.stories_stop)}', where the stories go "
                               "on only with " + ", ".join(f"'{e}'" for e in c3.told_next))
