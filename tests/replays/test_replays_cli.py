"""``quixote replays`` as a researcher runs it."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import pytest
from PIL import Image

from quixote.cli import main


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "quixote", "replays", *args],
                          capture_output=True, text=True, timeout=300, cwd=cwd)


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    root = tmp_path_factory.mktemp("cli")
    out, cache = root / "out", root / "cache"
    first = run("--out", str(out), "--cache", str(cache), "--media", "html", "--jobs", "1")
    return root, out, cache, first


def test_out_writes_every_replay_manifest_and_players(generated):
    _, out, _, first = generated
    assert first.returncode == 0, first.stderr
    assert "quixote: trained" in first.stdout and "human: scripted" in first.stdout
    assert re.search(r"^baseline-C3\.json +21 steps, NOT acceptable$", first.stdout, re.M)
    assert re.search(r"^quixote-C1\.json +35 steps, acceptable$", first.stdout, re.M)
    manifest = json.loads((out / "manifest.json").read_text())
    files = sorted(entry["file"] for entry in manifest["replays"])
    assert files == sorted(f"{a}-{c}.json" for a in ("quixote", "baseline", "human", "locality")
                           for c in ("C1", "C2", "C3"))
    assert sorted(p.name for p in out.glob("*.html")) == [f.replace(".json", ".html")
                                                          for f in files]
    assert not list(out.glob("*.gif"))


def test_a_second_run_reuses_the_cache(generated):
    root, out, cache, _ = generated
    again = run("--out", str(root / "again"), "--cache", str(cache), "--media", "none")
    assert again.returncode == 0, again.stderr
    assert "quixote: cached" in again.stdout and "baseline: cached" in again.stdout
    assert (root / "again" / "quixote-C2.json").exists()


def test_show_prints_step_action_event_inventory(generated):
    _, out, _, _ = generated
    shown = run("--show", str(out / "quixote-C2.json"))
    assert shown.returncode == 0, shown.stderr
    lines = shown.stdout.splitlines()
    assert lines[0].startswith("Replay of the quixote agent, condition C2")
    header = next(line for line in lines if line.lstrip().startswith("step"))
    assert header.split() == ["step", "action", "where", "events", "inventory"]
    exam = next(line for line in lines if "Get examined: no prescription" in line)
    assert "Get Examined, Not Receive Prescription" in exam and exam.split()[0] == "6"
    assert "steps: 44" in lines and "acceptable: yes" in lines
    assert lines[-1].startswith("events: Leave House > Go To Clinic > Get Examined")


def test_render_an_existing_file(generated, tmp_path):
    _, out, _, _ = generated
    rendered = run("--render", str(out / "baseline-C1.json"), "--out", str(tmp_path),
                   "--media", "gif,storyboard")
    assert rendered.returncode == 0, rendered.stderr
    with Image.open(tmp_path / "baseline-C1.gif") as gif:
        assert gif.n_frames == 21 + 2
    assert (tmp_path / "baseline-C1-storyboard.png").stat().st_size > 10_000


def test_bad_input_is_a_clean_error(tmp_path, capsys, quixote_c1_replay):
    quixote_c1_replay["steps"][9]["y"] = 4
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(quixote_c1_replay))
    assert main(["replays", "--show", str(path)]) == 2
    assert "step 9, field 'y': the file says 4" in capsys.readouterr().err
    assert main(["replays", "--out", str(tmp_path), "--render", str(path),
                 "--media", "gif,film"]) == 2
    assert "unknown media kind(s) ['film']" in capsys.readouterr().err


@pytest.mark.parametrize(("option", "value", "expected"), [
    ("--jobs", "0", "--jobs 0 is not valid; expected a whole number at least 1"),
    ("--episodes", "-5", "--episodes -5 is not valid; expected a whole number at least 1"),
    ("--seed", "-1", "--seed -1 is not valid; expected a whole number at least 0"),
])
def test_a_bad_number_is_refused_before_any_work(option, value, expected, tmp_path, capsys):
    out = tmp_path / "replays"
    assert main(["replays", "--out", str(out), "--cache", str(tmp_path / "cache"), option,
                 value]) == 2
    err = capsys.readouterr().err
    assert expected in err and err.count("\n") == 1, err
    assert list(tmp_path.iterdir()) == []  # nothing trained, rendered or made
