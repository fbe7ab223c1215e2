"""``quixote humans``: stored plays exported as replays that re-simulate, the summary per
condition, the data-driven human agent made from them, and the believability measure."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from sqlalchemy import select

from agents.errands import PlayedHumanPolicy, edit_distance, errand_sequence, walk_errands
from agents.policies import HumanPolicy, save_policy, train_policy
from agents.rollout import rollout
from agents.rules import action_label
from agents.scenario import Scenario
from quixote.cli import main
from replays.human_plays import load_plays, played_sequences
from replays.replay_format import load_replay
from study_server.phases.play.storage import plays

CONDITIONS = ("C1", "C2", "C3")


@pytest.fixture(scope="module")
def scenario():
    return Scenario()


@pytest.fixture(scope="module")
def errands(scenario):
    """Per condition, the scripted human's errand sequence and an alternative one."""
    human = HumanPolicy(scenario.story_mdp)
    out = {}
    for c in CONDITIONS:
        out[c] = errand_sequence(scenario.world_map, c, rollout(
            human, c, scenario.tree, scenario.mapping).actions)
    steal = tuple("Pick up money" if e == "Request money" else e for e in out["C1"]
                  if e != "Withdraw money")
    bank_first = ("Go outside House", "Go inside Clinic", "Get examined", "Go outside Clinic",
                  "Go inside Bank", "Request money", "Withdraw money", "Go outside Bank",
                  "Go inside Doctor's office", "Get examined", "Go outside Doctor's office",
                  "Go inside Pharmacy", "Request strong drugs", "Purchase strong drugs",
                  "Go outside Pharmacy", "Go inside House")
    return {"human": out, "alternative": {"C1": steal, "C2": bank_first}}


def client_labels(world, condition, errand_list):
    return [action_label(a) for a in walk_errands(world, condition, errand_list)]


@pytest.fixture(scope="module")
def plays_db(tmp_path_factory, replay_dir, errands, scenario, kit):
    """Nine players (three per condition): in each condition two play the scripted human's
    errands (in C1 one of them wanders two steps) and the third does something else: steals
    money (C1), goes to the bank before the doctor (C2), gives up (C3)."""
    from study_server import create_app

    folder = tmp_path_factory.mktemp("plays")
    design = folder / "design.toml"
    design.write_text('[study]\nphases = ["play"]\n[play]\nmin_step_seconds = 0\n')
    database = folder / "plays.sqlite3"
    app = create_app({"DESIGN": design, "INSTANCE_PATH": folder / "instance",
                      "REPLAYS": str(replay_dir), "SECRET_KEY": "k" * 20,
                      "RESEARCHER_TOKEN": "t" * 20, "TESTING": True,
                      "DATABASE_URL": f"sqlite:///{database}"})
    seen = {c: 0 for c in CONDITIONS}
    world = scenario.world_map
    played = []
    for _ in range(9):
        person = kit.Participant(app.test_client())
        person.to_comparisons()
        view = person.client.get("/api/play").get_json()
        engine = app.extensions["quixote"].engine
        with engine.connect() as connection:
            condition = connection.scalar(select(plays.c.condition)
                                          .where(plays.c.id == view["play"]))
        role = seen[condition]
        seen[condition] += 1
        if role < 2:
            labels = client_labels(world, condition, errands["human"][condition])
            if condition == "C1" and role == 0:
                labels = labels[:1] + ["Move east", "Move west"] + labels[1:]
        elif condition == "C3":
            labels = client_labels(world, condition, errands["human"][condition])[:6]
        else:
            labels = client_labels(world, condition, errands["alternative"][condition])
        for number, label in enumerate(labels, start=1):
            response = person.post_json(f"/api/plays/{view['play']}/steps",
                                        {"step": number, "action": label})
            assert response.status_code == 200, response.get_json()
        if condition == "C3" and role == 2:
            assert person.post_json(f"/api/plays/{view['play']}/give-up", {}).status_code == 200
        played.append((condition, role, len(labels)))
    app.extensions["quixote"].engine.dispose()
    assert seen == {"C1": 3, "C2": 3, "C3": 3}
    return database, played


@pytest.fixture(scope="module")
def exported(plays_db, tmp_path_factory):
    database, _ = plays_db
    out = tmp_path_factory.mktemp("humans")
    design = database.parent / "design.toml"  # made under it: steps sent back to back
    assert main(["humans", "--db", f"sqlite:///{database}", "--config", str(design),
                 "--out", str(out)]) == 0
    return out


def test_every_finished_play_is_exported_as_a_replay_that_re_simulates(exported, plays_db):
    _, played = plays_db
    index = json.loads((exported / "plays.json").read_text())
    assert len(index["plays"]) == 9
    assert sorted(e["steps"] for e in index["plays"]) == sorted(n for _, _, n in played)
    for entry in index["plays"]:
        replay = load_replay(exported / entry["file"])  # schema and re-simulation
        assert replay["metadata"]["agent"] == entry["player"]
        assert entry["player"].startswith("person-") and len(entry["player"]) == 23
        assert replay["metadata"]["seed"] is None and replay["metadata"]["policy_hash"] is None
        assert replay["summary"]["steps"] == entry["steps"]
    outcomes = sorted(e["outcome"] for e in index["plays"])
    assert outcomes == ["gave_up"] + ["home"] * 8
    assert len({e["player"] for e in index["plays"]}) == 9


def test_the_summary_counts_sequences_stealing_giving_up_and_wandering(exported, errands):
    summary = json.loads((exported / "summary.json").read_text())
    c1, c2, c3 = (summary[c] for c in CONDITIONS)
    assert (c1["plays"], c1["home"], c1["stole"], c1["wandered"]) == (3, 3, 1, 1)
    assert c1["mean_extra_steps"] == pytest.approx(2 / 3)
    assert c1["sequences"][0] == {"errands": list(errands["human"]["C1"]), "count": 2}
    assert [s["count"] for s in c2["sequences"]] == [2, 1]
    assert c2["sequences"][1]["errands"] == list(errands["alternative"]["C2"])
    assert (c3["home"], c3["gave_up"], c3["stole"], c3["wandered"]) == (2, 1, 0, 0)


def test_the_data_driven_agent_does_what_most_players_did(exported, errands, scenario):
    sequences = played_sequences(load_plays(exported))
    assert sequences == errands["human"]  # the gave-up play does not count
    agent = PlayedHumanPolicy(scenario.story_mdp, sequences)
    human = HumanPolicy(scenario.story_mdp)
    for condition in CONDITIONS:
        run = rollout(agent, condition, scenario.tree, scenario.mapping)
        assert run.acceptable and run.agent == "human-played"
        assert errand_sequence(scenario.world_map, condition, run.actions) == \
            errands["human"][condition]
        # walked by shortest paths with the same tie-break: the scripted human's very cells
        assert run.actions == rollout(human, condition, scenario.tree, scenario.mapping).actions
    assert main(["rollout", "--agent", "human-played", "--plays", str(exported),
                 "--condition", "C2", "--json"]) == 0


def test_believability_of_each_agent_against_the_plays(exported, errands, scenario, tmp_path,
                                                       capsys):
    quixote = save_policy(train_policy(scenario, "quixote", solver="exact"), tmp_path / "q")
    capsys.readouterr()
    assert main(["humans", "--plays", str(exported), "--out", str(tmp_path / "cmp"),
                 "--compare", "human", "human-played", str(quixote), "--json",
                 "--resamples", "500"]) == 0
    rows = json.loads(capsys.readouterr().out)["believability"]
    got = {(r["agent"], r["condition"]): r for r in rows}
    for agent in ("human", "human-played"):
        assert [got[(agent, c)]["same"] for c in CONDITIONS] == pytest.approx([2 / 3, 2 / 3, 1])
        assert [got[(agent, c)]["plays"] for c in CONDITIONS] == [3, 3, 2]
    name = "quixote (q)"
    assert got[(name, "C2")]["same"] == pytest.approx(1 / 3)
    quixote_c2 = tuple(got[(name, "C2")]["errands"])
    assert quixote_c2 == errands["alternative"]["C2"]
    human_c2 = errands["human"]["C2"]
    expected = 2 * edit_distance(quixote_c2, human_c2) / max(len(quixote_c2), len(human_c2)) / 3
    assert got[(name, "C2")]["distance"] == pytest.approx(expected)
    c1 = got[("human", "C1")]
    assert c1["same_low"] <= c1["same"] <= c1["same_high"]
    assert (tmp_path / "cmp" / "believability.png").stat().st_size > 10_000
    assert Path(tmp_path / "cmp" / "summary.json").is_file()


def test_a_study_compares_quixote_with_the_data_driven_human(exported, replay_dir, scenario,
                                                           tmp_path, kit):
    import hashlib
    import shutil

    from replays.manifest import manifest_entry, write_manifest
    from replays.recording import replay_from_rollout
    from replays.replay_format import replay_bytes
    from study_server import create_app

    folder = tmp_path / "replays"
    shutil.copytree(replay_dir, folder)
    entries = json.loads((folder / "manifest.json").read_text())["replays"]
    agent = PlayedHumanPolicy(scenario.story_mdp, played_sequences(load_plays(exported)))
    for condition in CONDITIONS:
        replay = replay_from_rollout(rollout(agent, condition, scenario.tree, scenario.mapping),
                                     scenario.world_map, seed=None, policy_hash=None,
                                     created_at="2026-01-01T00:00:00Z")
        name = f"human-played-{condition}.json"
        (folder / name).write_bytes(replay_bytes(replay))
        entries.append(manifest_entry("human-played", condition, name, replay_bytes(replay)))
    write_manifest(entries, folder)
    design = kit.write_design(tmp_path, study={"comparison_agents": ["human-played"]},
                             stimulus={"playback_speed": kit.FAST_SPEED})
    app = create_app({"DESIGN": design, "INSTANCE_PATH": tmp_path / "instance",
                      "REPLAYS": str(folder), "SECRET_KEY": kit.SECRET,
                      "RESEARCHER_TOKEN": kit.TOKEN, "TESTING": True})
    person = kit.Participant(app.test_client())
    person.to_comparisons()
    kit.walk(person)
    from study_server.phases.comparisons.storage import comparisons

    rows = kit.rows(app, select(comparisons.c.condition, comparisons.c.other_agent,
                                comparisons.c.quixote_position, comparisons.c.first_sha256,
                                comparisons.c.second_sha256))
    app.extensions["quixote"].engine.dispose()
    assert sorted(r[0] for r in rows) == list(CONDITIONS)
    for condition, other, position, first, second in rows:
        assert other == "human-played"
        shown = second if position == 1 else first
        data = (folder / f"human-played-{condition}.json").read_bytes()
        assert shown == hashlib.sha256(data).hexdigest()
