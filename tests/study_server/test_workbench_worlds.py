"""A workbench project names its world: chosen when it is created (the shipped world files
offered, Pharmacy World the default), stored with it, shown on its pages, and followed by
every stage: learning, the mapping's choices, the agent's verdicts (Restaurant World has no
hand-made corpus: judged as ``quixote stories learn`` judges it), training, publishing."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from markupsafe import escape

from study_server.workbench.resources import WorkbenchResources

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
RESTAURANT = ROOT / "agents" / "data" / "worlds" / "restaurant.toml"
DEV = ROOT / "benchmarks" / "corpora" / "restaurant" / "dev" / "plain" / "stories.jsonl"


def restaurant_text() -> str:
    """The development restaurant corpus as plain text, a story a paragraph."""
    stories = [json.loads(line)["sentences"] for line in DEV.read_text("utf-8").splitlines()]
    return "\n\n".join(" ".join(s["text"] for s in story) for story in stories) + "\n"


@pytest.fixture
def researcher(workbench_researcher):
    return workbench_researcher


def test_a_restaurant_project_learns_judges_trains_and_publishes_in_its_world(researcher):
    app, client, headers = researcher
    index = client.get("/researcher/workbench/").get_data(as_text=True)
    assert '<option value="pharmacy.toml">Pharmacy World' in index
    assert '<option value="restaurant.toml">Restaurant World' in index
    refused = client.post("/researcher/workbench/api/projects", headers=headers,
                          json={"name": "nowhere", "world": "moon.toml"})
    assert refused.status_code == 400 and "'moon.toml' is not a shipped world file" in \
        refused.get_json()["error"]
    made = client.post("/researcher/workbench/api/projects", headers=headers,
                       json={"name": "diner", "world": "restaurant.toml"})
    assert made.status_code == 201
    project = made.get_json()["id"]
    listed = client.get("/researcher/workbench/?q=diner").get_data(as_text=True)
    assert re.search(r">diner</a></td><td>Restaurant World</td>", listed)
    done = client.post(f"/researcher/workbench/api/p/{project}/edit", headers=headers,
                       json={"base": 1, "edit": {"op": "stories", "text": restaurant_text(),
                                                 "source": "restaurant.txt"}})
    assert done.status_code == 200, done.get_json()
    view = client.get(f"/researcher/workbench/api/p/{project}").get_json()
    assert view["world"] == {"file": "restaurant.toml", "name": "Restaurant World",
                             "hand_made": False}
    learned = view["learned"]
    assert [c["acceptable"] for c in learned["agent"]] == [True] * 3
    assert all(d["reason"] for d in learned["dropped"])
    assert learned["left_out"] and all(o["reason"] and o["text"] for o in learned["left_out"])
    margins = [m["margin"] for m in learned["mapping"]]
    assert margins == sorted(margins) and margins[0] < 1.0  # the least sure first
    options = app.extensions["workbench"].options(project)
    assert "Order food" in options and "Withdraw money" not in options

    mapping = client.get(f"/researcher/workbench/p/{project}/mapping").get_data(as_text=True)
    assert "what each event is in Restaurant World" in mapping
    assert "Margin over the runner-up" in mapping
    shown = [float(m) for m in re.findall(r'class="margin" data-margin="([0-9.]+)"', mapping)]
    assert shown == margins
    stories = client.get(f"/researcher/workbench/p/{project}/stories").get_data(as_text=True)
    assert 'id="world" data-world="restaurant.toml">Restaurant World' in stories
    assert all(str(escape(d["reason"])) in stories for d in learned["dropped"])
    assert all(str(escape(o["reason"])) in stories and str(escape(o["text"])) in stories
               for o in learned["left_out"])
    agent = client.get(f"/researcher/workbench/p/{project}/agent").get_data(as_text=True)
    assert "Restaurant World has no hand-made corpus" in agent

    event = learned["mapping"][0]["event"]
    wrong = client.post(f"/researcher/workbench/api/p/{project}/edit", headers=headers,
                        json={"base": 2, "edit": {"op": "map", "event": event,
                                                  "actions": ["Withdraw money"]}})
    assert wrong.status_code == 400 and "not actions of Restaurant World" in \
        wrong.get_json()["error"]

    service = app.extensions["workbench"]
    finished = service.train(project, episodes=200_000, seed=0,
                             options=["expected_outcomes"])
    assert finished["status"] == "done", finished["message"]
    result = finished["result"]
    assert result["world"] == "restaurant.toml"
    assert all(v["acceptable"] for v in result["conditions"].values()), result["conditions"]
    replay = json.loads(Path(result["folder"], "quixote-C1.json").read_text("utf-8"))
    assert replay["metadata"]["world"]["name"] == "Restaurant World"
    published = client.post(f"/researcher/workbench/api/jobs/{finished['id']}/publish",
                            headers=headers, json={"name": "wb-diner"})
    assert published.status_code == 201, published.get_json()
    from study_server.design import load_design

    design = load_design(Path(published.get_json()["design"]))
    assert design.world == RESTAURANT.resolve()
    assert "wb-diner" in design.comparison_agents


def test_a_project_made_without_a_world_is_pharmacy_world_s(researcher):
    app, client, headers = researcher
    project = client.post("/researcher/workbench/api/projects", headers=headers,
                          json={"name": "errands"}).get_json()["id"]
    view = client.get(f"/researcher/workbench/api/p/{project}").get_json()
    assert view["world"]["name"] == "Pharmacy World"
    store = app.extensions["workbench"].store
    assert store.version(project, 1)["state"]["world"] == "pharmacy.toml"
    assert "Withdraw money" in app.extensions["workbench"].options(project)


def test_each_world_is_made_once_a_process():
    resources = WorkbenchResources()
    restaurant = resources.world("restaurant.toml")
    assert resources.world("restaurant.toml") is restaurant
    assert resources.world() is resources.world("pharmacy.toml") is not restaurant
    assert restaurant.words is restaurant.words and restaurant.judge is None
    with pytest.raises(ValueError, match="expected one of"):
        resources.world("../worlds/restaurant.toml")


def test_the_command_line_creates_a_project_in_a_world(tmp_path, capsys):
    from quixote.cli import main

    def run(*args, code=0):
        assert main(["workbench", "--instance", str(tmp_path), *args]) == code
        out = capsys.readouterr()
        return out.out + out.err

    assert "project 1: diner (restaurant.toml)" in run("create", "diner", "--world",
                                                       "restaurant.toml")
    assert "'moon.toml' is not a shipped world file" in run("create", "moon", "--world",
                                                            "moon.toml", code=2)
    assert "project 2" not in run("projects")
    (tmp_path / "restaurant.txt").write_text(restaurant_text(), encoding="utf-8")
    assert "version 2" in run("upload", "diner", str(tmp_path / "restaurant.txt"))
    shown = run("show", "diner")
    assert shown.startswith("diner (Restaurant World) version 2: 44 stories")
    assert re.search(r"-> Order food  \(margin [01]\.\d\d\)", shown)
    assert "C1: acceptable" in shown
