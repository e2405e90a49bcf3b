"""Several runs of a campaign in flight at once on shared workers, so a cluster stays busy.

One run alone leaves workers idle: while it waits for the slowest robots of a batch, and
while it selects and commits between batches, nothing else is queued; with results reused
a batch also holds fewer simulations than workers. Here up to K runs proceed at once, all
submitting to the same workers (a Dask cluster's scheduler, or one local process pool),
whose queue then always holds work: on a cluster each run in flight is a process with its
own client (so the runs' own Python work is not serialised by one GIL), on a local pool a
thread. Each run keeps its own RNG, cache and store, and its results come back in its own
submission order, so every run is identical to the same run alone. Runs are started in
campaign order; a run that is already finished (or stalled) is skipped, an unfinished one
resumed: a killed campaign restarted continues every run.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import queue
import signal
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from modbot.errors import ModbotError
from modbot.lifetime import die_with_parent
from modbot.search.campaign import Job, job_status, open_job
from modbot.search.cluster import ClusterSecurity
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

    A run in flight keeps about (batch x new share) / task_robots tasks queued per
    generation (about 80 new robots of a batch of 200), and between two batches it leaves
    the workers for its own selection and commit. `benchmarks/campaign_scale.py` models the
    campaign: about 10 x workers x task_robots / batch runs keep >= 90 % of the workers busy
    (7 on 64 workers; all 90 of a paper campaign on 256). At least 2, so one run's own work
    overlaps another's batch; never more than the runs; 1 when the evaluator cannot be
    shared (one local worker).
    """
    if not evaluator.concurrent or evaluator.workers < 2 or not jobs:
        return 1
    batch = min(j.config.batch_size for j in jobs)
    wanted = math.ceil(10 * evaluator.workers * evaluator.task_robots / batch)
    return max(1, min(len(jobs), max(2, wanted)))


def run_one(
    index: int,
    job: Job,
    evaluator: Evaluator,
    on_event: Callable[[Event], None],
    should_stop: Callable[[], bool],
) -> RunSummary | None:
    """Run (or resume, or skip when ended) one job of a campaign, reporting its events."""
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
            should_stop=should_stop,
        )
    on_event(JobEnded(index, job, summary))
    return summary


def run_jobs(
    jobs: Sequence[Job],
    evaluator: Evaluator,
    concurrent: int,
    on_event: Callable[[Event], None],
    stop: threading.Event | None = None,
) -> list[RunSummary | None]:
    """Run every job, at most ``concurrent`` at once; the summary of each (None if skipped).

    On a Dask cluster each run in flight is a process of its own with its own client of
    the cluster's scheduler: a run's main-process work (variation, selection, commits; a
    few hundred ms per generation) then uses its own core instead of sharing the GIL with
    every other run. On a local pool the runs are threads sharing the pool. ``on_event``
    is called in this process (from the runs' threads for a pool: it must be thread-safe).
    The first error of any run stops the others after their generation in flight and is
    raised here; so is a KeyboardInterrupt (committed work stays).
    """
    if concurrent < 1:
        raise ValueError("concurrent must be at least 1")
    concurrent = min(concurrent, max(1, len(jobs)))  # more would only be idle slots
    address = getattr(evaluator, "scheduler_address", None)
    if concurrent > 1 and isinstance(address, str):
        return _in_processes(jobs, address, getattr(evaluator, "security", None), concurrent, on_event)
    return _in_threads(jobs, evaluator, concurrent, on_event, stop or threading.Event())


def _in_threads(
    jobs: Sequence[Job],
    evaluator: Evaluator,
    concurrent: int,
    on_event: Callable[[Event], None],
    stop: threading.Event,
) -> list[RunSummary | None]:
    todo: queue.SimpleQueue[tuple[int, Job]] = queue.SimpleQueue()
    for item in enumerate(jobs):
        todo.put(item)
    summaries: list[RunSummary | None] = [None] * len(jobs)
    errors: list[BaseException] = []

    def worker() -> None:
        while not stop.is_set():
            try:
                index, job = todo.get_nowait()
            except queue.Empty:
                return
            try:
                summaries[index] = run_one(index, job, evaluator, on_event, stop.is_set)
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


# ---- one process per run in flight (Dask clusters) ---------------------------------------
def _portable(exc: BaseException) -> BaseException:
    """The error as the parent can receive it (a ModbotError keeps its class and message)."""
    if isinstance(exc, ModbotError):
        return exc
    return ModbotError(f"a run failed: {type(exc).__name__}: {exc}")


def _process_main(
    address: str, security: ClusterSecurity | None, jobs: Any, events: Any, stop: Any, parent: int
) -> None:
    """A child process: run jobs from the queue on its own client of the cluster."""
    die_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent stops the campaign
    if os.getppid() != parent:  # the parent died before the death signal was armed
        return
    from modbot.search.evaluators import DaskEvaluator

    try:
        with DaskEvaluator(address, security=security) as evaluator:
            while not stop.is_set():
                item = jobs.get()
                if item is None:
                    break
                index, job = item
                run_one(index, job, evaluator, lambda e: events.put(("event", e)), stop.is_set)
    except BaseException as exc:  # noqa: BLE001 - reported to the parent
        events.put(("error", _portable(exc)))
    events.put(("exit", None))


def _in_processes(
    jobs: Sequence[Job],
    address: str,
    security: ClusterSecurity | None,
    concurrent: int,
    on_event: Callable[[Event], None],
) -> list[RunSummary | None]:
    ctx = multiprocessing.get_context("spawn")
    todo: Any = ctx.Queue()
    events: Any = ctx.Queue()
    stop = ctx.Event()
    n = min(concurrent, len(jobs))
    for item in enumerate(jobs):
        todo.put(item)
    for _ in range(n):
        todo.put(None)
    procs = [
        ctx.Process(target=_process_main, args=(address, security, todo, events, stop, os.getpid()), daemon=True)
        for _ in range(n)
    ]
    for p in procs:
        p.start()
    summaries: list[RunSummary | None] = [None] * len(jobs)
    error: BaseException | None = None
    exited = 0
    try:
        while exited < n:
            try:
                kind, payload = events.get(timeout=0.5)
            except queue.Empty:
                dead = [p.exitcode for p in procs if p.exitcode not in (None, 0)]
                if dead:
                    raise ModbotError(f"a run process died (exit code {dead[0]}); restart to resume") from None
                continue
            if kind == "event":
                if isinstance(payload, JobEnded):
                    summaries[payload.index] = payload.summary
                on_event(payload)
            elif kind == "error":
                error = error or payload
                stop.set()
            else:
                exited += 1
    except BaseException:
        stop.set()
        for p in procs:
            p.terminate()
        raise
    finally:
        for p in procs:
            p.join(timeout=30)
            if p.is_alive():
                p.terminate()
    if error is not None:
        raise error
    return summaries
