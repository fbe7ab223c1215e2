"""Robustness experiments (paper section 6): events that map to no action, and events that
map to several. Every sweep is a list of independent, seeded training jobs run through a
``concurrent.futures.Executor``: a local process pool, or a Dask cluster."""

from agents.experiments.jobs import JobResult, TrainingJob, make_executor, run_job, run_sweep

__all__ = ["JobResult", "TrainingJob", "make_executor", "run_job", "run_sweep"]
