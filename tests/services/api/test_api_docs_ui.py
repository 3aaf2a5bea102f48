"""``/docs`` and ``/redoc`` load nothing from another host: packaged, pinned assets only.

The pages' every ``src``/``href`` and the schema URL are paths on the server itself; each
asset is served with the bytes whose sha256 the assets' README records, and the package
data of ``pyproject.toml`` ships every one of them.
"""

import fnmatch
import hashlib
import re
import tomllib
from html.parser import HTMLParser

import httpx
import pytest
from helpers import ROOT

from cprim.services.api.docs_ui import ASSETS_DIR, REDOC, SWAGGER_UI

#: The assets' README: a table row per file, `folder/file` and its sha256.
_ROW = re.compile(r"^\| `([^`]+/[^`]+)` \| `[^`]+` \| `([0-9a-f]{64})` \|$", re.MULTILINE)


class _Links(HTMLParser):
    """Every URL a page makes the browser load: src and href attributes."""

    def __init__(self) -> None:
        super().__init__()
        self.urls: list[str] = []
        self.scripts: list[str] = []
        self._in_script = False

    def handle_starttag(self, tag, attrs):
        self.urls += [value for name, value in attrs if name in ("src", "href", "spec-url")]
        self._in_script = tag == "script"

    def handle_endtag(self, tag):
        self._in_script = False

    def handle_data(self, data):
        if self._in_script:
            self.scripts.append(data)


def recorded_hashes() -> dict[str, str]:
    return dict(_ROW.findall((ASSETS_DIR / "README.md").read_text(encoding="utf-8")))


def page(server, path):
    answer = httpx.get(server.url + path, timeout=30.0)  # no token: the docs are public
    assert answer.status_code == 200
    assert answer.headers["content-type"].startswith("text/html")
    links = _Links()
    links.feed(answer.text)
    return answer.text, links


@pytest.mark.parametrize("path", ["/docs", "/redoc"])
def test_pages_reference_only_local_assets(sqlite_server, path):
    text, links = page(sqlite_server, path)
    assert links.urls, path
    for url in links.urls:
        assert url.startswith("/"), (path, url)
        assert not url.startswith("//"), (path, url)
    assert not re.search(r"https?://|//cdn|fonts\.googleapis", text), path
    for url in links.urls:
        answer = httpx.get(sqlite_server.url + url, timeout=30.0)
        assert answer.status_code == 200, url
        assert len(answer.content) > 0, url


def test_swagger_ui_loads_the_schema_here_without_the_validator(sqlite_server):
    _, links = page(sqlite_server, "/docs")
    script = "".join(links.scripts)
    assert "url: '/openapi.json'" in script
    assert '"validatorUrl": null' in script
    assert f"/docs/assets/{SWAGGER_UI}/swagger-ui-bundle.js" in links.urls
    _, redoc = page(sqlite_server, "/redoc")
    assert f"/docs/assets/{REDOC}/redoc.standalone.js" in redoc.urls
    assert "/openapi.json" in redoc.urls


def test_served_assets_are_the_recorded_releases(sqlite_server):
    hashes = recorded_hashes()
    files = {p.relative_to(ASSETS_DIR).as_posix() for p in ASSETS_DIR.glob("*/*") if p.is_file()}
    assert set(hashes) == files  # every file recorded, nothing unrecorded shipped
    for name, digest in hashes.items():
        assert hashlib.sha256((ASSETS_DIR / name).read_bytes()).hexdigest() == digest, name
        answer = httpx.get(f"{sqlite_server.url}/docs/assets/{name}", timeout=30.0)
        assert answer.status_code == 200, name
        assert hashlib.sha256(answer.content).hexdigest() == digest, name
        head = httpx.head(f"{sqlite_server.url}/docs/assets/{name}", timeout=30.0)
        assert head.status_code == 200, name
        assert head.content == b"", name
        assert int(head.headers["content-length"]) == len(answer.content), name


def test_the_assets_are_package_data():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    patterns = config["tool"]["setuptools"]["package-data"]["cprim.services"]
    package = ROOT / "services"
    for path in ASSETS_DIR.glob("*/*"):
        relative = path.relative_to(package).as_posix()
        assert any(fnmatch.fnmatch(relative, pattern) for pattern in patterns), relative
