"""Run stores (one SQLite database per run) and finding runs on disk.

All of modbot's SQL lives in this package: `RunStore` writes a generation at a time and
reads through typed, checked methods; `discovery` finds runs and opens a run's repertoire;
`bench_log` keeps a run's transfer log (real plays and the distances measured).
It imports `modbot.repertoire` and `modbot.genome`, nothing above them.
"""

from modbot.storage.bench_log import BENCH_LOG_NAME, BenchLog, Measurement, has_bench_log, read_measurements
from modbot.storage.discovery import (
    DEFAULT_RUNS_ROOT,
    NoRunError,
    Skipped,
    find_stores,
    is_run,
    newest_run,
    open_archive,
    resolve_run,
    run_created,
    run_name,
    runs_under,
)
from modbot.storage.rows import (
    EliteArrays,
    EvaluationRow,
    GenerationArrays,
    GenerationRow,
    PopulationRow,
    ResultRow,
    RunInfo,
)
from modbot.storage.run_store import GenerationRecord, RunStore
from modbot.storage.schema import (
    ENDED,
    FINISHED,
    RUNNING,
    SCHEMA_VERSION,
    STALLED,
    STORE_NAME,
    is_blank,
    store_path,
)

__all__ = [
    "BENCH_LOG_NAME",
    "DEFAULT_RUNS_ROOT",
    "ENDED",
    "FINISHED",
    "RUNNING",
    "SCHEMA_VERSION",
    "STALLED",
    "STORE_NAME",
    "BenchLog",
    "EliteArrays",
    "EvaluationRow",
    "GenerationArrays",
    "GenerationRecord",
    "GenerationRow",
    "Measurement",
    "NoRunError",
    "PopulationRow",
    "ResultRow",
    "RunInfo",
    "RunStore",
    "Skipped",
    "find_stores",
    "has_bench_log",
    "is_blank",
    "is_run",
    "newest_run",
    "open_archive",
    "read_measurements",
    "resolve_run",
    "run_created",
    "run_name",
    "runs_under",
    "store_path",
]
