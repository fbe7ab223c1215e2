"""The agents' subcommands and their JSON contracts (SPEC section 9)."""

from __future__ import annotations

import json

from quixote.cli import main


def run_json(capsys, *args):
    assert main(list(args)) == 0
    return json.loads(capsys.readouterr().out)


def test_tree_json(capsys):
    data = run_json(capsys, "tree", "--json")
    assert data["stories"] == 213 and data["nodes"] == 764
    assert data["importance"]["Get Examined"] == 1.0
    assert 0.6 < data["importance"]["Buy Strong Drugs"] < 0.65


def test_train_and_rollout(tmp_path, capsys):
    out = tmp_path / "policy"
    assert main(["train", "--agent", "quixote", "--episodes", "2000", "--seed", "3",
                 "--out", str(out)]) == 0
    metadata = json.loads((out / "metadata.json").read_text())
    assert metadata["q_learning"]["episodes"] == 2000 and metadata["q_learning"]["seed"] == 3
    assert metadata["q_learning"]["alpha"] == 0.5 and metadata["q_learning"]["gamma"] == 1.0
    assert len(metadata["scenario"]["stories"]["sha256"]) == 64
    assert (out / "q.npy").is_file()
    capsys.readouterr()
    data = run_json(capsys, "rollout", "--policy", str(out), "--condition", "C1", "--json")
    assert set(data) >= {"agent", "condition", "actions", "events", "acceptable", "steps",
                         "return"}
    assert data["agent"] == "quixote" and data["condition"] == "C1"
    assert data["steps"] == len(data["actions"])


def test_exact_solver_and_human_rollout(tmp_path, capsys):
    out = tmp_path / "exact"
    assert main(["train", "--agent", "baseline", "--solver", "exact", "--out", str(out)]) == 0
    capsys.readouterr()
    data = run_json(capsys, "rollout", "--policy", str(out), "--condition", "C3", "--json")
    assert "Pick up strong drugs" in data["actions"] and data["acceptable"] is False
    human = run_json(capsys, "rollout", "--agent", "human", "--condition", "C2", "--json")
    assert human["acceptable"] is True and human["steps"] == 56
    assert human["events"][:5] == ["Leave House", "Go To Clinic", "Get Examined",
                                   "Not Receive Prescription", "Leave Clinic"]


def test_stories_regenerates_the_corpus(tmp_path, capsys):
    out = tmp_path / "s.jsonl"
    assert main(["stories", "--out", str(out)]) == 0
    assert "16 legal orderings, 213 stories (120 distinct), 764 tree nodes" in (
        capsys.readouterr().out)
    assert len(out.read_text().splitlines()) == 213


def test_missing_policy_is_a_clean_error(tmp_path, capsys):
    assert main(["rollout", "--policy", str(tmp_path), "--condition", "C1"]) == 2
    assert "is not a policy directory" in capsys.readouterr().err


def test_obtain_policies_trains_once_then_reuses(tmp_path, scenario, monkeypatch):
    from agents import policies
    from agents.policies import obtain_policies

    trained = []
    real_train = policies.train_policy

    def counting_train(scenario, agent, *args, **kwargs):
        trained.append(agent)
        return real_train(scenario, agent, *args, **kwargs)

    monkeypatch.setattr(policies, "train_policy", counting_train)
    first = obtain_policies(scenario, seed=5, episodes=3000, cache_dir=tmp_path)
    assert set(first) == {"quixote", "baseline", "human", "locality"}
    assert trained == ["quixote", "baseline", "locality"]
    cached = sorted(p.name for p in tmp_path.iterdir())
    assert len(cached) == 3 and cached[0].startswith("baseline-")

    def no_training(*args, **kwargs):
        raise AssertionError("obtain_policies retrained a cached policy")

    monkeypatch.setattr(policies, "train_policy", no_training)
    again = obtain_policies(scenario, seed=5, episodes=3000, cache_dir=tmp_path)
    import numpy as np

    np.testing.assert_array_equal(first["quixote"].q, again["quixote"].q)
    for agent in ("quixote", "baseline", "locality"):  # only a policy read from disk has its hash
        assert again[agent].metadata["q_sha256"] == policies.q_table_sha256(first[agent].q)
        assert "q_sha256" not in first[agent].metadata
    assert sorted(p.name for p in tmp_path.iterdir()) == cached
    monkeypatch.setattr(policies, "train_policy", counting_train)
    obtain_policies(scenario, seed=6, episodes=3000, cache_dir=tmp_path)
    assert trained == ["quixote", "baseline", "locality"] * 2
    assert len(list(tmp_path.iterdir())) == 6  # another seed, another key
