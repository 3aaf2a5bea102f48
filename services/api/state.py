"""What the running API holds: settings, database, catalog, caches, metrics, the worker thread.

Start-up (:meth:`AppState.start`) never fails on a database that is down: a background
thread runs the start-up steps, ``migrate`` (``alembic upgrade head``), ``admin_token``
(``CPRIM_ADMIN_TOKEN``, :func:`~services.registry.tokens.bootstrap_token`) and ``worker``
(the embedded worker), retrying every second while the database is unreachable. Each step's
state is in :attr:`AppState.steps` (``pending``, ``ok``, ``failed: <reason>``); ``/readyz``
answers 200 once ``migrate`` is ``ok``, else 503 naming the step that failed (or the one it
waits for), and lists every step. A step that fails for another reason than an unreachable
database is logged in one line (no token, no hash) and not retried: the thread never dies
silently. A revoked ``CPRIM_ADMIN_TOKEN`` stays revoked: the step says ``revoked`` and the
server runs without it. ``/healthz`` (the process is alive) is 200 throughout.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, TypeVar

from fastapi import Request
from starlette.concurrency import run_in_threadpool

from cprim.pipeline.logs.mcap_stream import DecodeLimits
from cprim.services.api.auth import Authenticator
from cprim.services.api.etag import BodyCache
from cprim.services.api.metrics import Metrics
from cprim.services.api.settings import ApiSettings
from cprim.services.errors import ConfigError
from cprim.services.registry.catalog import Catalog
from cprim.services.registry.connect import resolve_url
from cprim.services.registry.database import Database, describe
from cprim.services.registry.errors import DatabaseUnavailableError
from cprim.services.registry.hot import HotLookups
from cprim.services.registry.migrate import upgrade
from cprim.services.registry.tokens import bootstrap_token
from cprim.services.worker.run import Worker, WorkerOptions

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
    decode_limits: DecodeLimits
    worker: Worker | None = None
    ready: threading.Event = field(default_factory=threading.Event)
    steps: dict[str, str] = field(default_factory=dict)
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
            decode_limits=settings.decode_limits(),
        )
        unset = "not configured (CPRIM_ADMIN_TOKEN unset)"
        state.steps.update(
            migrate="pending", admin_token="pending" if settings.admin_token else unset
        )
        if settings.worker:
            state.steps["worker"] = "pending"
            options = WorkerOptions(
                lease_s=settings.lease_s,
                poll_s=settings.poll_s,
                figures=settings.figures,
                decode=state.decode_limits,
                memory_bytes=settings.learn_memory_bytes,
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

    def _step(self, name: str, action: Callable[[], str]) -> bool:
        """Run start-up step ``name`` until it is done; ``False`` if it failed or stopped."""
        while not self._stop.is_set():
            try:
                self.steps[name] = action()
                return True
            except DatabaseUnavailableError as exc:
                self.steps[name] = f"waiting: {exc}"
                logger.warning("api: start-up step %s: %s; retrying in %.0f s", name, exc, _RETRY_S)
                self._stop.wait(_RETRY_S)
            except Exception as exc:  # noqa: BLE001 - reported by name, never a dead thread
                # The driver's message only: never SQL parameters (a token's hash).
                reason = describe(exc)[:200]
                if not isinstance(exc, ConfigError):
                    reason = f"{type(exc).__name__}: {reason}"
                self.steps[name] = f"failed: {reason}"
                logger.error("api: start-up step %s failed: %s", name, reason)
                return False
        return False

    def _bootstrap(self) -> None:
        if not self._step("migrate", self._migrate):
            return
        self.ready.set()
        logger.info("api: database ready (%s)", self.database.dialect)
        if self.settings.admin_token is not None:
            self._step("admin_token", self._admin_token)
        if self.worker is not None:
            thread = threading.Thread(
                target=self.worker.run, args=(self._stop,), name="cprim-worker", daemon=True
            )
            self._threads.append(thread)
            thread.start()
            self.steps["worker"] = f"ok (worker {self.worker.id})"
            logger.info("api: embedded worker %s started", self.worker.id)

    def _migrate(self) -> str:
        upgrade(self.database)
        return "ok"

    def _admin_token(self) -> str:
        secret = self.settings.admin_token
        assert secret is not None
        done = bootstrap_token(self.database, secret.get_secret_value())
        if done.outcome == "revoked":
            logger.warning(
                "api: CPRIM_ADMIN_TOKEN is token %s, which is revoked: it stays revoked; "
                "set a new value to make a new admin token",
                done.token.id,
            )
            return f"revoked (token {done.token.id}): not re-enabled; set a new value"
        if done.replaced:
            logger.info(
                "api: CPRIM_ADMIN_TOKEN changed: token %s replaces %s (revoked)",
                done.token.id,
                ", ".join(done.replaced),
            )
        logger.info("api: admin token from CPRIM_ADMIN_TOKEN is token %s", done.token.id)
        return f"ok ({done.outcome}: token {done.token.id})"

    def not_ready_reason(self) -> str:
        """Why the API is not ready: the failed start-up step, or the one it waits for."""
        for name, status in self.steps.items():
            if status.startswith("failed"):
                return f"start-up step {name!r} {status}"
        status = self.steps.get("migrate", "pending")
        return f"start-up step 'migrate' is {status}"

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
