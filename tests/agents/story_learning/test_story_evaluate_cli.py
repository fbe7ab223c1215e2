"""``quixote stories evaluate FILE --gold GOLD --json`` on a small corpus written for the test."""

from __future__ import annotations

import json

from quixote.cli import main

# Five short stories of the same three steps, in varied words.
STORIES = """\
1 Ana opened the door.
2 Ana fed the cat.
3 Ana locked the door.
###
4 Ben opened the front door.
5 Ben fed his cat.
6 Ben locked the door again.
###
7 Cleo opened the door.
8 Cleo fed the hungry cat.
9 Cleo locked the door.
###
10 Dan opened the door slowly.
11 Dan fed the cat.
12 Dan locked the front door.
###
13 Eve opened the door.
14 Eve fed the cat some fish.
15 Eve locked the door.
###
"""
GOLD = """\
@ open
1 x
4 x
7 x
10 x
13 x
###
@ feed
2 x
5 x
8 x
11 x
14 x
###
@ lock
3 x
6 x
9 x
12 x
15 x
###
"""


def test_evaluate_json(tmp_path, capsys):
    (tmp_path / "stories.txt").write_text(STORIES)
    (tmp_path / "gold.txt").write_text(GOLD)
    code = main(["stories", "evaluate", str(tmp_path / "stories.txt"), "--gold",
                 str(tmp_path / "gold.txt"), "--json"])
    result = json.loads(capsys.readouterr().out)
    assert code == 0
    assert set(result) == {"clusters", "ordering"}
    assert set(result["ordering"]) == {"precision", "recall"}
    # three clean events in a fixed order: learned exactly, and their order too
    assert result["clusters"] == {"purity": 1.0, "inverse_purity": 1.0, "bcubed_precision": 1.0,
                                  "bcubed_recall": 1.0, "bcubed_f1": 1.0, "ari": 1.0,
                                  "events": 3, "sentences": 15}
    assert result["ordering"] == {"precision": 1.0, "recall": 1.0}


def test_evaluate_text_and_bad_file(tmp_path, capsys):
    (tmp_path / "stories.txt").write_text(STORIES)
    (tmp_path / "gold.txt").write_text(GOLD)
    assert main(["stories", "evaluate", str(tmp_path / "stories.txt"), "--gold",
                 str(tmp_path / "gold.txt")]) == 0
    assert "B-cubed precision 1.000" in capsys.readouterr().out
    (tmp_path / "bad.txt").write_text(STORIES.replace("5 Ben fed", "Ben fed"))
    assert main(["stories", "evaluate", str(tmp_path / "bad.txt"), "--gold",
                 str(tmp_path / "gold.txt")]) == 2
    err = capsys.readouterr().err
    assert "line 6" in err and "expected '<id> <sentence>'" in err and "Traceback" not in err


def test_without_the_sentence_encoder_the_classic_pipeline_runs(tmp_path, capsys, monkeypatch):
    from agents.story_learning.sentence_vectors import SentenceEncoder

    def never(self):
        raise AssertionError("--sentences none loaded the sentence encoder")

    monkeypatch.setattr(SentenceEncoder, "model", property(never))
    (tmp_path / "stories.txt").write_text(STORIES)
    (tmp_path / "gold.txt").write_text(GOLD)
    assert main(["stories", "evaluate", str(tmp_path / "stories.txt"), "--gold",
                 str(tmp_path / "gold.txt"), "--json", "--sentences", "none"]) == 0
    assert json.loads(capsys.readouterr().out)["clusters"]["bcubed_f1"] == 1.0
