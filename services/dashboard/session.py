"""The dashboard's login: an API token held in an HttpOnly, SameSite=Strict cookie.

A browser cannot send ``Authorization: Bearer``, so ``/ui/login`` takes the token in a form,
checks it exactly as the API does (:class:`services.api.auth.Authenticator`: hashed, looked
up in the ``tokens`` table, a short cache), and keeps it in the cookie :data:`COOKIE`
(``HttpOnly``: no script reads it; ``SameSite=Strict``: no other site's page sends it;
``Secure`` when served over HTTPS; path ``/ui``; :data:`MAX_AGE_S`). Every page checks the
cookie's token again (a revoked token is out within the API's cache time) and the scope the
page needs: ``logs:read`` for robots and logs, ``primitives:read`` for primitives. The login
admits a token granting either; a page whose scope the token lacks is a 403 page naming it.

A page asked without a valid cookie redirects (303) to ``/ui/login?next=<page>``; a request
htmx makes gets ``HX-Redirect`` instead, so that the whole page moves to the login rather
than a fragment of it. ``POST /ui/logout`` clears the cookie. A login posted from another
origin (its ``Origin`` header names another host) is refused with 403.
"""

from __future__ import annotations

from typing import Annotated
from urllib.parse import quote, urlsplit

from fastapi import APIRouter, Form, Query, Request, Response
from fastapi.responses import RedirectResponse

from cprim.services.api.auth import Authenticator, Principal
from cprim.services.api.errors import RouteError
from cprim.services.api.state import app_state
from cprim.services.dashboard.render import PAGE_HEADERS, PageExit, PageRoute, dashboard
from cprim.services.registry.tokens import token_hash

#: The cookie that holds the token.
COOKIE = "cprim_dashboard"
#: How long a login lasts, seconds (8 h: a working day).
MAX_AGE_S = 8 * 3600
#: The scopes that open the dashboard (each page needs one of them).
SCOPES = ("primitives:read", "logs:read")
#: Paths a browser posts a form to without a bearer token (for :class:`BodyGuard`).
PUBLIC_PATHS = ("/ui/login", "/ui/logout")
_MAX_TOKEN_LENGTH = 512

router = APIRouter(route_class=PageRoute, include_in_schema=False)


def _safe_next(target: str | None) -> str:
    """``target`` if it is a dashboard page of this server, else the dashboard's home."""
    if not target:
        return "/ui/"
    parts = urlsplit(target)
    if parts.scheme or parts.netloc or not parts.path.startswith("/ui") or "\\" in target:
        return "/ui/"
    if parts.path.startswith(("/ui/login", "/ui/logout", "/ui/static")):
        return "/ui/"
    return target


def _to_login(request: Request, clear: bool) -> Response:
    here = request.url.path + (f"?{request.url.query}" if request.url.query else "")
    target = f"/ui/login?next={quote(here, safe='')}"
    response: Response
    if request.headers.get("hx-request") == "true":
        response = Response(status_code=200, headers={"HX-Redirect": target})
    else:
        response = RedirectResponse(target, status_code=303)
    if clear:
        response.delete_cookie(COOKIE, path="/ui")
    return response


def _verify(authenticator: Authenticator, token: str) -> Principal | None:
    """The token's principal, or ``None`` if it is unknown or revoked."""
    found = authenticator.cached(token_hash(token))
    if found is not None:
        return found
    try:
        return authenticator.verify(token)
    except RouteError:
        return None


def viewer(request: Request, *scopes: str) -> Principal:
    """The cookie's principal if it grants one of ``scopes``; else a :class:`PageExit`.

    No cookie, or a token no longer valid: a redirect to the login. A valid token granting
    none of ``scopes``: the 403 page naming them. Call it from a sync route (it may ask the
    database).
    """
    token = request.cookies.get(COOKIE, "")
    if not token or len(token) > _MAX_TOKEN_LENGTH:
        raise PageExit(_to_login(request, clear=bool(token)))
    principal = _verify(app_state(request).authenticator, token)
    if principal is None:
        raise PageExit(_to_login(request, clear=True))
    request.state.dashboard_viewer = principal
    request.state.token_id = principal.token_id
    if not principal.granted.intersection(scopes):
        has = ", ".join(principal.scopes) or "none"
        wanted = " or ".join(repr(scope) for scope in scopes)
        message = f"this token lacks the scope {wanted} (it has: {has})"
        raise PageExit(dashboard(request).error(request, 403, "Forbidden", message))
    return principal


def _same_origin(request: Request) -> bool:
    origin = request.headers.get("origin")
    if origin is None or origin == "null":
        return origin is None
    return urlsplit(origin).netloc == request.headers.get("host", "")


@router.get("/ui/login")
def login_form(request: Request, next: Annotated[str | None, Query()] = None) -> Response:
    return dashboard(request).page(request, "login.html", next=_safe_next(next), problem=None)


@router.post("/ui/login")
def login(
    request: Request,
    token: Annotated[str, Form()] = "",
    next: Annotated[str | None, Form()] = None,
) -> Response:
    pages = dashboard(request)
    target = _safe_next(next)
    if not _same_origin(request):
        return pages.error(request, 403, "Forbidden", "a login must come from this server's page")
    token = token.strip()
    if len(token) > _MAX_TOKEN_LENGTH:
        problem = f"token: longer than {_MAX_TOKEN_LENGTH} characters: not a cprim token"
        return pages.page(request, "login.html", 422, next=target, problem=problem)
    principal = _verify(app_state(request).authenticator, token) if token else None
    if principal is None:
        problem = "token: unknown or revoked" if token else "token: paste a token to sign in"
        return pages.page(request, "login.html", 401, next=target, problem=problem)
    if not principal.granted.intersection(SCOPES):
        has = ", ".join(principal.scopes) or "none"
        problem = f"token: it grants neither {' nor '.join(SCOPES)} (it has: {has})"
        return pages.page(request, "login.html", 403, next=target, problem=problem)
    response = RedirectResponse(target, status_code=303, headers=PAGE_HEADERS)
    response.set_cookie(
        COOKIE,
        token,
        max_age=MAX_AGE_S,
        path="/ui",
        secure=request.url.scheme == "https",
        httponly=True,
        samesite="strict",
    )
    return response


@router.post("/ui/logout")
def logout(request: Request) -> Response:
    if not _same_origin(request):
        return dashboard(request).error(request, 403, "Forbidden", "cross-origin logout refused")
    response = RedirectResponse("/ui/login", status_code=303, headers=PAGE_HEADERS)
    response.delete_cookie(COOKIE, path="/ui", httponly=True, samesite="strict")
    return response


__all__ = ["COOKIE", "MAX_AGE_S", "PUBLIC_PATHS", "SCOPES", "router", "viewer"]
