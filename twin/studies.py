"""Optuna storages for the commands that search (``twin estimator tune``, ``twin legs sweep``):
one way to open a storage URL, safe when many workers open a fresh one at the same moment.

An SQLAlchemy URL (``sqlite:///study.db`` on one machine, ``postgresql://user:pw@host/db`` or
``mysql+pymysql://...`` for workers on many machines) opens Optuna's ``RDBStorage``, which alone
has heartbeats (a crashed worker's trial is failed and retried); ``journal:PATH`` opens Optuna's
journal file (``JournalFileBackend``), for one machine or a shared file system, without them.
"""

from __future__ import annotations

import random
import time
from typing import Any

from twin.errors import InputError

JOURNAL_PREFIX = "journal:"
# Workers that open a fresh storage together race to create its schema: SQLAlchemy's
# ``create_all`` checks for each table and then creates it, so the later one finds "table ...
# already exists" (SQLite, PostgreSQL) or a duplicate schema-version row.  The tables are made
# by then; opening again finds them.  A few tries, each after a short random wait.
_SCHEMA_TRIES = 8
_SCHEMA_WAIT_S = 0.05  # the first wait's scale; doubled at each try, a random fraction of it


def _schema_race(exc: BaseException) -> bool:
    """Whether ``exc`` is another worker creating the same schema at the same moment."""
    import sqlalchemy.exc

    if isinstance(exc, sqlalchemy.exc.IntegrityError):
        return True  # the schema-version row, inserted by both
    text = str(exc).lower()
    return isinstance(exc, sqlalchemy.exc.DBAPIError) and (
        "already exists" in text or "database is locked" in text or "duplicate" in text
    )


def open_storage(
    url: str,
    *,
    heartbeat_s: int | None = None,
    grace_s: int | None = None,
    max_retry: int | None = None,
    flag: str = "--storage",
) -> Any:
    """The Optuna storage at ``url``; ``InputError`` (one line, naming ``flag``) if it cannot
    be opened.  ``heartbeat_s``: each running trial records a heartbeat this often, and one
    silent for ``grace_s`` is failed by the next worker and retried (a new trial of the same
    parameters, at most ``max_retry`` times: ``RetryHeartbeatStaleTrialCallback``, which Optuna
    5 names for its earlier ``RetryFailedTrialCallback``); RDB storages only."""
    import optuna

    if url.startswith(JOURNAL_PREFIX):
        from optuna.storages.journal import JournalFileBackend, JournalStorage

        path = url[len(JOURNAL_PREFIX) :]
        if not path:
            raise InputError(f"{flag}: {url}: give the journal file, journal:PATH")
        try:
            return JournalStorage(JournalFileBackend(path))
        except OSError as exc:
            raise InputError(f"{flag}: {url}: cannot open ({exc.strerror})") from None
    kw: dict[str, Any] = {}
    if heartbeat_s is not None:
        kw = {
            "heartbeat_interval": heartbeat_s,
            "grace_period": grace_s,
            "heartbeat_stale_trial_callback": optuna.storages.RetryHeartbeatStaleTrialCallback(
                max_retry=max_retry
            ),
        }
    rng = random.Random()
    for attempt in range(_SCHEMA_TRIES):
        try:
            return optuna.storages.RDBStorage(url, **kw)
        except Exception as exc:  # noqa: BLE001 - SQLAlchemy's and Optuna's errors alike
            if attempt + 1 < _SCHEMA_TRIES and _schema_race(exc):
                time.sleep(rng.uniform(0.5, 1.0) * _SCHEMA_WAIT_S * 2**attempt)
                continue
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise InputError(f"{flag}: {url}: cannot open ({first})") from None
    raise AssertionError("unreachable")
