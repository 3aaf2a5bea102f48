"""Admin routes (scope ``admin``): move and remove aliases, make, list and revoke tokens.

``PUT /primitives/{name}/aliases/{alias}`` with ``{"version": n}`` points ``alias`` at version
``n`` (creating it or moving it, as MLflow's registry moves a model alias); ``latest`` is
kept by the registry and cannot be set. ``POST /tokens`` answers the new token once; only
its hash is stored.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Depends, Path, Request, Response

from cprim.schemas.api import (
    ID_PATTERN,
    NAME_PATTERN,
    AliasRequest,
    AliasView,
    TokenList,
    TokenRequest,
    TokenView,
)
from cprim.services.api.auth import Principal, require
from cprim.services.api.errors import RouteError
from cprim.services.api.responses import ETAG, NOT_MODIFIED, errors
from cprim.services.api.state import app_state
from cprim.services.api.views import json_response, token_view
from cprim.services.registry.tokens import BOOTSTRAP_LABEL, create_token, list_tokens, revoke_token
from cprim.services.registry.versions import delete_alias, set_alias

router = APIRouter(tags=["admin"])
_ADMIN = Depends(require("admin"))
_ALIAS_ERRORS = errors(404, 409, 422)
NameParam = Annotated[str, Path(pattern=NAME_PATTERN, description="The primitive's name.")]
AliasParam = Annotated[str, Path(pattern=NAME_PATTERN, description="The alias.")]


@router.put(
    "/primitives/{name}/aliases/{alias}",
    response_model=AliasView,
    responses={**_ALIAS_ERRORS, **errors(413, 507)},
    summary="Point an alias at a version (create or move it)",
)
def put_alias(
    request: Request,
    name: NameParam,
    alias: AliasParam,
    body: AliasRequest,
    _principal: Principal = _ADMIN,
) -> AliasView:
    key = set_alias(app_state(request).database, name, alias, body.version)
    return AliasView(name=name, alias=alias, version=key.number)


@router.delete(
    "/primitives/{name}/aliases/{alias}",
    status_code=204,
    response_class=Response,
    responses={204: {"description": "Removed"}, **_ALIAS_ERRORS},
    summary="Remove an alias",
)
def remove_alias(
    request: Request, name: NameParam, alias: AliasParam, _principal: Principal = _ADMIN
) -> Response:
    delete_alias(app_state(request).database, name, alias)
    return Response(status_code=204)


@router.post(
    "/tokens",
    status_code=201,
    response_model=TokenView,
    responses=errors(413, 422, 507),
    summary="Make a token (the answer is the only time it is shown)",
)
def post_token(request: Request, body: TokenRequest, _principal: Principal = _ADMIN) -> Response:
    if body.label == BOOTSTRAP_LABEL:
        raise RouteError(
            422,
            "invalid_request",
            f"label: {BOOTSTRAP_LABEL!r} is reserved for the token made from CPRIM_ADMIN_TOKEN",
            "label",
        )
    token, info = create_token(app_state(request).database, body.scopes, body.label, body.robot)
    view = token_view(info, token).model_dump_json().encode()
    return Response(
        view,
        status_code=201,
        media_type="application/json",
        headers={"Cache-Control": "no-store"},
    )


@router.get(
    "/tokens",
    response_model=TokenList,
    responses={200: {"headers": ETAG}, **NOT_MODIFIED, **errors()},
    summary="List tokens",
)
def get_tokens(request: Request, _principal: Principal = _ADMIN) -> Response:
    views = [token_view(info) for info in list_tokens(app_state(request).database)]
    return json_response(request, TokenList(tokens=views).model_dump_json().encode())


@router.delete(
    "/tokens/{token_id}",
    response_model=TokenView,
    responses=errors(404, 422),
    summary="Revoke a token (within the token cache time)",
)
def delete_token(
    request: Request,
    token_id: Annotated[str, Path(pattern=ID_PATTERN)],
    _principal: Principal = _ADMIN,
) -> TokenView:
    state = app_state(request)
    info = revoke_token(state.database, token_id)
    state.authenticator.forget()
    return token_view(info)


__all__ = ["router"]
