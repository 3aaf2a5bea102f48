"""The read-only web dashboard of ``cprim serve``, under ``/ui``.

Server-rendered HTML (Jinja2 templates in ``templates/``) with htmx for the parts loaded
after the page, both packaged (``static/``: htmx at a pinned version, see its README, and
a small stylesheet): nothing is fetched from elsewhere, so the dashboard works on a robot
cell's offline network. Pages fit a phone's screen (fluid layout, tables that scroll).

- :mod:`services.dashboard.session`: the login (a token in an HttpOnly, SameSite=Strict
  cookie) and the scope every page checks;
- :mod:`services.dashboard.pages_logs`: the home page, robots and their logs, segments and
  teach events;
- :mod:`services.dashboard.pages_primitives`: primitives, versions, aliases, the learning
  figures and evidence, executions;
- :mod:`services.dashboard.render`: templates, assets, error pages (HTML, never the API's
  JSON or a traceback).

The pages read the database through the registry (:mod:`services.registry`), as the API's
routes do; none of them is in the OpenAPI schema. :func:`install` adds them to the API's
application; :data:`PUBLIC_PATHS` are the paths that take a form without a bearer token.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, FastAPI, Path, Request, Response

from cprim.services.api.etag import conditional
from cprim.services.dashboard import pages_logs, pages_primitives, session
from cprim.services.dashboard.render import Dashboard, PageRoute, dashboard
from cprim.services.dashboard.session import PUBLIC_PATHS

#: Cache-Control of the packaged assets (their URLs carry their hash).
_ASSET_CACHE = "public, max-age=86400"


def _assets_router() -> APIRouter:
    router = APIRouter(route_class=PageRoute, include_in_schema=False)

    @router.get("/ui/static/{name}")
    def asset(request: Request, name: Annotated[str, Path(max_length=64)]) -> Response:
        pages = dashboard(request)
        found = pages.assets.get(name)
        if found is None:
            return pages.error(request, 404, "Not found", f"there is no asset {name!r}")
        headers = {"Cache-Control": _ASSET_CACHE, "X-Content-Type-Options": "nosniff"}
        return conditional(request, found.body, found.media_type, headers=headers)

    @router.get("/ui/{rest:path}")
    def unknown(request: Request, rest: str) -> Response:
        message = f"there is no page /ui/{rest}"
        return dashboard(request).error(request, 404, "Not found", message)

    return router


def install(app: FastAPI) -> None:
    """Serve the dashboard from ``app`` under ``/ui`` (templates and assets loaded now)."""
    app.state.dashboard = Dashboard()
    for router in (session.router, pages_logs.router, pages_primitives.router):
        app.include_router(router)
    app.include_router(_assets_router())  # last: its catch-all answers unknown pages


__all__ = ["PUBLIC_PATHS", "install"]
