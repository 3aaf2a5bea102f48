"""The cell's own error: a query (a reset) the simulated robot refuses.

It is a :class:`~services.errors.ServiceError` (the tree of every service is drawn in
``services/errors.py``). The cell raises the shared ``UnknownSceneError``,
``InvalidStartError`` (``StartOffSurfaceError``), ``SimulationError``,
``InvalidArgumentError`` and ``ConfigError`` too: the executor, which the cell must not
import, names them in its ``Backend`` protocol::

    ServiceError
    '-- RequestError              a query the robot refuses (``field``: the input at fault)
"""

from __future__ import annotations

import json

from cprim.services.errors import ServiceError


class RequestError(ServiceError):
    """A query the robot refuses; ``field`` names the input at fault (``None``: none)."""

    def __init__(self, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field

    def payload(self) -> bytes:
        """The error reply: one line of JSON."""
        body: dict[str, str] = {"error": " ".join(str(self).split())}
        if self.field is not None:
            body["field"] = self.field
        return json.dumps(body).encode()


__all__ = ["RequestError"]
