"""One training job of a sweep, and running many of them through an executor.

A :class:`TrainingJob` is plain data (picklable, hashable): what to remove from the tree,
which mapping to use, which solver and seed. :func:`run_job` builds the default scenario,
applies the job's changes, trains Quixote on the changed tree and mapping, rolls it out in
C1-C3 and judges each rollout against the *full* tree with the hand-made mapping. The same
job gives the same result whatever process or machine runs it.
"""

from __future__ import annotations

import multiprocessing
import time
import traceback
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field

__all__ = ["JobResult", "TrainingJob", "make_executor", "run_job", "run_sweep", "variant_jobs"]

CONDITIONS = ("C1", "C2", "C3")

MappingSpec = tuple[tuple[str, tuple[tuple[int, float, float], ...]], ...]
"""event -> ((trigger, weight, similarity), ...), the picklable form of an EventMapping."""


@dataclass(frozen=True)
class TrainingJob:
    """Everything one training run needs, as plain values."""

    experiment: str
    """Which sweep it belongs to: ``missing`` or ``ambiguous``."""
    variant: str
    """What this job changes, in words (e.g. ``without Withdraw Money``)."""
    solver: str = "q-learning"
    """``q-learning`` or ``exact`` (value iteration)."""
    seed: int = 0
    """Q-learning seed."""
    episodes: int = 200_000
    """Q-learning episodes."""
    removed_events: tuple[str, ...] = ()
    """Events whose every node is removed from the tree."""
    removed_nodes: tuple[int, ...] = ()
    """Nodes removed from the tree all at once, numbered as in the full tree; a number that
    is not a node fails the job. Removed before ``removed_events``."""
    mapping: MappingSpec | None = None
    """The event-to-action mapping to train with (None: the hand-made one)."""

    def settings(self) -> dict:
        """The job's settings as a JSON-ready dict."""
        data = asdict(self)
        data["mapping"] = None if self.mapping is None else {
            event: [list(t) for t in triggers] for event, triggers in self.mapping}
        return data


def variant_jobs(experiment: str, variant: str, seeds: Sequence[int], episodes: int,
                 **changes) -> list[TrainingJob]:
    """One variant's jobs: value iteration, then Q-learning on each seed."""
    return [TrainingJob(experiment, variant, solver="exact", **changes),
            *(TrainingJob(experiment, variant, seed=s, episodes=episodes, **changes)
              for s in seeds)]


@dataclass(frozen=True)
class JobResult:
    """What a job found, or why it failed."""

    job: TrainingJob
    conditions: dict = field(default_factory=dict)
    """Condition -> {acceptable, problem, actions (non-movement), steps, return}."""
    seconds: float = 0.0
    error: str = ""

    @property
    def ok(self) -> bool:
        """Whether the job ran to the end."""
        return not self.error

    @property
    def acceptable(self) -> bool:
        """Acceptable in every condition."""
        return self.ok and all(c["acceptable"] for c in self.conditions.values())


def run_job(job: TrainingJob) -> JobResult:
    """Train and judge one job (see the module docstring)."""
    # the training stack (numba) loads in the process that runs the job
    from agents.mapping import EventMapping, Trigger
    from agents.policies import TabularPolicy
    from agents.product import compile_story_product
    from agents.qlearning import QLearningConfig, train_q_learning
    from agents.rollout import rollout
    from agents.rules import MOVE_ACTIONS
    from agents.scenario import Scenario
    from agents.solver import solve_exactly

    started = time.perf_counter()
    scenario = Scenario()
    tree = scenario.tree
    if job.removed_nodes:
        tree = tree.without_nodes(job.removed_nodes)
    for event in job.removed_events:
        tree = tree.without_event(event)
    mapping = scenario.mapping
    if job.mapping is not None:
        mapping = EventMapping({event: tuple(Trigger(t, w, s) for t, w, s in triggers)
                                for event, triggers in job.mapping})
    mdp = compile_story_product(scenario.world, tree, mapping, scenario.story_reward)
    if job.solver == "exact":
        q = solve_exactly(mdp).q_values
    elif job.solver == "q-learning":
        q, _ = train_q_learning(mdp, QLearningConfig(episodes=job.episodes, seed=job.seed))
    else:
        raise ValueError(f"unknown solver {job.solver!r}; expected q-learning or exact")
    policy = TabularPolicy("quixote", mdp, q, job.settings())
    conditions = {}
    for condition in CONDITIONS:
        result = rollout(policy, condition, scenario.tree, scenario.mapping)
        conditions[condition] = {
            "acceptable": result.acceptable,
            "problem": result.problem,
            "actions": [s.label for s in result.steps if s.action not in MOVE_ACTIONS],
            "steps": len(result.steps),
            "return": round(result.total_return, 6),
        }
    return JobResult(job, conditions, round(time.perf_counter() - started, 3))


def _guarded(job: TrainingJob) -> JobResult:
    """:func:`run_job`, with a failure turned into a result that names the job."""
    try:
        return run_job(job)
    except Exception as error:  # noqa: BLE001 - one bad job must not sink the sweep
        detail = "".join(traceback.format_exception_only(type(error), error)).strip()
        return JobResult(job, error=f"{detail} (settings: {job.settings()})")


def run_sweep(jobs: Sequence[TrainingJob], executor: Executor, progress: bool = True,
              runner: Callable[[TrainingJob], JobResult] = _guarded) -> list[JobResult]:
    """Run every job through ``executor``; results come back in the order of ``jobs``."""
    futures = {executor.submit(runner, job): i for i, job in enumerate(jobs)}
    results: list[JobResult | None] = [None] * len(jobs)
    bar = None
    if progress:
        # tqdm only with a progress bar
        from tqdm import tqdm

        bar = tqdm(total=len(jobs), unit="job", desc="training jobs")
    for future in as_completed(futures):
        i = futures[future]
        try:
            results[i] = future.result()
        except Exception as error:  # noqa: BLE001 - a worker that died, not the job itself
            results[i] = JobResult(jobs[i], error=f"{type(error).__name__}: {error} "
                                                  f"(settings: {jobs[i].settings()})")
        if bar is not None:
            bar.update(1)
            if not results[i].ok:
                bar.write(f"job failed: {results[i].error}")
    if bar is not None:
        bar.close()
    return results  # type: ignore[return-value]


def make_executor(jobs: int = 1, scheduler: str | None = None):
    """A context manager giving an executor: a Dask cluster at ``scheduler``, else local processes.

    ``scheduler`` is a Dask scheduler address such as ``tcp://10.0.0.5:8786`` (needs the
    ``distributed`` package: ``pip install quixote-study[dask]``).
    """
    if scheduler:
        return _DaskExecutor(scheduler)
    if jobs < 1:
        raise ValueError(f"--jobs must be at least 1, got {jobs!r}")
    return ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn"))


class _DaskExecutor:
    """``Client(address).get_executor()``, closing the client afterwards."""

    def __init__(self, address) -> None:
        try:
            # the dask extra, optional
            from distributed import Client
        except ImportError:
            raise ValueError("a Dask scheduler needs the distributed package: "
                             "pip install 'quixote-study[dask]'") from None
        self.client = Client(address)

    def __enter__(self) -> Executor:
        return self.client.get_executor()

    def __exit__(self, *exc) -> None:
        self.client.close()
