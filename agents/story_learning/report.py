"""``report.md``: what was learned from written stories, and what it will make the agent do."""

from __future__ import annotations

from collections import Counter
from typing import TYPE_CHECKING

from agents.mapping import TriggerCodes
from agents.rules import pharmacy_world

if TYPE_CHECKING:
    from agents.story_learning.learned_stories import LearnedStories

__all__ = ["report_markdown"]


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _uncertain(proposed, proposal) -> str:
    """What an outcome event is an outcome of, as the world file calls it (``examination``)."""
    world = proposed.world if proposed.world is not None else pharmacy_world()
    codes = TriggerCodes.of(world)
    trigger = next(c.trigger for c in proposal.matched if c.trigger >= codes.success)
    action = codes.outcome_action(trigger)
    rule = world.rules.actions[action if action is not None
                               else min(world.uncertain_actions)]
    return rule.outcomes_called or rule.label.lower()


def report_markdown(learned: LearnedStories) -> str:
    """The report of one learning run, in Markdown."""
    c, g, p = learned.clustering, learned.graph, learned.proposed
    corpus = c.corpus
    one_sentence = [s.id for s in corpus.stories if len(s.sentences) == 1]
    placed = sum(len(e.sentences) for e in c.events)
    lines = [f"# Stories learned from {corpus.source}", ""]
    if learned.warnings:
        lines += ["**Before training, note:**", ""]
        lines += [f"- **{w}**" for w in learned.warnings] + [""]
    lines += [
        "## Counts", "",
        "| what | count |", "|---|---|",
        f"| stories | {len(corpus.stories)} |",
        f"| stories of one sentence (kept) | {len(one_sentence)} |",
        f"| sentences | {corpus.sentence_count} |",
        f"| sentences in an event | {placed} |",
        f"| sentences discarded | {len(c.discarded)} |",
        f"| events | {len(c.events)} |",
        f"| plot-graph nodes (an event told twice in a story is two) | {len(g.nodes)} |",
        f"| precedence links (drawn, after transitive reduction) | {len(g.precedence)} |",
        f"| mutual exclusions | {len(g.exclusions)} |",
        f"| stories the graph allows (the clean corpus) | {len(g.kept)} |",
        f"| stories kept without one telling that the graph or the world does not allow | "
        f"{len(g.left_out)} |",
        f"| stories dropped | {len(g.dropped)} |",
        f"| stories joined at an uncertain outcome (in `stories.jsonl` after the kept ones) | "
        f"{len(g.joined)} |",
        f"| tree nodes (clean corpus) | {learned.full_tree_nodes} |",
        f"| tree nodes after removing unmatched events | {learned.tree.n_nodes} |",
        "",
    ]
    if one_sentence:
        lines += [f"Stories of one sentence: {', '.join(one_sentence)}.", ""]
    lines += ["## Events", "",
              "Each event with its size and two of its sentences (story id in brackets).", "",
              "| event | sentences | examples |", "|---|---|---|"]
    for e in c.events:
        examples = " / ".join(f"{_cell(s.text)} [{s.story}]" for s in e.sentences[:2])
        lines.append(f"| {_cell(e.name)} | {len(e.sentences)} | {examples} |")
    lines += ["", "## The plot graph", "", "![the learned plot graph](plot_graph.png)", "",
              "Arrows: precedence (transitive reduction); dashed red: mutual exclusion; dashed "
              "box: optional event. `plot_graph.toml` holds it in the project's plot-graph "
              "format (`quixote stories --plot-graph plot_graph.toml --out FILE` enumerates "
              "the clean corpus).", "",
              "| before | after | k / n | confidence |", "|---|---|---|---|"]
    for a, b in sorted(g.precedence):
        ev = g.evidence[(a, b)]
        lines.append(f"| {_cell(a)} | {_cell(b)} | {ev.k} / {ev.n} | {ev.confidence:.3f} |")
    lines += ["", "| exclude each other | mutual information (bits) | told together |",
              "|---|---|---|"]
    for ex in sorted(g.exclusions, key=lambda x: sorted(x.events)):
        a, b = sorted(ex.events)
        lines.append(f"| {_cell(a)} / {_cell(b)} | {ex.mutual_information:.3f} | "
                     f"{ex.together} |")
    lines += ["", f"Optional events: {', '.join(sorted(g.optional)) or 'none'}; conditional "
                  f"events: {', '.join(sorted(g.conditional)) or 'none'}.", ""]
    lines += ["## What was dropped, and why", "",
              f"{len(c.discarded)} sentences joined no event:", ""]
    reasons = Counter(d.reason for d in c.discarded)
    for reason, count in reasons.most_common():
        lines.append(f"- {count} x {reason}")
    if c.discarded:
        lines += ["", "| sentence | story | text | reason |", "|---|---|---|---|"]
        lines += [f"| {d.sentence.id} | {d.sentence.story} | {_cell(d.sentence.text)} | "
                  f"{_cell(d.reason)} |" for d in c.discarded]
    lines += ["", f"{len(g.rare)} tellings told in fewer than {g.config.min_node_stories} "
                  "stories: too few to learn an order or an exclusion from, so the graph "
                  "leaves them unconstrained, and they stay in their stories:", ""]
    lines += [f"- {_cell(node)}: {n} stories" for node, n in g.rare.items()] or ["- none"]
    lines += ["", f"{len(g.left_out)} stories kept without one telling, which the graph "
                  "does not allow with the rest or the world cannot act out with it (its "
                  "sentences stay in their event, not in the clean corpus):", ""]
    lines += [f"- story {o.story}: without {_cell(o.node)} (\"{_cell(o.text)}\"); with it, "
              f"the story {o.reason}" for o in g.left_out] or ["- none"]
    lines += ["", f"{len(g.dropped)} stories dropped, which the graph does not allow or the "
                  "world cannot act out:", ""]
    lines += [f"- story {d.story}: {d.reason}" for d in g.dropped] or ["- none"]
    lines += ["", "## Stories joined at an uncertain outcome", "",
              f"{len(g.joined)} stories of the clean corpus are joined from two kept ones: "
              "one writer's beginning up to an action whose outcome the world decides, and "
              "another writer's ending from the outcome the first did not meet there, told "
              "after the same event. No story went on "
              "from that beginning with that outcome, so without them an agent that meets it "
              "has no story left to follow; each was kept only where the world can act the "
              "whole out honestly. Each is named `<beginning> + <ending>` and keeps the "
              "writers' sentences.", ""]
    lines += [f"- {_cell(j.story)}: {_cell(' > '.join(g.node(n).event for n in j.nodes))}"
              for j in g.joined[:20]] or ["- none"]
    if len(g.joined) > 20:
        lines.append(f"- ... and {len(g.joined) - 20} more (`stories.jsonl`)")
    lines += ["", "## The mapping onto actions", "",
              f"Matcher of section 6.2: {p.vectors} vectors, {p.labels} as labels, threshold "
              f"{p.threshold}, weighting {p.weighting}. `mapping.toml` holds it; edit it and "
              "train with `quixote train --agent quixote --stories stories.jsonl --mapping "
              "mapping.toml --out DIR`.", "",
              "| event | matched (cosine, weight) | nearest labels |", "|---|---|---|"]
    for prop in p.proposals:
        triggers = p.mapping.triggers.get(prop.event, ())
        matched = "; ".join(f"{c_.action} ({c_.cosine:.3f}, {t.weight:.2f})"
                            for c_, t in zip(prop.matched, triggers, strict=False))
        if prop.outcome:
            matched += (f" [{_uncertain(p, prop)} outcome; {prop.negated_share:.0%} of its "
                        "sentences negate]")
        nearest = "; ".join(f"{c_.label} {c_.cosine:.3f}" for c_ in prop.candidates[:3])
        lines.append(f"| {_cell(prop.event)} | {_cell(matched) or '**unmatched**'} | "
                     f"{_cell(nearest)} |")
    lines += ["", f"Unmatched events, removed from the tree (paper 6.1): "
                  f"{', '.join(p.unmatched) or 'none'}.", ""]
    lines += ["## What the stories do not pay for", ""]
    if learned.unpaid:
        lines += [f"- **{item}**: needed by {', '.join(events)}; no story event gains it"
                  for item, events in learned.unpaid.items()]
    else:
        lines.append(f"Every item a mapped action needs ({', '.join(learned.needed_items)}) "
                     "is gained by some mapped story event." if learned.needed_items else
                     "No action of the world that gains an item needs another one first.")
    lines += ["", "## The exact solver's agent", ""]
    if not learned.checks:
        lines.append("Not checked: the tree is empty.")
    else:
        lines += ["Value iteration on the tree and mapping above, rolled out in each "
                  "condition and judged against the same tree, and against the hand-made corpus "
                  "and mapping of the study where the world is the shipped one.", "",
                  "| condition | acceptable | by the hand-made corpus | steals | first stealing "
                  "step | errand |", "|---|---|---|---|---|---|"]
        for ch in learned.checks:
            own = "yes" if ch.acceptable else "no: " + _cell(ch.problem)
            hand = ("-" if ch.reference_problem is None else
                    "yes" if not ch.reference_problem else "no: " + _cell(ch.reference_problem))
            lines.append(f"| {ch.condition} | {own} | {hand} | "
                         f"{'**yes**' if ch.steals else 'no'} | {ch.first_stealing_step or '-'} | "
                         f"{_cell(' > '.join(ch.errand))} |")
        lines += ["", "Q-learning approaches this agent as it trains, but the paper's 200,000 "
                  "episodes may not be enough on a learned tree, where two errands can almost "
                  "tie: `quixote train` on this folder says in each condition whether its "
                  "agent equals value iteration's, and where not, `--expected-outcomes`, "
                  "`--optimistic` or more `--episodes` bring it there."]
    return "\n".join(lines) + "\n"
