"""The workbench's tables (stories -> events -> mapping -> agent), on the study's
:data:`~study_server.storage.tables.metadata`: projects, their versions, training jobs, and
the agents published from them (schema version 5)."""

from __future__ import annotations

from sqlalchemy import Column, Float, ForeignKey, Integer, String, Table, Text

from study_server.storage.tables import metadata

__all__ = ["published_agents", "workbench_jobs", "workbench_projects", "workbench_versions"]

workbench_projects = Table(
    "workbench_projects", metadata,
    Column("id", Integer, primary_key=True, autoincrement=True),
    Column("name", String(64), nullable=False, unique=True),
    Column("created_at", String(32), nullable=False),
    Column("head", Integer, nullable=False, doc="number of the latest version"),
)

workbench_versions = Table(
    "workbench_versions", metadata,
    Column("project_id", Integer, ForeignKey("workbench_projects.id"), primary_key=True),
    Column("number", Integer, primary_key=True, doc="1, 2, ... in the order saved"),
    Column("created_at", String(32), nullable=False),
    Column("base", Integer, nullable=True, doc="the version the edit was made on"),
    Column("edit", Text, nullable=False, doc="the edit, as JSON"),
    Column("touches", Text, nullable=False, doc="JSON list of what the edit changed"),
    Column("summary", String(300), nullable=False),
    Column("state", Text, nullable=False, doc="the whole project after the edit, as JSON"),
)

workbench_jobs = Table(
    "workbench_jobs", metadata,
    Column("id", String(32), primary_key=True),
    Column("project_id", Integer, ForeignKey("workbench_projects.id"), nullable=False),
    Column("version", Integer, nullable=False),
    Column("status", String(16), nullable=False, doc="queued, running, done or failed"),
    Column("progress", Float, nullable=False, doc="0 to 1"),
    Column("message", Text, nullable=False),
    Column("settings", Text, nullable=False, doc="JSON: episodes, seed"),
    Column("result", Text, nullable=True, doc="JSON: the trained agent's verdicts and files"),
    Column("created_at", String(32), nullable=False),
    Column("updated_at", String(32), nullable=False),
)

published_agents = Table(
    "published_agents", metadata,
    Column("name", String(16), primary_key=True, doc="the agent's name in study designs"),
    Column("project_id", Integer, ForeignKey("workbench_projects.id"), nullable=False),
    Column("version", Integer, nullable=False),
    Column("job_id", String(32), ForeignKey("workbench_jobs.id"), nullable=False),
    Column("folder", Text, nullable=False, doc="the folder of its replays"),
    Column("replays", Text, nullable=False,
           doc="JSON list of {condition, file, sha256}, one replay per condition"),
    Column("created_at", String(32), nullable=False),
)

