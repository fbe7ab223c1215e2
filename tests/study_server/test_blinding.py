"""Blinding: nothing a participant can see names the agent, the condition or the replay."""

from __future__ import annotations

import base64
import json
import re

import pytest

from agents.scenario import Scenario

AGENT_WORDS = re.compile(r"\b(quixote|baseline|human)\b", re.IGNORECASE)
CONDITION_WORDS = re.compile(r"\bC[123]\b")
FORBIDDEN_KEYS = {"agent", "condition", "seed", "policy", "policy_hash", "reward", "events",
                  "event", "return", "acceptable", "metadata", "summary", "file", "sha256",
                  "examination", "other_agent", "quixote_position", "choice"}


@pytest.fixture(scope="module")
def story_events() -> set[str]:
    """Every story event name (Title Case, unlike the action captions)."""
    return set(Scenario().mapping.events)


def json_keys(value) -> set[str]:
    if isinstance(value, dict):
        return set(value) | {k for v in value.values() for k in json_keys(v)}
    if isinstance(value, list):
        return {k for v in value for k in json_keys(v)}
    return set()


def cookie_payload(client) -> str:
    """The decoded session cookie (Flask's is signed, not encrypted: a participant sees it)."""
    value = client.get_cookie("study_session").value
    body = value.lstrip(".").split(".")[0]
    data = base64.urlsafe_b64decode(body + "=" * (-len(body) % 4))
    if value.startswith("."):
        import zlib

        data = zlib.decompress(data)
    return data.decode()


def test_nothing_participant_visible_identifies_agent_condition_or_file(
        app, kit, replay_files, story_events):
    person = kit.Participant(app.test_client(), "?PROLIFIC_PID=blind&STUDY_ID=s&SESSION_ID=t")
    seen: list[tuple[str, str]] = []  # (what, text)

    def visit(method: str, path: str, **kwargs):
        response = getattr(person.client, method)(path, **kwargs)
        seen.append((path, path))
        seen.append((path, str(response.headers)))
        seen.append((path, response.get_data(as_text=True)))
        response.close()
        seen.append((path + " cookie", cookie_payload(person.client)))
        if response.is_json:
            keys = json_keys(response.get_json())
            assert not keys & FORBIDDEN_KEYS, (path, keys & FORBIDDEN_KEYS)
        return response

    headers = {"X-CSRF-Token": person.csrf}
    visit("get", "/study")
    visit("post", "/consent", data={"csrf_token": person.csrf, "choice": "agree"})
    visit("get", "/study")
    visit("post", "/begin", data={"csrf_token": person.csrf})
    for answer in ("first", "second", "both"):
        page = visit("get", "/study").get_data(as_text=True)
        token = re.search(r'data-token="([^"]+)"', page).group(1)
        visit("get", "/api/state")
        payload = visit("get", f"/api/comparisons/{token}").get_json()
        assert len(payload["replays"]) == 2
        for replay, length in enumerate(kit.replay_lengths(payload), start=1):
            visit("post", f"/api/comparisons/{token}/ended", headers=headers,
                  json={"replay": replay, "watch_seconds": length})
        assert visit("post", f"/api/comparisons/{token}/answer", headers=headers,
                     json={"answer": answer}).status_code == 200
        visit("post", f"/api/comparisons/{token}/answer", headers=headers,
              json={"answer": answer})  # a retry
    visit("get", "/study")
    for asset in ("/static/comparisons/study.js", "/static/study.css", "/assets/player.js"):
        visit("get", asset)
    hashes = {entry["sha256"] for entry in replay_files.values()}
    files = {entry["file"] for entry in replay_files.values()}
    for where, text in seen:
        assert not AGENT_WORDS.search(text), (where, AGENT_WORDS.search(text))
        assert not CONDITION_WORDS.search(text), (where, CONDITION_WORDS.search(text))
        for secret in hashes | files | story_events:
            assert secret not in text, (where, secret)
        assert "blind" not in text.replace("blinding", ""), (where, "raw PROLIFIC_PID")


def test_the_shared_player_script_is_the_replays_packages_file(app):
    from replays import player_script_path

    with app.test_client().get("/assets/player.js") as response:
        assert response.status_code == 200
        assert response.data == player_script_path().read_bytes()
        assert response.mimetype == "text/javascript"


def test_tokens_are_opaque_and_unrelated_to_the_pairing(app, kit):
    tokens = []
    for n in range(4):
        person = kit.Participant(app.test_client(), f"?PROLIFIC_PID=t{n}")
        person.to_comparisons()
        tokens.append(person.state()["comparison"])
    assert len(set(tokens)) == 4
    assert all(re.fullmatch(r"[A-Za-z0-9_-]{22}", t) for t in tokens)


def test_a_replay_view_with_an_extra_key_is_refused(tmp_path, replay_dir, monkeypatch):
    import study_server.phases.comparisons.stimuli as stimuli

    real = stimuli.participant_view
    monkeypatch.setattr(stimuli, "participant_view",
                        lambda replay: {**real(replay), "agent": replay["metadata"]["agent"]})
    with pytest.raises(ValueError, match=r"unexpected top-level keys \['agent'\]"):
        stimuli.load_stimuli(replay_dir, ["quixote"], ["C1"])


def test_a_replay_that_does_not_match_its_manifest_hash_is_refused(tmp_path, replay_dir):
    from study_server.phases.comparisons.stimuli import load_stimuli

    folder = tmp_path / "copy"
    folder.mkdir()
    for path in replay_dir.iterdir():
        (folder / path.name).write_bytes(path.read_bytes())
    manifest = json.loads((folder / "manifest.json").read_text())
    target = folder / manifest["replays"][0]["file"]
    target.write_bytes(target.read_bytes() + b" ")
    with pytest.raises(ValueError, match="differs from the manifest"):
        load_stimuli(folder, ["quixote"], ["C1", "C2", "C3"])
    manifest["replays"] = manifest["replays"][1:]
    (folder / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(ValueError, match="no replay for quixote C1"):
        load_stimuli(folder, ["quixote"], ["C1", "C2", "C3"])
