"""What the running API holds: settings, database, catalog, caches, metrics, the worker thread.

Start-up (:meth:`AppState.start`) never fails on a database that is down: a background
thread migrates the database to head (``alembic upgrade head``), stores ``CPRIM_ADMIN_TOKEN``
as an admin token and starts the embedded worker, retrying every second until the database
answers. Until then ``/readyz`` says 503 and every request that needs the database gets 503
with ``Retry-After``; ``/healthz`` (the process is alive) is 200 throughout.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, TypeVar

from fastapi import Request
from starlette.concurrency import run_in_threadpool

from services.api.auth import Authenticator
from services.api.etag import BodyCache
from services.api.metrics import Metrics
from services.api.settings import ApiSettings
from services.errors import ConfigError, DatabaseUnavailableError
from services.registry.catalog import Catalog
from services.registry.connect import resolve_url
from services.registry.database import Database
from services.registry.hot import HotLookups
from services.registry.migrate import upgrade
from services.registry.tokens import ensure_token
from services.worker.run import Worker, WorkerOptions

logger = logging.getLogger("cprim.api")
T = TypeVar("T")
#: Wait between attempts to reach the database at start-up, seconds.
_RETRY_S = 1.0


@dataclass
class AppState:
    """Everything the routes use; one per application (``request.app.state.cprim``)."""

    settings: ApiSettings
    database: Database
    catalog: Catalog
    authenticator: Authenticator
    cache: BodyCache
    metrics: Metrics
    hot: HotLookups
    worker: Worker | None = None
    ready: threading.Event = field(default_factory=threading.Event)
    _stop: threading.Event = field(default_factory=threading.Event)
    _threads: list[threading.Thread] = field(default_factory=list)

    @classmethod
    def create(cls, settings: ApiSettings) -> AppState:
        """The state for ``settings`` (no database access yet)."""
        settings.data_dir.mkdir(parents=True, exist_ok=True)
        url = resolve_url(settings.data_dir, settings.database_url)
        database = Database(url)
        cache = BodyCache()
        state = cls(
            settings=settings,
            database=database,
            catalog=Catalog(url, create=False),
            authenticator=Authenticator(database, settings.token_cache_s),
            cache=cache,
            metrics=Metrics(cache),
            hot=HotLookups(database),
        )
        if settings.worker:
            options = WorkerOptions(
                lease_s=settings.lease_s, poll_s=settings.poll_s, figures=settings.figures
            )
            state.worker = Worker(
                database, state.catalog, options, on_finished=state.metrics.job_finished
            )
        return state

    def start(self) -> None:
        """Start the bootstrap thread (migrations, admin token, then the worker)."""
        thread = threading.Thread(target=self._bootstrap, name="cprim-bootstrap", daemon=True)
        self._threads.append(thread)
        thread.start()

    def _bootstrap(self) -> None:
        while not self._stop.is_set():
            try:
                upgrade(self.database)
                self._admin_token()
                break
            except DatabaseUnavailableError as exc:
                logger.warning("api: %s; retrying in %.0f s", exc, _RETRY_S)
                self._stop.wait(_RETRY_S)
            except ConfigError as exc:
                logger.error("api: %s", exc)
                break
        else:
            return
        self.ready.set()
        logger.info("api: database ready (%s)", self.database.dialect)
        if self.worker is not None:
            thread = threading.Thread(
                target=self.worker.run, args=(self._stop,), name="cprim-worker", daemon=True
            )
            self._threads.append(thread)
            thread.start()
            logger.info("api: embedded worker %s started", self.worker.id)

    def _admin_token(self) -> None:
        secret = self.settings.admin_token
        if secret is None:
            return
        info = ensure_token(
            self.database, secret.get_secret_value(), ["admin"], "CPRIM_ADMIN_TOKEN"
        )
        logger.info("api: admin token from CPRIM_ADMIN_TOKEN is token %s", info.id)

    def wake_worker(self) -> None:
        """Tell the embedded worker (if any) that a job was queued."""
        if self.worker is not None:
            self.worker.wake()

    def stop(self, timeout_s: float = 30.0) -> None:
        """Stop the threads (the worker finishes its current job) and close the pools."""
        self._stop.set()
        if self.worker is not None:
            self.worker.wake()
        for thread in self._threads:
            thread.join(timeout_s)
        self.catalog.close()
        self.database.close()


async def on_database(state: AppState, function: Callable[..., T], *args: Any, **kwargs: Any) -> T:
    """Run ``function`` where database calls belong on the hot path.

    SQLite is a local file and a WAL reader never waits: its indexed lookups (tens of
    microseconds) run inline on the event loop, cheaper than a hop to the thread pool.
    PostgreSQL is a network round trip that may stall: it runs in the thread pool.
    """
    if state.database.is_sqlite:
        return function(*args, **kwargs)
    return await run_in_threadpool(function, *args, **kwargs)


def app_state(request: Request) -> AppState:
    """The :class:`AppState` of the application serving ``request``."""
    state: AppState = request.app.state.cprim
    return state


__all__ = ["AppState", "app_state", "on_database"]
