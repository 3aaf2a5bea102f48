"""The dashboard's HTML: its Jinja2 templates, its packaged assets, and its error pages.

:class:`Dashboard` is built once per application (:func:`services.dashboard.install`) and
kept on ``app.state.dashboard``: a Jinja2 environment over ``templates/`` (autoescaped,
strict about undefined names) and the files of ``static/`` read into memory with their
hashes, so that pages name them as ``/ui/static/<file>?v=<hash>`` and browsers may cache
them for a day.

Every page is sent with headers that keep it private and self-contained: ``Cache-Control:
no-store``, a ``Content-Security-Policy`` that admits only this server's own scripts, styles
and images (nothing inline, nothing from elsewhere), ``X-Frame-Options: DENY``.

:class:`PageRoute` is the route class of the dashboard's routers: a page whose name is
unknown answers the HTML 404 page (never the API's JSON, never a traceback), a database
that is down the 503 page, and :class:`PageExit` (a redirect to the login, a 403 page)
ends a request with the response it carries.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Callable, Coroutine, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from importlib.resources import files
from typing import Any

from fastapi import Request, Response
from fastapi.exceptions import RequestValidationError
from fastapi.responses import HTMLResponse
from fastapi.routing import APIRoute
from jinja2 import Environment, PackageLoader, StrictUndefined, select_autoescape
from sqlalchemy.exc import OperationalError

from cprim.services.registry.errors import (
    DatabaseUnavailableError,
    LogNotFoundError,
    RegistryNotFoundError,
)

#: The packaged assets and their media types (``static/README.md`` says where they are from).
ASSETS = {"htmx.min.js": "text/javascript", "dashboard.css": "text/css"}
#: Headers of every page (module docstring).
PAGE_HEADERS = {
    "Cache-Control": "no-store",
    "Content-Security-Policy": (
        "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; "
        "connect-src 'self'; form-action 'self'; frame-ancestors 'none'; base-uri 'none'"
    ),
    "X-Content-Type-Options": "nosniff",
    "X-Frame-Options": "DENY",
    "Referrer-Policy": "same-origin",
}
#: Stamps above this many nanoseconds are read as times since the epoch (after 1971).
_EPOCH_NS = 10**15 * 31


class PageExit(Exception):  # noqa: N818 - not an error: a request ends with this response
    """Ends a dashboard request with ``response`` (a redirect to the login, a 403 page)."""

    def __init__(self, response: Response) -> None:
        super().__init__(response.status_code)
        self.response = response


@dataclass(frozen=True)
class Asset:
    """A packaged file as served: its bytes, media type and a short hash of its content."""

    body: bytes
    media_type: str
    digest: str


def when(moment: datetime | None) -> str:
    """A time as people read it: ``2026-05-01 12:03:04 UTC`` (``-`` if none)."""
    if moment is None:
        return "-"
    if moment.tzinfo is None:
        moment = moment.replace(tzinfo=UTC)
    return moment.astimezone(UTC).strftime("%Y-%m-%d %H:%M:%S UTC")


def stamp(t_ns: int | None) -> str:
    """A message stamp, ns: a UTC time if it is one since the epoch, else seconds."""
    if t_ns is None:
        return "-"
    if t_ns > _EPOCH_NS:
        moment = datetime.fromtimestamp(t_ns / 1e9, tz=UTC)
        return moment.strftime("%Y-%m-%d %H:%M:%S.") + f"{moment.microsecond // 1000:03d} UTC"
    return f"{t_ns * 1e-9:.3f} s"


def span_s(start_ns: int | None, end_ns: int | None) -> str:
    """The length of ``[start_ns, end_ns]`` in seconds (``-`` if a bound is missing)."""
    if start_ns is None or end_ns is None:
        return "-"
    return f"{(end_ns - start_ns) * 1e-9:.1f} s"


def vector(values: Sequence[float] | None, digits: int = 3) -> str:
    """``(x, y, z)`` with ``digits`` decimals."""
    if values is None:
        return "-"
    return "(" + ", ".join(f"{float(v):.{digits}f}" for v in values) + ")"


def degrees(radians: float | None) -> str:
    """An angle given in radians, in degrees with one decimal."""
    return "-" if radians is None else f"{math.degrees(radians):.1f}\N{DEGREE SIGN}"


def size(n_bytes: int | None) -> str:
    """A file size in B, kB, MB or GB (powers of 1000)."""
    if n_bytes is None:
        return "-"
    value = float(n_bytes)
    for unit in ("B", "kB", "MB"):
        if value < 1000.0:
            return f"{value:.0f} {unit}" if unit == "B" else f"{value:.1f} {unit}"
        value /= 1000.0
    return f"{value:.1f} GB"


class Dashboard:
    """The templates and assets of one application (module docstring)."""

    def __init__(self) -> None:
        self.environment = Environment(
            loader=PackageLoader("cprim.services.dashboard", "templates"),
            autoescape=select_autoescape(default=True, default_for_string=True),
            undefined=StrictUndefined,
            trim_blocks=True,
            lstrip_blocks=True,
        )
        self.environment.filters.update(
            when=when, stamp=stamp, vector=vector, degrees=degrees, size=size
        )
        self.environment.globals.update(span_s=span_s, static=self.static_url)
        folder = files("cprim.services.dashboard") / "static"
        self.assets = {}
        for name, media_type in ASSETS.items():
            body = (folder / name).read_bytes()
            self.assets[name] = Asset(body, media_type, hashlib.sha256(body).hexdigest()[:12])

    def static_url(self, name: str) -> str:
        """The URL of asset ``name``, with its hash so that a new release is fetched anew."""
        return f"/ui/static/{name}?v={self.assets[name].digest}"

    def page(
        self, request: Request, template: str, status: int = 200, **context: Any
    ) -> HTMLResponse:
        """``template`` rendered with ``context`` (and the request's viewer), as a page."""
        viewer = getattr(request.state, "dashboard_viewer", None)
        html = self.environment.get_template(template).render(
            request_path=request.url.path, viewer=viewer, **context
        )
        return HTMLResponse(html, status_code=status, headers=PAGE_HEADERS)

    def error(self, request: Request, status: int, title: str, message: str) -> HTMLResponse:
        """The error page: ``status``, a title and one sentence saying what is wrong."""
        return self.page(request, "error.html", status, title=title, message=message)


def dashboard(request: Request) -> Dashboard:
    """The :class:`Dashboard` of the application serving ``request``."""
    found: Dashboard = request.app.state.dashboard
    return found


Handler = Callable[[Request], Coroutine[Any, Any, Response]]


class PageRoute(APIRoute):
    """A route whose failures are HTML pages (module docstring)."""

    def get_route_handler(self) -> Handler:
        handler = super().get_route_handler()

        async def page_handler(request: Request) -> Response:
            try:
                return await handler(request)
            except PageExit as exc:
                return exc.response
            except (RegistryNotFoundError, LogNotFoundError) as exc:
                return dashboard(request).error(request, 404, "Not found", str(exc))
            except RequestValidationError:
                message = f"there is no page {request.url.path}"
                return dashboard(request).error(request, 404, "Not found", message)
            except (DatabaseUnavailableError, OperationalError):
                message = "the database is unavailable; try again in a moment"
                response = dashboard(request).error(request, 503, "Unavailable", message)
                response.headers["Retry-After"] = "5"
                return response

        return page_handler


__all__ = [
    "ASSETS",
    "PAGE_HEADERS",
    "Asset",
    "Dashboard",
    "PageExit",
    "PageRoute",
    "dashboard",
    "degrees",
    "size",
    "span_s",
    "stamp",
    "vector",
    "when",
]
