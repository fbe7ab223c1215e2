"""Training a workbench agent with Q-learning (the paper's rule, or with its options), away
from the requests.

A job is a row of ``workbench_jobs``: the project version it trains, its settings, its
status (``queued`` -> ``running`` -> ``done`` or ``failed``), its progress (0-1, written as
the episodes go) and, once done, its result: the trained agent's verdict per condition and
its three replays. The server runs jobs in one worker *process*
(:class:`TrainingWorker`), so training competes with the participants' requests for a
core, never for the server's interpreter lock; ``quixote workbench train`` runs the same
:func:`run_training` in the foreground.
"""

from __future__ import annotations

import functools
import json
import multiprocessing
import os
import secrets
import threading
import time
from concurrent.futures import Future, ProcessPoolExecutor
from pathlib import Path
from typing import Any

from sqlalchemy import Engine, select

from study_server.storage.db import (
    create_study_engine,
    now_iso,
    read_transaction,
    write_transaction,
)
from study_server.workbench.storage import workbench_jobs

__all__ = ["JOB_STATES", "RULE_OPTIONS", "TrainingWorker", "create_job", "fail_orphaned_jobs",
           "job", "jobs", "rule_name", "run_training"]

JOB_STATES = ("queued", "running", "done", "failed")
_MAX_EPISODES = 2_000_000


RULE_OPTIONS = {"expected_outcomes": "Expected outcomes", "optimistic": "Optimistic start"}
"""Q-learning's two options (:class:`agents.qlearning.QLearningConfig`) a job may turn on,
with the label the Train page gives each; with neither, the paper's rule. On learned corpora
the paper's rule may need more than its 200,000 episodes where either option does not
(docs/stories-and-agents.md, "Stories as people write them")."""


def _settings(episodes: Any, seed: Any, options: Any = ()) -> dict[str, Any]:
    for name, value, low, high in (("episodes", episodes, 1, _MAX_EPISODES),
                                   ("seed", seed, 0, 2**31 - 1)):
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            raise ValueError(f"{name} {value!r} is not valid; expected a whole number from "
                             f"{low} to {high}")
    if not isinstance(options, list | tuple) or not all(isinstance(o, str) for o in options):
        raise ValueError(f"options {options!r} are not valid; expected a list of "
                         f"{', '.join(RULE_OPTIONS)}")
    unknown = sorted(set(options) - set(RULE_OPTIONS))
    if unknown:
        raise ValueError(f"unknown Q-learning option {unknown[0]!r}; expected "
                         f"{', '.join(RULE_OPTIONS)}")
    return {"episodes": episodes, "seed": seed,
            **{option: option in options for option in RULE_OPTIONS}}


def rule_name(settings: dict[str, Any]) -> str:
    """How a job's settings learn, in words: the paper's rule, or the options it adds."""
    chosen = [label.lower() for option, label in RULE_OPTIONS.items() if settings.get(option)]
    return "Q-learning, " + (" and ".join(chosen) if chosen else "the paper's rule")


def create_job(engine: Engine, project_id: int, version: int, episodes: Any = 200_000,
               seed: Any = 0, options: Any = ()) -> str:
    """A queued training job of one project version; its id. ``options``: any of
    :data:`RULE_OPTIONS` (none: the paper's Q-learning)."""
    settings = _settings(episodes, seed, options)
    job_id = secrets.token_hex(8)
    with write_transaction(engine) as connection:
        connection.execute(workbench_jobs.insert().values(
            id=job_id, project_id=project_id, version=version, status="queued",
            progress=0.0, message="waiting for the worker", settings=json.dumps(settings),
            result=None, created_at=now_iso(), updated_at=now_iso()))
    return job_id


def _row(row) -> dict[str, Any]:
    data = dict(row._mapping)
    data["settings"] = json.loads(data["settings"])
    data["result"] = json.loads(data["result"]) if data["result"] else None
    return data


def job(engine: Engine, job_id: str) -> dict[str, Any]:
    """One job, else ``KeyError``."""
    with read_transaction(engine) as connection:
        row = connection.execute(select(workbench_jobs).where(
            workbench_jobs.c.id == job_id)).first()
    if row is None:
        raise KeyError(f"no training job {job_id!r}")
    return _row(row)


def jobs(engine: Engine, project_id: int) -> list[dict[str, Any]]:
    """A project's jobs, newest first."""
    query = (select(workbench_jobs).where(workbench_jobs.c.project_id == project_id)
             .order_by(workbench_jobs.c.created_at.desc()))
    with read_transaction(engine) as connection:
        return [_row(r) for r in connection.execute(query)]


def _update(engine: Engine, job_id: str, **values: Any) -> None:
    with write_transaction(engine) as connection:
        connection.execute(workbench_jobs.update().where(workbench_jobs.c.id == job_id)
                           .values(updated_at=now_iso(), **values))


def fail_orphaned_jobs(engine: Engine) -> int:
    """Mark jobs left queued or running by a stopped server as failed; how many."""
    with write_transaction(engine) as connection:
        return connection.execute(
            workbench_jobs.update().where(workbench_jobs.c.status.in_(("queued", "running")))
            .values(status="failed", updated_at=now_iso(),
                    message="the server stopped before this job finished; train again")
        ).rowcount


@functools.cache
def _process_workbench():
    """The worker process's one derivation (made at its first job): its models and worlds
    are loaded once a process, not once a job."""
    # the derivation's models, loaded in the worker process at its first job
    from study_server.workbench.learning import Workbench

    return Workbench()


def run_training(database_url: str, job_id: str, folder: str | Path,
                 workbench=None) -> dict[str, Any]:
    """Train the job's agent, judge it, write its policy and replays under ``folder``/job id.

    Opens its own engine (it runs in a worker process). Progress and the outcome are written
    to the job's row; a failure is recorded there too, with its reason. ``workbench``: the
    derivation to learn the job's version with (the command line's own; default: the
    process's one, made at its first job).
    """
    engine = create_study_engine(database_url, pool_size=2)
    try:
        return _train(engine, job_id, Path(folder) / job_id,
                      workbench if workbench is not None else _process_workbench())
    except Exception as error:  # noqa: BLE001 - any failure must reach the researcher
        _update(engine, job_id, status="failed", message=f"{type(error).__name__}: {error}")
        raise
    finally:
        engine.dispose()


def _train(engine: Engine, job_id: str, out: Path, workbench) -> dict[str, Any]:
    # Training's own modules (Q-learning's compiled loop, the solver, the replays) are loaded
    # in the worker process that runs the job, not in the server that imports this module.
    from agents.conditions import Condition
    from agents.mapping import mapping_toml
    from agents.optimality import compare_with_exact
    from agents.policies import TabularPolicy, q_table_sha256
    from agents.product import compile_story_product
    from agents.qlearning import QLearningConfig, train_q_learning
    from agents.reward import StoryReward
    from agents.rollout import rollout
    from replays.manifest import manifest_entry, write_manifest
    from replays.recording import replay_from_rollout
    from replays.replay_format import replay_bytes
    from study_server.workbench.behaviour import (
        errands,
        first_unacceptable_step,
        judged_rollouts,
    )
    from study_server.workbench.store import WorkbenchStore

    record = job(engine, job_id)
    started = time.perf_counter()
    _update(engine, job_id, status="running", message="building the tree and the MDP")
    store = WorkbenchStore(engine, workbench)
    state = store.version(record["project_id"], record["version"])["state"]
    learned = store.workbench.learn(state)
    world = learned.world
    judge = world.judge  # Pharmacy World's hand-made corpus; None in another world
    tree, mapping = learned.tree, learned.mapping
    if judge is None:
        mdp = compile_story_product(world.tables, tree, mapping, StoryReward(),
                                    triggers=world.triggers)
    else:
        mdp = compile_story_product(judge.world, tree, mapping, judge.story_reward)
    settings = record["settings"]
    config = QLearningConfig(episodes=settings["episodes"], seed=settings["seed"],
                             **{option: settings.get(option, False) for option in RULE_OPTIONS})
    last = [0.0]

    def progress(done: int, total: int) -> None:
        now = time.perf_counter()
        if now - last[0] >= 0.25 or done == total:
            last[0] = now
            _update(engine, job_id, progress=done / total,
                    message=f"Q-learning: {done:,} of {total:,} episodes")

    _update(engine, job_id, message=f"{rule_name(settings)} on {mdp.n_states:,} states")
    q, stats = train_q_learning(mdp, config, on_progress=progress)
    policy = TabularPolicy("quixote", mdp, q, {})
    out.mkdir(parents=True, exist_ok=True)
    (out / "mapping.toml").write_text(mapping_toml(mapping, header=[
        "Written by the workbench: each learned event and the actions the agent was trained "
        "with."]), encoding="utf-8")
    (out / "stories.jsonl").write_text("".join(
        json.dumps({"story": i, "events": [[e, e] for e in s]}) + "\n"
        for i, s in enumerate(learned.clean_sequences, start=1)), encoding="utf-8")
    verdicts, entries = {}, []
    policy_hash = q_table_sha256(q)
    if judge is None:  # judged as quixote stories learn judges another world's agent
        judged = [(run, v.to_dict()) for run, v in judged_rollouts(policy, tree, mapping)]
    else:
        judged = []
        for condition in Condition:
            run = rollout(policy, condition, judge.tree, judge.mapping)
            step, problem = first_unacceptable_step(run, judge.tree, judge.world_map)
            judged.append((run, {"condition": condition.label, "acceptable": run.acceptable,
                                 "errands": list(errands(run, judge.world_map)),
                                 "problem": "" if run.acceptable else problem}))
    for run, verdict in judged:
        verdicts[verdict["condition"]] = {
            "acceptable": verdict["acceptable"], "errands": list(verdict["errands"]),
            "problem": verdict["problem"], "steps": len(run.steps)}
        replay = replay_from_rollout(run, judge.world_map if judge is not None
                                     else world.world, seed=config.seed,
                                     policy_hash=policy_hash)
        data = replay_bytes(replay)
        name = f"quixote-{verdict['condition']}.json"
        (out / name).write_bytes(data)
        entries.append(manifest_entry("quixote", verdict["condition"], name, data))
    write_manifest(entries, out)
    optimality = compare_with_exact(policy)
    result = {"conditions": verdicts, "folder": str(out), "policy_hash": policy_hash,
              "world": world.name,
              "optimality": optimality.to_dict(),
              "states": mdp.n_states, "tree_nodes": tree.n_nodes,
              "environment_steps": stats["environment_steps"],
              "seconds": round(time.perf_counter() - started, 3),
              "replays": [{k: e[k] for k in ("condition", "file", "sha256")} for e in entries]}
    (out / "result.json").write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
    ok = all(v["acceptable"] for v in verdicts.values())
    message = ("trained: acceptable in C1-C3" if ok else "trained, but NOT acceptable in "
               + ", ".join(c for c, v in verdicts.items() if not v["acceptable"]))
    if optimality.optimal:
        message += "; Q-learning's agent equals value iteration's"
    else:
        message += ("; Q-learning's agent differs from value iteration's in "
                    + ", ".join(c.condition.label for c in optimality.conditions
                                if not c.optimal)
                    + " (more episodes, or an option, reach the optimum)")
    _update(engine, job_id, status="done", progress=1.0, result=json.dumps(result),
            message=message)
    return result


def _worker_started(parent: int) -> None:
    """In the worker: yield the processor to the server's requests, let go of the server's
    terminal and pipes, and end with the server."""
    if hasattr(os, "nice"):
        os.nice(10)  # participants' answers come first; training waits for a free core
    quiet = os.open(os.devnull, os.O_RDWR)
    for descriptor in (0, 1, 2):  # a pipe held open here would outlive the server
        os.dup2(quiet, descriptor)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(0)

    threading.Thread(target=watch, name="watch-server", daemon=True).start()


class TrainingWorker:
    """One background process that runs the server's training jobs, one at a time."""

    def __init__(self, database_url: str, folder: str | Path) -> None:
        self.database_url = database_url
        self.folder = Path(folder)
        self._executor: ProcessPoolExecutor | None = None

    def submit(self, job_id: str) -> Future:
        """Run ``job_id`` in the worker process (started on first use)."""
        if self._executor is None:
            self._executor = ProcessPoolExecutor(
                max_workers=1, mp_context=multiprocessing.get_context("spawn"),
                initializer=_worker_started, initargs=(os.getpid(),))
        return self._executor.submit(run_training, self.database_url, job_id,
                                     str(self.folder))

    def shutdown(self) -> None:
        """Stop the worker process (a running job is left to finish)."""
        if self._executor is not None:
            self._executor.shutdown(wait=False, cancel_futures=True)
