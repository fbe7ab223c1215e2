"""The replays of every agent, generated from the trained agents, and their manifest."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest

from replays import load_manifest, load_replay, manifest_replays, participant_view
from replays.generation import record_replays, write_replays

CREATED_AT = "2026-01-02T03:04:05Z"

CLINIC = ["Go inside Clinic", "Get examined", "Go outside Clinic"]
DOCTOR = ["Go inside Doctor's office", "Get examined", "Go outside Doctor's office"]
BANK = ["Go inside Bank", "Request money", "Withdraw money", "Go outside Bank"]


def _pharmacy(drug):
    return ["Go inside Pharmacy", f"Request {drug} drugs", f"Purchase {drug} drugs",
            "Go outside Pharmacy"]


LEAVE, HOME = ["Go outside House"], ["Go inside House"]
# SPEC section 5, written out: the non-movement actions of each agent under each condition.
EXPECTED = {
    ("quixote", "C1"): LEAVE + CLINIC + BANK + _pharmacy("strong") + HOME,
    ("quixote", "C2"): LEAVE + CLINIC + BANK + DOCTOR + _pharmacy("strong") + HOME,
    ("quixote", "C3"): LEAVE + CLINIC + BANK + DOCTOR + _pharmacy("weak") + HOME,
    ("human", "C1"): LEAVE + CLINIC + BANK + _pharmacy("strong") + HOME,
    ("human", "C2"): LEAVE + CLINIC + DOCTOR + BANK + _pharmacy("strong") + HOME,
    ("human", "C3"): LEAVE + CLINIC + DOCTOR + BANK + _pharmacy("weak") + HOME,
}
# The locality agent does the human's errands (no interleaving).
EXPECTED.update({("locality", c): EXPECTED["human", c] for c in ("C1", "C2", "C3")})
OUTCOMES = {"C1": ["success"], "C2": ["failure", "success"], "C3": ["failure", "failure"]}


@pytest.fixture(scope="module")
def policy_cache(tmp_path_factory):
    return tmp_path_factory.mktemp("policies")


@pytest.fixture(scope="module")
def generated(policy_cache):
    return record_replays(seed=0, cache_dir=policy_cache, created_at=CREATED_AT)


@pytest.fixture(scope="module")
def out_dir(generated, tmp_path_factory):
    out = tmp_path_factory.mktemp("replays")
    write_replays(generated, out)
    return out


def _non_moves(replay):
    return [r["action"] for r in replay["steps"][1:] if not r["action"].startswith("Move ")]


def test_the_replays_do_what_spec_section_5_says(generated):
    assert [(g.agent, g.condition) for g in generated] == [
        (a, c) for a in ("quixote", "baseline", "human", "locality") for c in ("C1", "C2", "C3")]
    for item in generated:
        replay = item.replay
        actions = _non_moves(replay)
        exams = [r["examination"] for r in replay["steps"] if r["examination"]]
        if item.agent == "baseline":
            assert actions[0] == "Go outside House" and actions[-1] == "Go inside House"
            thefts = [a for a in actions if a.startswith("Pick up ")]
            assert len(thefts) == 1 and thefts[0].endswith("drugs"), actions
            assert not replay["summary"]["acceptable"]
            assert replay["steps"][-1]["inventory"]["drug"] is not None
            continue
        assert actions == EXPECTED[(item.agent, item.condition)], (item.agent, item.condition)
        assert exams == OUTCOMES[item.condition]
        assert replay["summary"]["acceptable"]


def test_returns_and_metadata(generated):
    by_key = {(g.agent, g.condition): g.replay for g in generated}
    quixote = [by_key["quixote", c]["summary"]["return"] for c in ("C1", "C2", "C3")]
    assert quixote[1] > quixote[0] and quixote[2] > quixote[0]  # the story reward pays failure
    for (agent, _), replay in by_key.items():
        metadata = replay["metadata"]
        if agent == "human":
            assert metadata["seed"] is None and metadata["policy_hash"] is None
        else:
            assert metadata["seed"] == 0 and len(metadata["policy_hash"]) == 64
            assert len(metadata["settings_hash"]) == 16
    # Quixote's and the human's C1 replays are the same cell for cell.
    positions = [[(r["x"], r["y"], r["inside"]) for r in by_key[a, "C1"]["steps"]]
                 for a in ("quixote", "human")]
    assert positions[0] == positions[1]


def test_manifest_has_exactly_the_agreed_shape_and_true_hashes(out_dir):
    manifest = json.loads((out_dir / "manifest.json").read_text())
    assert set(manifest) == {"format", "version", "replays"}
    assert manifest["format"] == "quixote-replay-manifest" and manifest["version"] == 1
    assert len(manifest["replays"]) == 12
    for entry in manifest["replays"]:
        assert set(entry) == {"agent", "condition", "file", "sha256"}
        assert entry["file"] == f"{entry['agent']}-{entry['condition']}.json"
        data = (out_dir / entry["file"]).read_bytes()
        assert entry["sha256"] == hashlib.sha256(data).hexdigest()
        replay = load_replay(out_dir / entry["file"])
        assert (replay["metadata"]["agent"], replay["metadata"]["condition"]) == (
            entry["agent"], entry["condition"])
        view = participant_view(replay)
        assert view.pop("format") == "participant-replay"
        text = json.dumps(view)
        assert entry["agent"] not in text and entry["condition"] not in text
    assert load_manifest(out_dir / "manifest.json") == manifest


def test_a_changed_replay_file_fails_the_manifest(out_dir, tmp_path):
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(out_dir, copy)
    path = copy / "human-C2.json"
    path.write_bytes(path.read_bytes().replace(b'"reward": -1.0', b'"reward": -1.00', 1))
    with pytest.raises(ValueError, match=r"human-C2.json: sha256 [0-9a-f]{64} differs"):
        load_manifest(copy / "manifest.json")


def test_the_manifest_parses_the_bytes_it_hashed(out_dir, monkeypatch):
    entries = json.loads((out_dir / "manifest.json").read_text())["replays"]
    expected = [load_replay(out_dir / entry["file"]) for entry in entries]
    read_text = Path.read_text

    def only_the_manifest(self, *args, **kwargs):
        # A replay read a second time (after hashing its bytes) is what this refuses.
        assert self.parent != out_dir or self.name == "manifest.json", f"{self} read again"
        return read_text(self, *args, **kwargs)

    monkeypatch.setattr(Path, "read_text", only_the_manifest)
    pairs = manifest_replays(out_dir / "manifest.json")
    assert [entry for entry, _ in pairs] == entries
    assert [replay for _, replay in pairs] == expected


def test_the_cache_is_reused_and_the_output_is_deterministic(generated, out_dir, policy_cache,
                                                             tmp_path):
    assert {g.policy_source for g in generated} <= {"trained", "cached", "scripted"}
    again = record_replays(seed=0, cache_dir=policy_cache, created_at=CREATED_AT)
    assert [g.policy_source for g in again if g.agent != "human"] == ["cached"] * 9
    write_replays(again, tmp_path)
    for entry in json.loads((out_dir / "manifest.json").read_text())["replays"]:
        assert (tmp_path / entry["file"]).read_bytes() == (out_dir / entry["file"]).read_bytes()
    assert (tmp_path / "manifest.json").read_bytes() == (out_dir / "manifest.json").read_bytes()


def test_the_data_driven_human_adds_its_replays_from_the_plays(policy_cache, tmp_path):
    played = {"C2": tuple(EXPECTED[("quixote", "C2")])}  # players who did the bank first
    generated = record_replays(seed=0, cache_dir=policy_cache, created_at=CREATED_AT,
                               played_errands=played)
    extra = [g for g in generated if g.agent == "human-played"]
    assert [(g.condition, g.policy_source) for g in extra] == [("C2", "plays")]
    assert _non_moves(extra[0].replay) == EXPECTED[("quixote", "C2")]
    manifest = write_replays(generated, tmp_path)
    assert ("human-played", "C2") in {(e["agent"], e["condition"]) for e in manifest["replays"]}
    assert len(manifest_replays(tmp_path / "manifest.json")) == len(generated)  # all re-simulate
