"""The API's OpenAPI document, complete enough for a client generator.

:func:`build_openapi` is FastAPI's document of the routes (each with a response model, the
error body on every error status, :mod:`services.api.responses`) and then:

- the bearer security scheme on every route that takes a token
  (:func:`~services.api.auth.add_security_scheme`);
- the primitive records' examples (a real record, :data:`schemas.api_examples.RECORD`, and
  :data:`~schemas.api_examples.RECORD_V2`): the records are the pipeline's models and carry
  no example of their own;
- on every request and response body whose schema is a model with ``examples``, those
  examples on the media type (one as its ``example``, several as its named ``examples``),
  where Swagger UI and ReDoc show them;
- a ``head`` operation beside every ``get`` (:mod:`services.api.head`).

Operation ids are the routes' function names (``list_logs``, ``get_version``), which a
generated client uses as its function names.
"""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI
from fastapi.openapi.utils import get_openapi
from fastapi.routing import APIRoute

from cprim.schemas.api_examples import RECORD, RECORD_V2
from cprim.services.api.auth import add_security_scheme
from cprim.services.api.head import add_head_operations

_REF = "#/components/schemas/"


def operation_id(route: APIRoute) -> str:
    """The operation id of ``route``: its function's name (unique in this API)."""
    return route.name


def build_openapi(app: FastAPI, public_paths: tuple[str, ...]) -> dict[str, Any]:
    """The OpenAPI document of ``app`` (module docstring)."""
    schema = get_openapi(
        title=app.title,
        version=app.version,
        description=app.description,
        routes=app.routes,
    )
    add_security_scheme(schema, public_paths)
    components = schema.get("components", {}).get("schemas", {})
    if "PrimitiveRecord" in components:
        components["PrimitiveRecord"]["examples"] = [RECORD]
    if "PrimitiveRecordV2" in components:
        components["PrimitiveRecordV2"]["examples"] = [RECORD_V2]
    add_media_examples(schema)
    add_head_operations(schema)
    return schema


def _bodies(schema: dict[str, Any]) -> list[dict[str, Any]]:
    """Every media type object of every request and response of ``schema``."""
    found: list[dict[str, Any]] = []
    for operations in schema.get("paths", {}).values():
        for operation in operations.values():
            holders = [operation.get("requestBody", {}), *operation.get("responses", {}).values()]
            found.extend(
                media
                for holder in holders
                for media in holder.get("content", {}).values()
                if isinstance(media, dict)
            )
    return found


def add_media_examples(schema: dict[str, Any]) -> None:
    """Copy each referenced model's schema ``examples`` onto the media types that use it."""
    components = schema.get("components", {}).get("schemas", {})
    for media in _bodies(schema):
        ref = str(media.get("schema", {}).get("$ref", ""))
        model = components.get(ref.removeprefix(_REF), {}) if ref.startswith(_REF) else {}
        bodies = model.get("examples") or []
        if not bodies or "example" in media or "examples" in media:
            continue
        if len(bodies) == 1:
            media["example"] = bodies[0]
        else:
            media["examples"] = {f"example {i + 1}": {"value": b} for i, b in enumerate(bodies)}


__all__ = ["add_media_examples", "build_openapi", "operation_id"]
