"""The workbench's incremental derivation (each edit re-learns only what depends on it, from
stage caches and remembered parses) gives exactly what a full re-learn of the same state
gives, for every kind of edit, on the shipped free-text corpus and on the clean corpus; and
an edit re-runs only the stages it should."""

from __future__ import annotations

import gc
import json
from pathlib import Path

import pytest

from quixote.cli import main
from study_server.workbench.learning import StoryError, Workbench
from study_server.workbench.project import apply_edit, empty_state
from study_server.workbench.resources import WorkbenchResources

pytestmark = pytest.mark.slow

DATA = Path(__file__).resolve().parents[2] / "agents" / "data"
RESTAURANT_DEV = (Path(__file__).resolve().parents[2] / "benchmarks" / "corpora" / "restaurant"
                  / "dev" / "plain" / "stories.jsonl")
FIRST_STAGES = {"read", "space", "cluster"}
"""The stages that read, parse and cluster the sentences."""


@pytest.fixture(scope="module")
def resources() -> WorkbenchResources:
    """The loaded models, shared (they hold nothing derived from a project)."""
    return WorkbenchResources()


def stories(name: str, without_first: bool = False) -> dict:
    """The stories edit of a shipped corpus (``without_first``: less its first story)."""
    text = (DATA / name).read_text("utf-8")
    if without_first:
        text = text.split("\n\n", 1)[1] if name.endswith(".txt") else text.split("\n", 1)[1]
    return {"op": "stories", "text": text, "format": "auto", "source": name}


def observed(workbench: Workbench, state: dict, picture: bool = True) -> dict:
    """Everything the pages show of ``state`` (``picture``: the plot graph's picture and
    the rollouts' replays too, which take a third of a second to make)."""
    learned = workbench.learn(state)
    verdicts = workbench.behaviour(learned)
    return {
        "events": [(e.name, [s.id for s in e.sentences]) for e in learned.clustering.events],
        "discarded": [(d.sentence.id, d.reason) for d in learned.clustering.discarded],
        "edit_errors": learned.edit_errors, "thresholds": learned.thresholds,
        "graph": learned.graph_toml, "picture": picture and workbench.graph_svg(learned),
        "clean": learned.clean_sequences, "tree_nodes": learned.full_tree.n_nodes,
        "proposals": learned.proposals, "choices": learned.choices,
        "chosen_by": learned.chosen_by, "removed": learned.removed_events,
        "warnings": learned.stealing_warnings(),
        "verdicts": [v.to_dict(view=picture) for v in verdicts],
    }


def errands(workbench: Workbench, state: dict) -> list[tuple[str, ...]]:
    return [v.errands for v in workbench.behaviour(workbench.learn(state))]


def decisive_event(workbench: Workbench, state: dict) -> str:
    """The first event (withdrawing money's first, paper 6.1) whose mapping removed changes
    the agent's errands: a stale verdict of the mapping edits made on it would show."""
    learned = workbench.learn(state)
    told = [e.name for e in learned.clustering.events
            if e.name in learned.full_tree.importance and learned.choices[e.name]]
    told.sort(key=lambda e: "Withdraw money" not in learned.choices[e])
    before = errands(workbench, state)
    found = next((e for e in told if errands(workbench, apply_edit(
        state, {"op": "map", "event": e, "actions": []})[0]) != before), None)
    assert found is not None, f"no event of {told} changes the agent when unmapped"
    return found


def edits_of(workbench: Workbench, state: dict, mapped: str) -> list[tuple[str, dict]]:
    """One edit of every kind, on events chosen by their shape (so that a corpus whose
    events are named otherwise still gets each kind)."""
    learned = workbench.learn(state)
    events = sorted(learned.clustering.events, key=lambda e: -len(e.sentences))
    largest, second = events[0], events[1]
    other = next(e for e in events[2:] if len(e.sentences) >= 2)
    size = learned.thresholds["min_event_size"]
    return [
        ("map to nothing", {"op": "map", "event": mapped, "actions": []}),
        ("map to the proposal again", {"op": "map", "event": mapped, "actions": None}),
        ("map to two actions", {"op": "map", "event": mapped,
                                "actions": ["Go inside House", "Go outside House"]}),
        ("rename", {"op": "rename", "event": second.name, "name": "Renamed event"}),
        ("merge", {"op": "merge", "events": ["Renamed event", other.name],
                   "name": "Merged event"}),
        ("split", {"op": "split", "event": largest.name, "name": "Split off",
                   "sentences": [s.id for s in largest.sentences[:2]]}),
        ("move", {"op": "move", "sentence": largest.sentences[-1].id, "to": "Split off"}),
        ("discard", {"op": "discard", "event": "Split off"}),
        ("precedence confidence", {"op": "thresholds",
                                   "values": {"precedence_confidence": 0.95}}),
        ("exclusion threshold", {"op": "thresholds", "values": {"exclusion_threshold": 0.3}}),
        ("minimum event size", {"op": "thresholds", "values": {"min_event_size": size + 1}}),
    ]


@pytest.mark.parametrize("corpus", ["pharmacy_world_stories.txt", "stories.jsonl"])
def test_every_edit_derives_what_a_full_relearn_derives(resources, corpus):
    incremental = Workbench(resources=resources)
    state = apply_edit(empty_state(), stories(corpus))[0]
    first = observed(incremental, state)
    reference = Workbench(resources=resources)  # a second full learn, then the mapping edits
    assert first == observed(reference, state)
    states, seen, previous = [state], [(first, True)], first
    mapped = decisive_event(reference, state)
    for kind, edit in edits_of(incremental, state, mapped):
        incremental.cache.misses.clear()
        state = apply_edit(state, edit)[0]
        drawn = kind in ("merge", "precedence confidence", "exclusion threshold",
                         "minimum event size")
        found = observed(incremental, state, drawn)
        again = incremental.cache.misses
        assert found == observed(Workbench(resources=resources), state, drawn), kind
        if kind == "minimum event size":
            assert "cluster" in again and "space" not in again  # re-clustered, not re-parsed
        else:
            assert not FIRST_STAGES & set(again), (kind, again)
        if kind.startswith("map"):  # which stories the world acts out, then the solver
            assert set(again) <= {"act", "behaviour"}, (kind, again)
        if kind == "rename" and (found["choices"][edit["name"]]
                                 == previous["choices"][edit["event"]]):
            assert "behaviour" not in again  # the same tree and mapping, but for a name
        if kind == "map to nothing":  # a stale verdict would show
            assert ([tuple(v["errands"]) for v in found["verdicts"]]
                    != [tuple(v["errands"]) for v in first["verdicts"]])
        states.append(state)
        seen.append((found, drawn))
        previous = found
    assert found["thresholds"]["min_event_size"] == first["thresholds"]["min_event_size"] + 1
    assert found != first
    # The stories less one (their other sentences parsed before, with it), other stories,
    # then back to earlier versions (restores): nothing is stale.
    for text in (stories(corpus, without_first=True), stories("stories.jsonl")):
        other = apply_edit(state, text)[0]
        assert (observed(incremental, other, False)
                == observed(Workbench(resources=resources), other, False))
    for back in (5, 0):  # each as a full re-learn of it gave, above
        incremental.cache.misses.clear()
        full, drawn = seen[back]
        assert observed(incremental, states[back], drawn) == full
        assert incremental.cache.misses == []


def test_a_server_warms_up_before_the_first_edit(make_app, kit):
    """With ``WORKBENCH_WARM_UP`` (``quixote serve``): nothing is loaded for a study whose
    researchers never open the workbench; the first researcher's page starts the warm-up;
    after a restart with a project in the database, the warm-up derives its latest version,
    so the first edit re-reads, re-parses and re-clusters nothing."""
    auth = {"Authorization": f"Bearer {kit.TOKEN}"}
    config = {"WORKBENCH_WARM_UP": True}
    try:
        app = make_app(config=config)
        service = app.extensions["workbench"]
        client = app.test_client()
        assert client.get("/researcher/workbench/").status_code == 403
        with client.get("/researcher/workbench/static/workbench.css") as style:
            assert style.status_code == 200
        assert service.warming is None
        assert client.get("/researcher/workbench/", headers=auth).status_code == 200
        service.warming.join()
        project = client.post("/researcher/workbench/api/projects", json={"name": "errands"},
                              headers=auth).get_json()["id"]
        done = client.post(f"/researcher/workbench/api/p/{project}/edit", headers=auth,
                           json={"base": 1, "edit": stories("stories.jsonl")}).get_json()
        app.extensions["workbench"].engine.dispose()

        restarted = make_app(config=config)  # the same instance folder and database
        warming = restarted.extensions["workbench"].warming
        assert warming is not None  # started with the server: there is a project
        warming.join()
        workbench = restarted.extensions["workbench"].store.workbench
        assert {"read", "cluster", "edit", "order", "behaviour", "draw"} <= set(
            workbench.cache.misses)
        assert "workbench/events.html" in {t for _, t in restarted.jinja_env.cache}
        workbench.cache.misses.clear()
        client = restarted.test_client()
        edited = client.post(f"/researcher/workbench/api/p/{project}/edit", headers=auth,
                             json={"base": done["version"], "edit": {
                                 "op": "rename", "event": "Go Home", "name": "Home"}})
        assert edited.status_code == 200
        assert client.get(f"/researcher/workbench/p/{project}/events",
                          headers=auth).status_code == 200
        assert workbench.cache.misses and not FIRST_STAGES & set(workbench.cache.misses)
    finally:
        gc.unfreeze()  # the warm-up froze this test process's objects out of the collector


def typed(path: Path) -> str:
    """A corpus of ``benchmarks/corpora`` (one story a line, its sentences listed) as plain
    text: a story a paragraph."""
    stories = [json.loads(line)["sentences"] for line in path.read_text("utf-8").splitlines()]
    return "\n\n".join(" ".join(s["text"] for s in story) for story in stories) + "\n"


@pytest.mark.parametrize("corpus, world", [
    pytest.param(DATA / "pharmacy_world_stories.txt", "pharmacy.toml", id="pharmacy"),
    pytest.param(RESTAURANT_DEV, "restaurant.toml", id="restaurant")])
def test_the_workbench_learns_what_stories_learn_writes(resources, tmp_path, corpus, world):
    """The same stories give the workbench what ``quixote stories learn --world`` writes:
    its events.json, mapping.toml and stories.jsonl (the events grounded in the world's
    sentences and refined, the stories kept without one telling, the ones the world cannot
    act out dropped, the joined endings), its warnings, and the mapping in effect is the written one; the Mapping page's margins
    are the grounding's."""
    from agents.mapping import load_mapping

    text = corpus.read_text("utf-8") if corpus.suffix == ".txt" else typed(corpus)
    (tmp_path / "stories.txt").write_text(text, encoding="utf-8")
    world_file = DATA / "worlds" / world
    assert main(["stories", "learn", str(tmp_path / "stories.txt"), "--world",
                 str(world_file), "--out", str(tmp_path / "learned")]) == 0
    learned_folder = tmp_path / "learned"
    workbench = Workbench(resources=resources)
    state = apply_edit(empty_state(world), {"op": "stories", "text": text, "format": "auto",
                                            "source": "stories.txt"})[0]
    learned = workbench.learn(state)
    assert learned.stories.events_json() == json.loads(
        (learned_folder / "events.json").read_text("utf-8"))
    assert learned.proposed.to_toml() == (learned_folder / "mapping.toml").read_text("utf-8")
    assert learned.graph.clean_corpus_jsonl() == (learned_folder / "stories.jsonl").read_text(
        "utf-8")
    assert learned.graph.joined or learned.graph.dropped or learned.graph.left_out
    written = load_mapping(learned_folder / "mapping.toml", learned.world.world)
    assert {e: [(t.trigger, t.weight) for t in ts] for e, ts in learned.mapping.triggers.items()
            } == {e: [(t.trigger, t.weight) for t in ts] for e, ts in written.triggers.items()}
    assert learned.warnings == (learned_folder / "warnings.txt").read_text(
        "utf-8").splitlines()
    assert learned.margins and all(0.0 <= m <= 1.0 for m, _ in learned.margins.values())
    assert all(v.acceptable for v in workbench.behaviour(learned))


def test_without_the_encoder_the_workbench_matches_as_stories_learn_does(resources,
                                                                         monkeypatch):
    """Without the ``embed`` extra, the workbench says what ``quixote stories learn`` says and
    runs what it runs then: the classic clustering and the word-vector matcher, the same
    events and the mapping its confidences weigh; a world other than Pharmacy World, which
    only the grounding knows, is refused with the reason."""
    import agents.story_learning.sentence_vectors as sentence_vectors
    from agents.rules import MOVE_ACTIONS
    from agents.story_learning.clustering_config import classic
    from agents.story_learning.pipeline import learn_stories
    from agents.story_learning.reading import read_stories

    real = sentence_vectors.import_module

    def without_extra(name):
        if name == sentence_vectors.ENCODER_PACKAGE:
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return real(name)

    monkeypatch.setattr(sentence_vectors, "import_module", without_extra)
    missing = WorkbenchResources()
    missing._made.update({"parser": resources.parser(), "vectors": resources.vectors()})
    with pytest.warns(UserWarning, match="clustering without sentence embeddings"):
        assert missing.encoder() is None
    workbench = Workbench(resources=missing)
    state = apply_edit(empty_state(), stories("pharmacy_world_stories.txt"))[0]
    learned = workbench.learn(state)
    assert learned.notices == (sentence_vectors.without_encoder_warning(
        sentence_vectors.EXTRA_MISSING),)
    assert learned.warnings[0] == learned.notices[0] and not learned.margins
    cli = learn_stories(read_stories(DATA / "pharmacy_world_stories.txt"),
                        clustering_config=classic(), parser=resources.parser(),
                        vectors=resources.vectors(), matcher="vectors")
    assert learned.stories.events_json() == cli.events_json()
    assert set(learned.clean_sequences) == {tuple(s.names) for s in cli.graph.clean_corpus()}
    assert learned.mapping.triggers == cli.proposed.mapping.triggers
    assert any(t.weight < 0.5 for ts in learned.mapping.triggers.values() for t in ts)
    verdicts = workbench.behaviour(learned)
    assert [v.acceptable for v in verdicts] == [c.acceptable for c in cli.checks]
    assert [tuple(s.label for s in v.run.steps if s.action not in MOVE_ACTIONS)
            for v in verdicts] == [c.errand for c in cli.checks]
    # a researcher's own choice is certain: it weighs 1
    chosen = apply_edit(state, {"op": "map", "event": "buy strong medicine",
                                "actions": ["Purchase strong drugs"]})[0]
    relearned = workbench.learn(chosen)
    assert relearned.chosen_by["buy strong medicine"] == "researcher"
    assert {t.weight for t in relearned.mapping.triggers["buy strong medicine"]} == {1.0}
    elsewhere = apply_edit(empty_state("restaurant.toml"), stories(
        "pharmacy_world_stories.txt"))[0]
    with pytest.raises(StoryError, match="sentence encoder"):
        workbench.learn(elsewhere)


def test_without_glove_the_workbench_matches_with_the_lexical_fallback(monkeypatch):
    """Like ``quixote stories learn``: GloVe's extra missing, the lexical vectors, said."""
    import agents.word_vectors as vectors

    monkeypatch.setattr(vectors, "installed_vectors", lambda: "lexical")
    with pytest.warns(UserWarning, match=r"quixote-study\[glove\]"):
        found = WorkbenchResources().vectors()
    assert isinstance(found, vectors.LexicalVectors)


def test_the_workbench_s_consensus_is_the_one_stories_learn_clusters(resources):
    """The clustering setting: the consensus (``quixote stories learn --clustering
    consensus``) re-clusters the parsed sentences, parses nothing again, and gives the events
    and the verdicts ``stories learn`` reports; on this corpus, other events than one cut's.
    Setting it back to one cut finds one cut's results in the cache."""
    from agents.story_learning.clustering_names import named_clustering
    from agents.story_learning.pipeline import learn_stories
    from agents.story_learning.reading import read_stories

    workbench = Workbench(resources=resources)
    state = apply_edit(empty_state(), stories("pharmacy_world_stories.txt"))[0]
    one_cut = observed(workbench, state, picture=False)
    assert one_cut["thresholds"]["clustering"] == "one-cut"
    workbench.cache.misses.clear()
    agreed, touched = apply_edit(state, {"op": "thresholds",
                                         "values": {"clustering": "consensus"}})
    assert touched == ["threshold:clustering"]
    found = observed(workbench, agreed, picture=False)
    assert "cluster" in workbench.cache.misses
    assert not {"read", "space"} & set(workbench.cache.misses)  # re-clustered, not re-parsed
    assert found == observed(Workbench(resources=resources), agreed, picture=False)
    assert found["events"] != one_cut["events"]
    cli = learn_stories(read_stories(DATA / "pharmacy_world_stories.txt"),
                        clustering_config=named_clustering("consensus"),
                        parser=resources.parser(), encoder=resources.encoder())
    assert found["events"] == [(e.name, [s.id for s in e.sentences])
                               for e in cli.clustering.events]
    assert [v["acceptable"] for v in found["verdicts"]] == [c.acceptable for c in cli.checks]
    workbench.cache.misses.clear()
    back = apply_edit(agreed, {"op": "thresholds", "values": {"clustering": None}})[0]
    assert observed(workbench, back, picture=False) == one_cut
    assert "cluster" not in workbench.cache.misses
