"""The baseline of ``bench.api``: bare FastAPI endpoints returning a JSON of a given size.

Run as ``python -m bench.api_bare BODY.json PORT``: uvicorn with exactly the options
``cprim serve`` uses (:func:`services.api.settings.uvicorn_options`, one process, h11),
serving the bytes of ``BODY.json`` at

- ``GET /bare/bytes``: an ``async`` endpoint returning the bytes as they are (the least a
  FastAPI endpoint can do: no validation, no serialisation, no dependencies);
- ``GET /bare/dict``: an ``async`` endpoint returning the parsed JSON as a ``dict`` (FastAPI
  encodes and serialises it on every request: what a typical endpoint costs).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import uvicorn
from fastapi import FastAPI, Response

from cprim.services.api.settings import ApiSettings, uvicorn_options


def bare_app(body: bytes) -> FastAPI:
    """The two baseline endpoints serving ``body``."""
    data = json.loads(body)
    app = FastAPI(title="bare")

    @app.get("/bare/bytes")
    async def as_bytes() -> Response:
        return Response(body, media_type="application/json")

    @app.get("/bare/dict")
    async def as_dict() -> dict[str, Any]:
        return data  # type: ignore[no-any-return]

    return app


def main(argv: list[str]) -> None:
    body_path, port = Path(argv[0]), int(argv[1])
    settings = ApiSettings(
        data_dir=body_path.parent, port=port, access_log=False, log_level="warning"
    )
    uvicorn.run(bare_app(body_path.read_bytes()), **uvicorn_options(settings))


if __name__ == "__main__":
    main(sys.argv[1:])
