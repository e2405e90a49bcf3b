"""Several runs of a campaign in flight at once on one evaluator, so a cluster stays busy.

One run alone leaves workers idle: while it waits for the slowest robots of a batch, and
while it selects and commits between batches, nothing else is queued; with results reused
a batch also holds fewer simulations than workers. Here up to K runs proceed at once, one
thread each, all submitting to the same evaluator (one Dask client or process pool), whose
queue then always holds work. Each run keeps its own RNG, cache and store, and its results
come back in its own submission order, so every run is identical to the same run alone.
Runs are started in campaign order; a run that is already finished (or stalled) is
skipped, an unfinished one resumed: a killed campaign restarted continues every run.
"""

from __future__ import annotations

import math
import queue
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from modbot.search.campaign import Job, job_status, open_job
from modbot.search.evaluators import Evaluator
from modbot.search.runner import EvaluationProgress, EvolutionRun, Progress, RunSummary
from modbot.storage import ENDED


@dataclass(frozen=True)
class JobStarted:
    """A run started (``resumed_from`` None) or resumed, with its simulations so far."""

    index: int
    job: Job
    evaluations: int
    resumed_from: int | None


@dataclass(frozen=True)
class JobSkipped:
    """A run that had already ended (finished or stalled) before this campaign started."""

    index: int
    job: Job
    status: str


@dataclass(frozen=True)
class JobEvaluated:
    """Simulations of a run finished (`EvaluationProgress`)."""

    index: int
    job: Job
    progress: EvaluationProgress


@dataclass(frozen=True)
class JobGeneration:
    """A run committed a generation."""

    index: int
    job: Job
    progress: Progress


@dataclass(frozen=True)
class JobEnded:
    """A run ended (``summary.status``) or was stopped from outside (status RUNNING)."""

    index: int
    job: Job
    summary: RunSummary


Event = JobStarted | JobSkipped | JobEvaluated | JobGeneration | JobEnded


def default_concurrency(evaluator: Evaluator, jobs: Sequence[Job]) -> int:
    """Runs in flight by default: enough for every worker to find queued work.

    With a batch of b children, about b/2 of which are new robots (the issue's measured
    reuse shares are 55-73 %), K runs keep about K*b/2 simulations queued; K = 4 * workers
    / b, and at least 2 so one run's selection and commit overlap another's batch. The
    campaign_scale benchmark projects the utilisation this gives on 64 and 256 workers.
    An evaluator that cannot be shared between threads runs one run at a time.
    """
    if not evaluator.concurrent or evaluator.workers < 2 or not jobs:
        return 1
    batch = min(j.config.batch_size for j in jobs)
    return max(1, min(len(jobs), max(2, math.ceil(4 * evaluator.workers / batch))))


def run_jobs(
    jobs: Sequence[Job],
    evaluator: Evaluator,
    concurrent: int,
    on_event: Callable[[Event], None],
    stop: threading.Event | None = None,
) -> list[RunSummary | None]:
    """Run every job, at most ``concurrent`` at once; the summary of each (None if skipped).

    ``on_event`` is called from the runs' threads (it must be thread-safe). The first error
    of any run stops the others after their generation in flight and is raised here; so is
    a KeyboardInterrupt of the calling thread (``stop`` is set, committed work stays).
    """
    if concurrent < 1:
        raise ValueError("concurrent must be at least 1")
    stop = stop or threading.Event()
    todo: queue.SimpleQueue[tuple[int, Job]] = queue.SimpleQueue()
    for item in enumerate(jobs):
        todo.put(item)
    summaries: list[RunSummary | None] = [None] * len(jobs)
    errors: list[BaseException] = []

    def one(index: int, job: Job) -> RunSummary | None:
        status = job_status(job)
        if status in ENDED:
            assert status is not None
            on_event(JobSkipped(index, job, status))
            return None
        with open_job(job) as store:
            run = EvolutionRun(job.config, job.seed, store)
            on_event(JobStarted(index, job, run.evaluations, run.resumed_from))
            summary = run.run(
                evaluator,
                lambda p: on_event(JobGeneration(index, job, p)),
                on_evaluation=lambda p: on_event(JobEvaluated(index, job, p)),
                should_stop=stop.is_set,
            )
        on_event(JobEnded(index, job, summary))
        return summary

    def worker() -> None:
        while not stop.is_set():
            try:
                index, job = todo.get_nowait()
            except queue.Empty:
                return
            try:
                summaries[index] = one(index, job)
            except BaseException as exc:  # noqa: BLE001 - handed to the calling thread
                errors.append(exc)
                stop.set()
                return

    threads = [
        threading.Thread(target=worker, name=f"modbot-run-{k}", daemon=True) for k in range(min(concurrent, len(jobs)))
    ]
    for t in threads:
        t.start()
    try:
        for t in threads:
            while t.is_alive():
                t.join(0.5)
    except BaseException:
        stop.set()
        raise
    if errors:
        raise errors[0]
    return summaries
