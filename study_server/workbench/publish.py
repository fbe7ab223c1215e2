"""Publishing a trained workbench agent: it becomes an agent study designs can name.

Publishing records the agent in ``published_agents`` (its name, the job that trained it,
its replay folder and the hash of each replay) and writes a study design that adds it to
the running design's ``comparison_agents``, in the project's world (``study.world``: its
world file, or none for Pharmacy World). A server started with that design (``quixote
serve --config FILE``) finds the agent's replays through the table
(:func:`published_stimuli`), checks their hashes, redacts them like every other replay, and
compares it blind with Quixote like the built-in agents.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from importlib import resources
from pathlib import Path
from typing import Any

import tomlkit
from sqlalchemy import Engine, select
from sqlalchemy.exc import IntegrityError

from replays import MANIFEST_NAME, manifest_replays
from study_server.design import (
    DEFAULT_DESIGN_NAME,
    PUBLISHED_AGENT_PATTERN,
    StudyDesign,
    parse_design,
)
from study_server.phases.comparisons.stimuli import Stimulus, redacted_view
from study_server.storage.db import now_iso, read_transaction, write_transaction
from study_server.workbench.storage import published_agents
from study_server.workbench.training import job
from study_server.workbench.worlds import DEFAULT_WORLD, ProjectWorld

__all__ = ["is_published_name", "publish", "published", "published_design_text",
           "published_stimuli"]


def is_published_name(agent: str) -> bool:
    """Whether ``agent`` has the form of a workbench agent's name (``wb-<name>``)."""
    return bool(PUBLISHED_AGENT_PATTERN.fullmatch(agent))


def published(engine: Engine) -> list[dict[str, Any]]:
    """Every published agent, newest first."""
    query = select(published_agents).order_by(published_agents.c.created_at.desc())
    with read_transaction(engine) as connection:
        rows = [dict(r._mapping) for r in connection.execute(query)]
    for row in rows:
        row["replays"] = json.loads(row["replays"])
    return rows


def published_design_text(design: StudyDesign, agent: str,
                          world: str = DEFAULT_WORLD) -> str:
    """The design's TOML with ``agent`` added to ``comparison_agents`` and ``study.world`` the
    shipped world file ``world`` (none for Pharmacy World): the design file itself, its
    comments and layout kept, edited by tomlkit."""
    source = Path(design.source)
    text = (source.read_text("utf-8") if source.is_file() else
            resources.files("study_server").joinpath(DEFAULT_DESIGN_NAME).read_text("utf-8"))
    document = tomlkit.parse(text)
    if "study" not in document:
        document["study"] = tomlkit.table()
    study = document["study"]
    agents = list(study.get("comparison_agents", design.comparison_agents))
    study["comparison_agents"] = [*agents, agent] if agent not in agents else agents
    project_world = ProjectWorld(world)
    if project_world.is_pharmacy:
        study.pop("world", None)
    else:
        study["world"] = str(project_world.path.resolve())
    out = (f"# {design.title}: the design of {source.name}, with the workbench agent {agent} "
           f"added to study.comparison_agents, in {project_world.title}.\n\n"
           + tomlkit.dumps(document))
    parse_design(out, f"<design with {agent}>")  # what is written must be a valid design
    return out


def publish(engine: Engine, job_id: str, name: Any, design: StudyDesign,
            designs_folder: str | Path) -> dict[str, Any]:
    """Publish the agent trained by ``job_id`` as ``name``; write the design that adds it."""
    if not isinstance(name, str) or not is_published_name(name):
        raise ValueError(f"agent name {name!r} is not valid; expected 'wb-' and 1-13 "
                         "lower-case letters, digits or '-', e.g. 'wb-bank-fixed'")
    record = job(engine, job_id)
    if record["status"] != "done":
        raise ValueError(f"training job {job_id} is {record['status']}; expected a finished "
                         "job to publish")
    result = record["result"]
    try:
        with write_transaction(engine) as connection:
            connection.execute(published_agents.insert().values(
                name=name, project_id=record["project_id"], version=record["version"],
                job_id=job_id, folder=result["folder"], replays=json.dumps(result["replays"]),
                created_at=now_iso()))
    except IntegrityError:
        raise ValueError(f"agent name {name!r} is published already; expected a new "
                         "name") from None
    folder = Path(designs_folder)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.toml"
    path.write_text(published_design_text(design, name, result.get("world", DEFAULT_WORLD)),
                    encoding="utf-8")
    return {"agent": name, "job": job_id, "design": str(path),
            "serve": f"quixote serve --config {path}",
            "conditions": result["conditions"]}


def published_stimuli(engine: Engine, agents: Iterable[str],
                      conditions: Iterable[str]) -> dict[tuple[str, str], Stimulus]:
    """The replays of published ``agents`` as stimuli, checked against the table's hashes."""
    agents, conditions = list(agents), list(conditions)
    if not agents:
        return {}
    rows = {row["name"]: row for row in published(engine)}
    unknown = [a for a in agents if a not in rows]
    if unknown:
        raise ValueError(f"study.comparison_agents names {unknown!r}, which no workbench "
                         f"publish made; expected one of {sorted(rows)!r}")
    stimuli = {}
    for agent in agents:
        row = rows[agent]
        manifest = Path(row["folder"]) / MANIFEST_NAME
        recorded = {r["condition"]: r["sha256"] for r in row["replays"]}
        for entry, replay in manifest_replays(manifest):
            condition = entry["condition"]
            if condition not in conditions:
                continue
            if recorded.get(condition) != entry["sha256"]:
                raise ValueError(f"{manifest}: the {condition} replay is not the one "
                                 f"published as {agent} (sha256 differs)")
            stimuli[(agent, condition)] = Stimulus(
                agent, condition, entry["sha256"],
                redacted_view(replay, Path(row["folder"]) / entry["file"]))
    missing = [f"{a} {c}" for a in agents for c in conditions if (a, c) not in stimuli]
    if missing:
        raise ValueError(f"published agents lack replays for {', '.join(missing)}")
    return stimuli
