"""``client.tokens``: make, list and revoke API tokens (scope ``admin``)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any
from urllib.parse import quote

from cprim.schemas.api import TokenList, TokenView
from cprim.services.client.transport import Transport


class Tokens:
    """The ``/tokens`` routes.

    Scopes: ``primitives:read`` (robots: pull versions, report runs), ``primitives:write``
    (learn, read jobs; implies ``primitives:read`` and ``logs:read``), ``logs:read``,
    ``logs:write`` (upload; implies ``logs:read``), ``admin`` (aliases, tokens; all).
    """

    def __init__(self, transport: Transport) -> None:
        self._transport = transport

    def create(
        self, scopes: Sequence[str], *, label: str = "", robot: str | None = None
    ) -> TokenView:
        """``POST /tokens``: a new token; its ``token`` is in this answer only.

        Parameters
        ----------
        scopes
            1 to 5 scopes (class docstring).
        label
            Who or what it is for.
        robot
            Bind it to this robot: it reports executions for it only.
        """
        body: dict[str, Any] = {"scopes": list(scopes), "label": label}
        if robot is not None:
            body["robot"] = robot
        return self._transport.send("POST", "/tokens", TokenView, json=body)

    def list(self) -> TokenList:
        """``GET /tokens``: every token's record (never the tokens themselves)."""
        return self._transport.get("/tokens", TokenList)

    def revoke(self, token_id: str) -> TokenView:
        """``DELETE /tokens/{id}``: revoke a token; its record, with ``revoked_at``."""
        path = f"/tokens/{quote(token_id, safe='')}"
        return self._transport.send("DELETE", path, TokenView)


__all__ = ["Tokens"]
