"""``/docs`` (Swagger UI) and ``/redoc`` (ReDoc) from packaged assets: no CDN, no network.

The browser loads the JavaScript, the style sheet and the icon from ``/docs/assets/``,
which serves ``services/api/static/docs/`` (one folder per pinned npm release; versions
and hashes in its README). Swagger UI's validator badge is off (it would send the schema
to validator.swagger.io), and ReDoc is told not to load Google's fonts. Like
``/openapi.json``, these pages take no token; the calls made from Swagger UI's "Try it out"
carry the token given to its "Authorize" button.
"""

from __future__ import annotations

from pathlib import Path

from fastapi import FastAPI, Request
from fastapi.openapi.docs import get_redoc_html, get_swagger_ui_html
from fastapi.responses import HTMLResponse
from fastapi.staticfiles import StaticFiles

#: Where the vendored assets are, and the URL they are served under.
ASSETS_DIR = Path(__file__).resolve().parent / "static" / "docs"
ASSETS_URL = "/docs/assets"
#: The pinned releases: folder names under :data:`ASSETS_DIR`.
SWAGGER_UI = "swagger-ui-dist-5.36.0"
REDOC = "redoc-2.5.4"
DOCS_URL = "/docs"
REDOC_URL = "/redoc"


def install_docs(app: FastAPI, openapi_url: str = "/openapi.json") -> None:
    """Serve ``/docs``, ``/redoc`` and their assets on ``app`` (built with ``docs_url=None``)."""
    if not (ASSETS_DIR / SWAGGER_UI).is_dir() or not (ASSETS_DIR / REDOC).is_dir():
        raise RuntimeError(f"the API docs' assets are missing from {ASSETS_DIR}")
    swagger = f"{ASSETS_URL}/{SWAGGER_UI}"
    favicon = f"{swagger}/favicon-32x32.png"
    app.mount(ASSETS_URL, StaticFiles(directory=ASSETS_DIR), name="docs-assets")

    def swagger_ui(_request: Request) -> HTMLResponse:
        return get_swagger_ui_html(
            openapi_url=openapi_url,
            title=f"{app.title} - Swagger UI",
            swagger_js_url=f"{swagger}/swagger-ui-bundle.js",
            swagger_css_url=f"{swagger}/swagger-ui.css",
            swagger_favicon_url=favicon,
            swagger_ui_parameters={"validatorUrl": None, "persistAuthorization": False},
        )

    def redoc(_request: Request) -> HTMLResponse:
        return get_redoc_html(
            openapi_url=openapi_url,
            title=f"{app.title} - ReDoc",
            redoc_js_url=f"{ASSETS_URL}/{REDOC}/redoc.standalone.js",
            redoc_favicon_url=favicon,
            with_google_fonts=False,
        )

    app.add_route(DOCS_URL, swagger_ui, include_in_schema=False)
    app.add_route(REDOC_URL, redoc, include_in_schema=False)


__all__ = [
    "ASSETS_DIR",
    "ASSETS_URL",
    "DOCS_URL",
    "REDOC",
    "REDOC_URL",
    "SWAGGER_UI",
    "install_docs",
]
