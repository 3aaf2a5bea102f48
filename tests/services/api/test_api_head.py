"""HEAD wherever GET is, on a live server: the GET's status and headers, and no body."""

import httpx
import pytest
from api_helpers import ADMIN, unique, upload

#: Headers a HEAD must give exactly as its GET does.
SAME = ("etag", "content-length", "content-type", "cache-control", "content-location")
SAME_VERSION = ("cprim-primitive", "cprim-version", "cprim-created-at", "cprim-job")


@pytest.fixture(scope="module")
def learned(sqlite_server, mcap_files):
    """A version learned on the SQLite server, and the log it came from."""
    with httpx.Client(base_url=sqlite_server.url, headers=ADMIN, timeout=120.0) as client:
        log_id = upload(client, mcap_files["funnel-0"])
        name = unique("head")
        answer = client.post(
            "/primitives",
            params={"wait": 120},
            json={"name": name, "demonstrations": [{"log_id": log_id}]},
        )
        assert answer.status_code == 201, answer.text
        return {"name": name, "log_id": log_id, "job_id": answer.headers["cprim-job"]}


def urls(learned):
    name, log_id = learned["name"], learned["log_id"]
    return [
        "/healthz",
        "/readyz",
        "/metrics",
        "/logs",
        f"/logs/{log_id}",
        f"/logs/{log_id}/segments",
        "/primitives",
        f"/primitives/{name}",
        f"/primitives/{name}@latest",
        f"/primitives/{name}/versions/1",
        f"/primitives/{name}/versions/1/figure.png",
        f"/primitives/{name}/versions/1/executions",
        "/jobs",
        f"/jobs/{learned['job_id']}",
        "/tokens",
    ]


def test_head_gives_the_get_headers_and_no_body(sqlite_server, learned):
    with httpx.Client(base_url=sqlite_server.url, headers=ADMIN, timeout=60.0) as client:
        for url in urls(learned):
            get = client.get(url)
            head = client.head(url)
            assert get.status_code == 200, (url, get.text)
            assert head.status_code == 200, url
            assert head.content == b"", url
            if url == "/metrics":  # counts this very request: the length differs
                assert head.headers["content-type"] == get.headers["content-type"]
                continue
            assert int(head.headers["content-length"]) == len(get.content), url
            for header in (*SAME, *SAME_VERSION):
                assert head.headers.get(header) == get.headers.get(header), (url, header)
            if url not in ("/healthz", "/readyz"):
                assert head.headers["etag"], url
        version = client.head(f"/primitives/{learned['name']}@latest")
        assert version.headers["cprim-version"] == "1"
        assert version.headers["content-location"].endswith("/versions/1")


def test_head_is_conditional_and_authorised_as_get(sqlite_server, learned):
    url = f"{sqlite_server.url}/primitives/{learned['name']}@latest"
    etag = httpx.get(url, headers=ADMIN).headers["etag"]
    again = httpx.head(url, headers={**ADMIN, "If-None-Match": etag})
    assert again.status_code == 304
    assert again.headers["etag"] == etag
    assert again.content == b""
    unauthorised = httpx.head(url)
    assert unauthorised.status_code == 401
    assert unauthorised.headers["www-authenticate"] == "Bearer"
    assert unauthorised.content == b""
    missing = httpx.head(f"{sqlite_server.url}/primitives/{unique('none')}@latest", headers=ADMIN)
    assert missing.status_code == 404
    assert missing.headers["content-type"] == "application/json"
    assert missing.content == b""


def test_head_where_there_is_no_get(sqlite_server):
    answer = httpx.head(f"{sqlite_server.url}/tokens/abc", headers=ADMIN)
    assert answer.status_code == 405
    assert "DELETE" in answer.headers["allow"]


def test_head_is_counted_by_route(sqlite_server, learned):
    httpx.head(f"{sqlite_server.url}/primitives/{learned['name']}@latest", headers=ADMIN)
    metrics = httpx.get(f"{sqlite_server.url}/metrics").text
    assert 'method="HEAD",route="/primitives/{ref}",status="200"' in metrics
