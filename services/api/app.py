"""The FastAPI application: routes, error handlers, metrics, health, and its life cycle.

:func:`create_app` builds the app for :class:`~services.api.settings.ApiSettings`. On start
it begins the bootstrap (migrations, admin token, embedded worker; see
:mod:`services.api.state`) without waiting for the database; on shutdown the worker finishes
its job and the pools close.

Unauthenticated endpoints: ``/healthz`` (the process answers), ``/readyz`` (the database
answers, is migrated and no start-up step failed: 200 with each step's state, else 503 with
``Retry-After`` naming the step), ``/metrics`` (Prometheus text), ``/openapi.json`` and
``/docs``. Everything else takes a bearer token (:mod:`services.api.auth`), checked before
any body is read (:mod:`services.api.guard`).
"""

from __future__ import annotations

from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from importlib.metadata import PackageNotFoundError, version
from typing import Any

from fastapi import FastAPI, Request, Response
from fastapi.openapi.utils import get_openapi
from fastapi.responses import JSONResponse
from starlette.concurrency import run_in_threadpool

from cprim.services.api import routes_admin, routes_logs, routes_primitives, routes_runs
from cprim.services.api.auth import add_security_scheme
from cprim.services.api.errors import error_response, install_error_handlers
from cprim.services.api.guard import BodyGuard
from cprim.services.api.metrics import CONTENT_TYPE, MetricsMiddleware
from cprim.services.api.settings import ApiSettings
from cprim.services.api.state import AppState, app_state

_DESCRIPTION = """\
Compliant motion primitives learned from kinesthetic demonstrations, served to robots.

Upload logs (`POST /logs`), learn a primitive from them (`POST /primitives`), and pull its
versions (`GET /primitives/{name}@latest`, with `If-None-Match`). Every error is
`{"error": {"code", "message", "field"?}}`. Authenticate with `Authorization: Bearer <token>`
(`cprim token create --scope ...`).
"""


#: Paths that take no token.
PUBLIC_PATHS = ("/healthz", "/readyz", "/metrics")


def _package_version() -> str:
    try:
        return version("compliant-primitives")
    except PackageNotFoundError:
        return "unknown"


def _add_health_routes(app: FastAPI) -> None:
    @app.get("/healthz", tags=["health"], summary="The process is alive")
    def healthz() -> dict[str, str]:
        return {"status": "ok"}

    @app.get(
        "/readyz",
        tags=["health"],
        summary="The database is reachable and migrated",
        responses={503: {"description": "Not ready"}},
    )
    async def readyz(request: Request) -> Response:
        state = app_state(request)
        reachable = await run_in_threadpool(state.database.ping)
        state.metrics.database_up.set(1.0 if reachable else 0.0)
        steps = dict(state.steps)
        failed = any(status.startswith("failed") for status in steps.values())
        if reachable and state.ready.is_set() and not failed:
            body = {"status": "ready", "database": state.database.dialect, "steps": steps}
            return JSONResponse(body)
        reason = state.not_ready_reason() if reachable else "the database is down"
        return error_response(
            503,
            "not_ready",
            reason,
            field=next((n for n, v in steps.items() if v.startswith("failed")), None),
            headers={"Retry-After": str(state.settings.retry_after_s)},
        )

    @app.get(
        "/metrics",
        tags=["health"],
        summary="Prometheus metrics",
        response_class=Response,
        responses={200: {"content": {"text/plain": {}}}},
    )
    def metrics(request: Request) -> Response:
        return Response(app_state(request).metrics.render(), media_type=CONTENT_TYPE)


def create_app(settings: ApiSettings) -> FastAPI:
    """The API application for ``settings`` (module docstring)."""
    state = AppState.create(settings)

    @asynccontextmanager
    async def lifespan(_app: FastAPI) -> AsyncIterator[None]:
        state.start()
        try:
            yield
        finally:
            await run_in_threadpool(state.stop)

    app = FastAPI(
        title="compliant-primitives",
        version=_package_version(),
        description=_DESCRIPTION,
        lifespan=lifespan,
    )
    app.state.cprim = state
    install_error_handlers(app, state.database, settings.retry_after_s)
    for module in (routes_primitives, routes_admin, routes_runs, routes_logs):
        app.include_router(module.router)
    _add_health_routes(app)
    app.add_middleware(
        BodyGuard,
        authenticator=state.authenticator,
        public_paths=(*PUBLIC_PATHS, "/openapi.json", "/docs"),
        max_body_bytes=settings.max_body_bytes,
        max_upload_bytes=settings.max_upload_bytes,
        retry_after_s=settings.retry_after_s,
    )
    app.add_middleware(MetricsMiddleware, metrics=state.metrics)

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            schema = get_openapi(
                title=app.title,
                version=app.version,
                description=app.description,
                routes=app.routes,
            )
            add_security_scheme(schema, PUBLIC_PATHS)
            app.openapi_schema = schema
        return app.openapi_schema

    app.openapi = openapi  # type: ignore[method-assign]
    return app


__all__ = ["create_app"]
