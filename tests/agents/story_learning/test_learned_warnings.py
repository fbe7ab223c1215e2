"""What the stories do not tell is said: first in the report, on stderr, in warnings.txt, and
again by ``quixote train`` on the learned folder."""

from __future__ import annotations

from quixote.cli import main

STORIES = [
    ["I left the house.", "I walked to the pharmacy.", "I bought some painkillers.",
     "I left the pharmacy.", "I went back home."],
    ["She stepped out of her house.", "She went to the drugstore.",
     "She paid for a box of pills.", "She walked out of the drugstore.", "She returned home."],
    ["He left home early.", "He drove to the pharmacy.", "He bought the medicine.",
     "He left the pharmacy.", "He got home at noon."],
    ["We left the house.", "We went to the chemist.", "We bought painkillers there.",
     "We left the chemist.", "We walked home."],
    ["I headed out of my house.", "I stopped at the pharmacy.", "I paid for the pills.",
     "I walked out of the pharmacy.", "I went home to rest."],
]


def test_the_steps_no_story_tells_are_named_and_repeated_by_train(tmp_path, capsys):
    stories = tmp_path / "stories.txt"
    stories.write_text("\n\n".join("\n".join(s) for s in STORIES) + "\n", encoding="utf-8")
    out = tmp_path / "learned"
    main(["stories", "learn", str(stories), "--out", str(out)])
    printed = capsys.readouterr().err
    said = (out / "warnings.txt").read_text(encoding="utf-8").splitlines()
    for step in ("Get examined", "examination succeeds", "Go inside Bank", "Withdraw money"):
        assert f"no story tells '{step}'" in said
        assert f"no story tells '{step}'" in printed
    report = (out / "report.md").read_text(encoding="utf-8")
    warnings = report.split("## Counts")[0]
    assert "no story tells 'Get examined'" in warnings  # before anything else
    assert main(["train", "--agent", "quixote", "--stories", str(out / "stories.jsonl"),
                 "--mapping", str(out / "mapping.toml"), "--episodes", "2000",
                 "--out", str(tmp_path / "policy")]) == 0
    trained = capsys.readouterr().err
    for line in said:
        assert line in trained
