"""``quixote stories learn`` on a corpus of many *distinct* sentences: its time and memory.

Resampling whole stories (``benchmarks/stories.py --scale``) repeats the same texts, so past a
few thousand sentences it measures the merging of identical ones, not the parse. Here every
sentence of the development stories (the shipped free text and the development corpora of
``benchmarks/corpora/dev``) is told again with two of the asides below added ("I left the
bank, after lunch, in the rain."), so that each copy is a text of its own once names and
stop words are gone; whole stories are copied, each copy with one pair of asides for all its
sentences, until the corpus has ``--sentences`` sentences, no text twice. The asides say nothing of the errand: the events stay
the errand's, and the clustering cannot merge the copies before it parses them.

    python benchmarks/distinct_scale.py --sentences 50000

It prints the corpus's sentence and distinct-text counts, then the whole command's wall time
and the largest process's peak memory (``/usr/bin/time -v``'s figure, read from the child's
resource usage), with the load average before and after; and, on Linux, the processor time
of the command's own process and of each process it started, largest first (the two
largest are the sentence encoder's, :mod:`process_cpu`).
"""

from __future__ import annotations

import argparse
import json
import resource
import sys
import tempfile
from pathlib import Path

from machine_load import load_average
from process_cpu import run_sampled

ROOT = Path(__file__).resolve().parents[1]
SOURCES = (ROOT / "agents" / "data" / "pharmacy_world_stories.txt",)
WRITTEN = (ROOT / "benchmarks" / "corpora" / "dev" / "terse" / "stories.jsonl",
           ROOT / "benchmarks" / "corpora" / "dev" / "chatty" / "stories.jsonl")

WHEN = ("after lunch", "before noon", "in the rain", "in the cold", "on a windy morning",
        "late in the afternoon", "on a sunny day", "on my day off", "during the heatwave",
        "before the game", "after the school run", "in a hurry", "without an umbrella",
        "with a sore back", "with my phone dead", "before the shops shut", "after breakfast",
        "in the evening", "on the way", "as it got dark", "under grey skies",
        "with my headphones on", "in my old coat", "on foot", "by bicycle", "by bus",
        "with my neighbour", "with my sister", "with my brother", "with a friend",
        "humming a tune", "still half asleep", "feeling dizzy", "feeling tired",
        "in a bad mood", "in good spirits", "with the dog", "carrying a bag",
        "after the storm", "before the rush")
"""Asides to a sentence: none tells a step of the errand."""


def development_stories() -> list[list[str]]:
    """Every development story, a list of its sentences."""
    stories: list[list[str]] = []
    for path in SOURCES:
        for block in path.read_text(encoding="utf-8").split("\n\n"):
            lines = [line.strip() for line in block.splitlines() if line.strip()]
            if lines:
                stories.append(lines)
    for path in WRITTEN:
        for line in path.read_text(encoding="utf-8").splitlines():
            stories.append([s["text"] for s in json.loads(line)["sentences"]])
    return stories


def told_with(sentence: str, aside: str) -> str:
    """``sentence`` with ``aside`` before its final mark: "I left." -> "I left, after lunch."."""
    text = sentence.rstrip()
    end = text[-1] if text and text[-1] in ".!?" else "."
    return f"{text.rstrip('.!?')}, {aside}{end}"


def distinct_corpus(size: int) -> list[list[str]]:
    """Stories of ``size`` sentences in all, no text twice: each development story once as
    written, then copied again and again, the ``j``-th copy with the ``j``-th pair of asides
    of :data:`WHEN` (a sentence some earlier copy already told is left out of its copy)."""
    base = development_stories()
    out: list[list[str]] = []
    seen: set[str] = set()
    pairs = [(a, b) for b in WHEN for a in WHEN if a != b]
    for j in range(len(pairs) * len(base) + len(base)):
        story = base[j % len(base)]
        if j < len(base):
            told = story
        else:
            first, second = pairs[(j - len(base)) % len(pairs)]
            told = [told_with(s, f"{first}, {second}") for s in story]
        fresh = []
        for sentence in told:
            if sentence not in seen and len(seen) < size:
                seen.add(sentence)
                fresh.append(sentence)
        if fresh:
            out.append(fresh)
        if len(seen) >= size:
            return out
    raise SystemExit(f"only {len(seen):,} sentences can be made; ask for fewer")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sentences", type=int, default=50_000)
    parser.add_argument("--keep", type=Path, metavar="DIR",
                        help="write the corpus and the learned folder here (default: a "
                             "temporary folder)")
    args = parser.parse_args()
    if args.sentences < 1:
        parser.error("--sentences must be at least 1")
    stories = distinct_corpus(args.sentences)
    sentences = [s for story in stories for s in story]
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.keep or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / "stories.txt"
        path.write_text("\n\n".join("\n".join(s) for s in stories) + "\n", encoding="utf-8")
        print(f"{len(sentences):,} sentences, {len(set(sentences)):,} distinct texts, "
              f"{len(stories):,} stories")
        print(f"load average before: {load_average()}")
        run = run_sampled([sys.executable, "-m", "quixote", "stories", "learn", str(path),
                           "--out", str(folder / "learned")], cwd=ROOT)
        wall = run.wall
        peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
        print(f"load average after: {load_average()}")
        if run.returncode != 0:
            print(run.stderr[-2000:], file=sys.stderr)
            return run.returncode
        events = len(json.loads((folder / "learned" / "events.json").read_text(
            encoding="utf-8"))["events"])
        print(f"quixote stories learn: {wall:.1f} s, peak memory {peak / 1024:,.0f} MB "
              f"(largest process), {events} events")
        if run.cpu:
            others = sorted((s for pid, s in run.cpu.items()  # not the idle fork server
                             if pid != run.root and s >= 0.5), reverse=True)
            print(f"processor time: {sum(run.cpu.values()):.0f} s in all, "
                  f"{run.cpu.get(run.root, 0.0):.0f} s in the command's own process, "
                  + ", ".join(f"{s:.0f} s" for s in others) + " in the processes it started")
    return 0


if __name__ == "__main__":
    sys.exit(main())
