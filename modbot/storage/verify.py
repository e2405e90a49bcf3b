"""Verification of a whole store before a run continues from it.

Reading every table through the checked readers raises StoreError at the first damaged
value, so a run is resumed only from a store that is intact throughout, and the checkpoint
must be the last committed generation's (a run continues from exactly where it stopped).
"""

from __future__ import annotations

from modbot.storage.reads import StoreReads
from modbot.storage.rows import damaged


def verify(store: StoreReads) -> None:
    """StoreError at the first damaged value or an inconsistent checkpoint; nothing else."""
    store.info()
    checkpoint, last = store.checkpoint(), store.last_generation()
    if (None if checkpoint is None else checkpoint[0]) != last:
        at = "none" if checkpoint is None else f"generation {checkpoint[0]}"
        raise damaged(str(store.path), f"the checkpoint ({at}) is not of the last committed generation ({last})")
    store.generation_arrays()
    store.evaluations()
    store.population_array()
    store.elite_history()
    store.recheck()
    if store.schema_version >= 2:
        store.results()
