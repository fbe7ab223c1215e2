"""Workbench projects in the study's database: every edit a new version, never lost.

An edit names the version it was made on (``base``). When that is still the latest, it is
applied. When another edit (another tab, a script) saved a newer version meanwhile, the edit
is applied to the newer version if it touches nothing those newer versions changed (the
answer says so), and refused with :class:`Conflict` naming what changed, and in which
version, if it does. A version is never overwritten: earlier states can be compared and
restored (a restore is itself a new version).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

from sqlalchemy import Engine, select
from sqlalchemy.exc import IntegrityError

from study_server.storage.db import now_iso, read_transaction, write_transaction
from study_server.workbench.event_edits import (
    EVENT_OPS,
    EditError,
    apply_event_edit,
    edit_touches,
)
from study_server.workbench.learning import StoryError, Workbench
from study_server.workbench.mapping_choice import action_options
from study_server.workbench.project import apply_edit, describe_edit, empty_state, state_json
from study_server.workbench.storage import workbench_projects, workbench_versions
from study_server.workbench.worlds import DEFAULT_WORLD, project_world_name

__all__ = ["Conflict", "NotFound", "WorkbenchStore", "compare_states"]

_ALL_EVENTS = ("stories", "threshold:min_event_size", "threshold:clustering")
"""Changes after which every event may be another: they conflict with any event edit."""


class Conflict(Exception):
    """An edit refused because the project changed under it (HTTP 409)."""


class NotFound(Exception):
    """No such project or version (HTTP 404)."""


def _name(value: Any) -> str:
    if not isinstance(value, str) or not value.strip() or len(value.strip()) > 64:
        raise ValueError(f"project name {value!r} is not valid; expected 1-64 characters")
    return value.strip()


def compare_states(old: Mapping[str, Any], new: Mapping[str, Any]) -> dict[str, Any]:
    """What differs between two states: stories, thresholds, event edits, mapping."""
    diff: dict[str, Any] = {}
    if old.get("stories") != new.get("stories"):
        diff["stories"] = {
            "old": old["stories"] and {k: old["stories"][k] for k in ("source", "format")},
            "new": new["stories"] and {k: new["stories"][k] for k in ("source", "format")}}
    if old.get("thresholds") != new.get("thresholds"):
        diff["thresholds"] = {"old": old.get("thresholds"), "new": new.get("thresholds")}
    old_edits, new_edits = old.get("edits", []), new.get("edits", [])
    common = 0
    while (common < min(len(old_edits), len(new_edits))
           and old_edits[common] == new_edits[common]):
        common += 1
    if common < max(len(old_edits), len(new_edits)):
        diff["event_edits"] = {"only_old": [describe_edit(e) for e in old_edits[common:]],
                               "only_new": [describe_edit(e) for e in new_edits[common:]]}
    old_map, new_map = old.get("mapping", {}), new.get("mapping", {})
    changed = {e: {"old": old_map.get(e), "new": new_map.get(e)}
               for e in sorted(set(old_map) | set(new_map)) if old_map.get(e) != new_map.get(e)}
    if changed:
        diff["mapping"] = changed
    return diff


class WorkbenchStore:
    """Projects and their versions on one engine; ``workbench`` derives and checks states."""

    def __init__(self, engine: Engine, workbench: Workbench | None = None) -> None:
        self.engine = engine
        self.workbench = workbench or Workbench()

    # -- projects -------------------------------------------------------------------------
    def create_project(self, name: Any, world: Any = DEFAULT_WORLD) -> dict[str, Any]:
        """A new, empty project (version 1) of the shipped world file ``world``."""
        name = _name(name)
        state = empty_state(world)
        try:
            with write_transaction(self.engine) as connection:
                pid = connection.execute(workbench_projects.insert().values(
                    name=name, created_at=now_iso(), head=1)).inserted_primary_key[0]
                connection.execute(workbench_versions.insert().values(
                    project_id=pid, number=1, created_at=now_iso(), base=None,
                    edit=json.dumps({"op": "create"}), touches="[]",
                    summary=f"project {name!r} created in {world}", state=state_json(state)))
        except IntegrityError:
            raise ValueError(f"project name {name!r} is taken; expected a new name") from None
        return self.project(pid)

    def projects(self, search: str = "") -> list[dict[str, Any]]:
        """Every project, newest first (``search`` filters names), each with the world file
        it was created in (``world``: its first version names it)."""
        first = workbench_versions.c
        query = (select(workbench_projects, first.state)
                 .join(workbench_versions, (first.project_id == workbench_projects.c.id)
                       & (first.number == 1))
                 .order_by(workbench_projects.c.id.desc()))
        with read_transaction(self.engine) as connection:
            rows = [dict(r._mapping) for r in connection.execute(query)]
        for row in rows:
            row["world"] = project_world_name(json.loads(row.pop("state")))
        return [r for r in rows if search.lower() in r["name"].lower()]

    def project(self, project: int | str) -> dict[str, Any]:
        """One project by id or name, else :class:`NotFound`."""
        column = (workbench_projects.c.id if isinstance(project, int) or str(project).isdigit()
                  else workbench_projects.c.name)
        value = int(project) if column is workbench_projects.c.id else project
        with read_transaction(self.engine) as connection:
            row = connection.execute(select(workbench_projects).where(column == value)).first()
        if row is None:
            raise NotFound(f"no workbench project {project!r}")
        return dict(row._mapping)

    # -- versions -------------------------------------------------------------------------
    def version(self, project_id: int, number: int | None = None) -> dict[str, Any]:
        """One version (default: the latest) with its state decoded."""
        with read_transaction(self.engine) as connection:
            if number is None:
                number = connection.scalar(select(workbench_projects.c.head).where(
                    workbench_projects.c.id == project_id))
            row = connection.execute(select(workbench_versions).where(
                workbench_versions.c.project_id == project_id,
                workbench_versions.c.number == number)).first()
        if row is None:
            raise NotFound(f"project {project_id} has no version {number!r}")
        data = dict(row._mapping)
        data["state"] = json.loads(data["state"])
        data["edit"] = json.loads(data["edit"])
        data["touches"] = json.loads(data["touches"])
        return data

    def versions(self, project_id: int) -> list[dict[str, Any]]:
        """Every version, newest first, without the states."""
        c = workbench_versions.c
        query = (select(c.number, c.created_at, c.base, c.summary)
                 .where(c.project_id == project_id).order_by(c.number.desc()))
        with read_transaction(self.engine) as connection:
            return [dict(r._mapping) for r in connection.execute(query)]

    def compare(self, project_id: int, old: int, new: int) -> dict[str, Any]:
        """What changed from version ``old`` to version ``new``."""
        return compare_states(self.version(project_id, old)["state"],
                              self.version(project_id, new)["state"])

    def _changed_since(self, project_id: int, base: int) -> list[tuple[int, str, set[str]]]:
        c = workbench_versions.c
        query = (select(c.number, c.summary, c.touches)
                 .where(c.project_id == project_id, c.number > base).order_by(c.number))
        with read_transaction(self.engine) as connection:
            return [(r.number, r.summary, set(json.loads(r.touches)))
                    for r in connection.execute(query)]

    def _check(self, state: Mapping[str, Any], new_state: Mapping[str, Any],
               edit: Mapping[str, Any]) -> list[str]:
        """Check ``edit`` against the events of ``state``; what it touches."""
        op = edit.get("op")
        if op == "stories" or str(op) == "thresholds":
            self.workbench.learn(new_state)  # StoryError names the line
            return []
        learned = self.workbench.learn(state)
        if op in EVENT_OPS:
            apply_event_edit(learned.clustering, edit)
            return edit_touches(edit, learned.clustering)
        if op == "map":
            names = {e.name for e in learned.clustering.events}
            if edit["event"] not in names:
                raise EditError(f"event {edit['event']!r} does not exist (any more); expected "
                                f"one of {sorted(names)!r}")
            world = self.workbench.world(state)
            options = action_options(world)
            bad = [a for a in edit.get("actions") or () if a not in options]
            if bad:
                raise EditError(f"actions {bad!r} are not actions of {world.title}; "
                                f"expected some of {options!r}")
        return []

    def edit(self, project_id: int, base: Any, edit: Mapping[str, Any]) -> dict[str, Any]:
        """Apply ``edit``, made on version ``base``; the new version and how it was applied.

        Raises :class:`Conflict` (changed under it), :class:`EditError` or
        :class:`StoryError` (bad edit), :class:`NotFound`.
        """
        if isinstance(base, bool) or not isinstance(base, int):
            raise EditError(f"base version {base!r} is not valid; expected the number of the "
                            "version the edit was made on")
        if not isinstance(edit, Mapping):
            raise EditError(f"edit {edit!r} is not valid; expected a JSON object with an 'op'")
        for _attempt in range(20):
            head = self.version(project_id)
            if not 1 <= base <= head["number"]:
                raise NotFound(f"project {project_id} has no version {base}; its latest is "
                               f"{head['number']}")
            state = head["state"]
            if edit.get("op") == "restore":
                new_state = self.version(project_id, edit.get("version"))["state"]
                touches, mine = ["stories"], {"*"}
            else:
                new_state, touches = apply_edit(state, edit)
                mine = set(touches)
            later = self._changed_since(project_id, base)
            for number, summary, changed in later:
                clash = mine & changed
                if "*" in mine or "stories" in changed or (
                        changed & set(_ALL_EVENTS) and any(t.startswith("event:")
                                                           for t in mine)):
                    clash = clash or (changed or {"the project"})
                if clash:
                    what = ", ".join(sorted(t.split(":", 1)[-1] for t in clash))
                    raise Conflict(
                        f"not applied: version {number} ({summary}) changed {what} after "
                        f"your version {base}; reload to see the latest version "
                        f"({head['number']}) and edit again")
            try:
                extra = self._check(state, new_state, edit) if edit.get("op") != "restore" \
                    else []
            except (EditError, StoryError) as error:
                if later:
                    raise Conflict(f"not applied: {error} (the project changed after your "
                                   f"version {base}; latest is {head['number']})") from None
                raise
            touches = sorted(set(touches) | set(extra))
            number = head["number"] + 1
            with write_transaction(self.engine) as connection:
                current = connection.scalar(
                    select(workbench_projects.c.head).where(
                        workbench_projects.c.id == project_id).with_for_update())
                if current != head["number"]:
                    continue  # saved meanwhile: check again against the newer version
                summary = describe_edit(edit)
                connection.execute(workbench_versions.insert().values(
                    project_id=project_id, number=number, created_at=now_iso(), base=base,
                    edit=json.dumps(dict(edit), ensure_ascii=False),
                    touches=json.dumps(touches), summary=summary[:300],
                    state=state_json(new_state)))
                connection.execute(workbench_projects.update().where(
                    workbench_projects.c.id == project_id).values(head=number))
            note = ""
            if later:
                note = (f"applied to version {head['number']}, which was saved after your "
                        f"version {base} (it changed other things)")
            return {"version": number, "base": base, "rebased": bool(later), "note": note,
                    "summary": summary}
        raise Conflict("not applied: the project is being changed too fast; try again")
