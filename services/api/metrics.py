"""Prometheus metrics of the API, and the ASGI middleware that measures every request.

``GET /metrics`` serves, in the Prometheus text format:

- ``cprim_http_requests_total{method, route, status}`` and
  ``cprim_http_request_duration_seconds{method, route}`` (route templates, e.g.
  ``/primitives/{ref}``, never raw paths: a path no route matches is ``unmatched``, a
  method outside :data:`METHODS` is ``other``, so the label set stays bounded whatever
  clients send);
- ``cprim_jobs_finished_total{state}`` and ``cprim_job_duration_seconds`` from the embedded
  worker;
- ``cprim_version_cache_entries``, ``cprim_version_cache_hits_total`` and ``..._misses_total``;
- ``cprim_database_up`` (1 when the last readiness probe reached the database).

Each application gets its own :class:`prometheus_client.CollectorRegistry`, so several apps in
one process (tests) do not collide.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from prometheus_client import CollectorRegistry, Counter, Gauge, Histogram, generate_latest
from prometheus_client.core import CounterMetricFamily, GaugeMetricFamily
from prometheus_client.registry import Collector

from cprim.services.api.etag import BodyCache

#: Content type of the Prometheus text exposition format.
CONTENT_TYPE = "text/plain; version=0.0.4; charset=utf-8"
_LATENCY_BUCKETS_S = (0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 10)
_JOB_BUCKETS_S = (0.1, 0.25, 0.5, 1, 2, 5, 10, 30, 60, 120, 300)
#: HTTP methods counted by name; any other is counted as ``other``.
METHODS = frozenset({"GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS"})

Scope = dict[str, Any]
Receive = Callable[[], Any]
Send = Callable[[dict[str, Any]], Any]
App = Callable[[Scope, Receive, Send], Any]


class _CacheCollector(Collector):
    def __init__(self, cache: BodyCache) -> None:
        self._cache = cache

    def collect(self) -> Any:
        yield GaugeMetricFamily(
            "cprim_version_cache_entries", "Version bodies held in memory", value=len(self._cache)
        )
        yield CounterMetricFamily(
            "cprim_version_cache_hits", "Version bodies served from memory", value=self._cache.hits
        )
        yield CounterMetricFamily(
            "cprim_version_cache_misses",
            "Version bodies loaded from the database",
            value=self._cache.misses,
        )


class Metrics:
    """The API's metrics (module docstring)."""

    def __init__(self, cache: BodyCache) -> None:
        self.registry = CollectorRegistry()
        self.requests = Counter(
            "cprim_http_requests",
            "HTTP requests answered",
            ["method", "route", "status"],
            registry=self.registry,
        )
        self.latency = Histogram(
            "cprim_http_request_duration_seconds",
            "Time to answer an HTTP request",
            ["method", "route"],
            buckets=_LATENCY_BUCKETS_S,
            registry=self.registry,
        )
        self.jobs = Counter(
            "cprim_jobs_finished",
            "Learning jobs finished by the embedded worker",
            ["state"],
            registry=self.registry,
        )
        self.job_duration = Histogram(
            "cprim_job_duration_seconds",
            "Claim to version (or failure) of a job",
            buckets=_JOB_BUCKETS_S,
            registry=self.registry,
        )
        self.database_up = Gauge(
            "cprim_database_up",
            "1 if the last readiness probe reached the database",
            registry=self.registry,
        )
        self.registry.register(_CacheCollector(cache))

    def job_finished(self, state: str, duration_s: float) -> None:
        """Count a job the embedded worker finished."""
        self.jobs.labels(state=state).inc()
        self.job_duration.observe(duration_s)

    def render(self) -> bytes:
        """The text exposition of every metric."""
        return generate_latest(self.registry)


class MetricsMiddleware:
    """Pure ASGI middleware: counts and times every HTTP request by route template."""

    def __init__(self, app: App, metrics: Metrics) -> None:
        self.app = app
        self.metrics = metrics
        self._children: dict[tuple[str, str, int], tuple[Any, Any]] = {}

    def _observe(self, method: str, route: str, status: int, seconds: float) -> None:
        key = (method, route, status)
        children = self._children.get(key)
        if children is None:  # the label set is bounded: methods x route templates x statuses
            children = (
                self.metrics.requests.labels(method=method, route=route, status=str(status)),
                self.metrics.latency.labels(method=method, route=route),
            )
            self._children[key] = children
        children[0].inc()
        children[1].observe(seconds)

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        started_s = time.perf_counter()
        status = 500

        async def send_status(message: dict[str, Any]) -> None:
            nonlocal status
            if message["type"] == "http.response.start":
                status = int(message["status"])
            await send(message)

        try:
            await self.app(scope, receive, send_status)
        finally:
            route = scope.get("route")
            template = getattr(route, "path", None) or "unmatched"
            method = str(scope.get("method", ""))
            self._observe(
                method if method in METHODS else "other",
                template,
                status,
                time.perf_counter() - started_s,
            )


__all__ = ["CONTENT_TYPE", "METHODS", "Metrics", "MetricsMiddleware"]
