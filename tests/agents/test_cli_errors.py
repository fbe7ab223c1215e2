"""User errors on the command line: one line naming the fault, never a traceback."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import pytest

from agents.stories import default_corpus_path
from quixote.cli import main


def _one_line_error(capsys, *args) -> str:
    assert main(list(args)) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in captured.err, captured.err
    return lines[0]


@pytest.fixture(scope="module")
def exact_policy(tmp_path_factory):
    out = tmp_path_factory.mktemp("policy") / "quixote"
    assert main(["train", "--agent", "quixote", "--solver", "exact", "--out", str(out)]) == 0
    return out


@pytest.mark.parametrize(("flag", "value"), [("--map", "other.map"),
                                             ("--failure-probability", "0.5")])
def test_rollout_refuses_to_judge_a_policy_on_another_world(exact_policy, capsys, flag, value):
    line = _one_line_error(capsys, "rollout", "--policy", str(exact_policy), "--condition",
                           "C1", flag, value)
    assert f"{flag} cannot change a trained policy" in line and "quixote train" in line


def test_a_policy_names_its_inputs_by_resolved_paths(tmp_path, monkeypatch, capsys):
    shutil.copy(default_corpus_path(), tmp_path / "stories.jsonl")
    monkeypatch.chdir(tmp_path)
    assert main(["train", "--agent", "baseline", "--solver", "exact", "--stories",
                 "stories.jsonl", "--out", "policy"]) == 0
    recorded = json.loads((tmp_path / "policy" / "metadata.json").read_text())["scenario"]
    assert recorded["stories"]["path"] == str(tmp_path / "stories.jsonl")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    capsys.readouterr()
    assert main(["rollout", "--policy", "../policy", "--condition", "C1", "--json"]) == 0
    capsys.readouterr()
    (tmp_path / "stories.jsonl").unlink()
    line = _one_line_error(capsys, "rollout", "--policy", "../policy", "--condition", "C1")
    assert "metadata.json: the stories file this policy was trained on" in line
    assert str(tmp_path / "stories.jsonl") in line and "does not exist" in line


@pytest.mark.parametrize("args", [("world", "--map"), ("tree", "--stories")])
def test_a_folder_given_for_a_file(tmp_path, capsys, args):
    line = _one_line_error(capsys, *args, str(tmp_path))
    assert line.endswith(f"{tmp_path}: is a folder; expected a file")


def test_a_corpus_that_is_not_utf8_names_file_and_line(tmp_path, capsys):
    corpus = tmp_path / "latin1.jsonl"
    second = ('{"events": [["Leave House", "Je quittai la maison."], '
              '["Go Home", "Retour \u00e0 la maison."]]}')
    corpus.write_bytes(b'{"events": ["Leave House", "Go Home"]}\n'
                       + (second + "\n").encode("latin-1"))
    line = _one_line_error(capsys, "tree", "--stories", str(corpus))
    column = second.index("\u00e0") + 1
    assert f"{corpus}: line 2, column {column}: not UTF-8 text (byte 0xe0)" in line


def test_a_closed_pipe_ends_quietly():
    done = subprocess.run(f"'{sys.executable}' -m quixote world | head -1", shell=True,
                          capture_output=True, text=True, timeout=120, env=os.environ.copy())
    assert done.stdout.startswith("Pharmacy World") and len(done.stdout.splitlines()) == 1
    assert done.stderr == ""


@pytest.mark.parametrize(("args", "expected"), [
    (["train", "--agent", "quixote", "--seed", "-1"],
     "--seed -1 is not valid; expected a whole number at least 0"),
    (["experiments", "missing", "--seeds", "0"],
     "--seeds 0 is not valid; expected a whole number at least 1"),
    (["experiments", "missing", "--episodes", "0"],
     "--episodes 0 is not valid; expected a whole number at least 1"),
    (["experiments", "ambiguous", "--jobs", "0"],
     "--jobs 0 is not valid; expected a whole number at least 1"),
    (["experiments", "missing", "--nodes", "3", "--sample-seed", "-2"],
     "--sample-seed -2 is not valid; expected a whole number at least 0"),
])
def test_a_bad_number_is_refused_before_any_work(args, expected, tmp_path, capsys):
    out = tmp_path / "out"
    assert expected in _one_line_error(capsys, *args, "--out", str(out))
    assert list(tmp_path.iterdir()) == []  # nothing trained or written
