"""The dashboard over HTTP against a live ``cprim serve``: the login and its cookie, scopes,
the pages' content after a real learn, HTML 404 pages, packaged and pinned assets."""

import hashlib
import html
import math
import re
from pathlib import Path
from urllib.parse import quote

import httpx
import pytest
from dashboard_helpers import ADMIN_TOKEN, make_token, sign_in
from helpers import ROOT, wait_until

DASHBOARD = ROOT / "services" / "dashboard"


def _pages(learned, taught) -> list[str]:
    return [
        "/ui/",
        "/ui/primitives",
        f"/ui/primitives/{learned.name}",
        f"/ui/primitives/{learned.name}/versions/1",
        f"/ui/primitives/{learned.name}/versions/1/figure.png",
        f"/ui/robots/{taught.robot}",
        f"/ui/logs/{taught.log_ids[0]}",
        f"/ui/logs/{taught.log_ids[0]}/segments",
    ]


def _text(answer: httpx.Response) -> str:
    """The visible text of a page, tags out and blanks collapsed."""
    return " ".join(html.unescape(re.sub(r"<[^>]+>", " ", answer.text)).split())


def test_pages_without_a_login_redirect_to_it(dash_server, learned, taught):
    with httpx.Client(base_url=dash_server.url, timeout=60.0) as anonymous:
        for page in _pages(learned, taught):
            answer = anonymous.get(page)
            assert answer.status_code == 303, page
            assert answer.headers["location"] == f"/ui/login?next={quote(page, safe='')}"
            # A bearer token is the API's: the dashboard takes its cookie only.
            bearer = anonymous.get(page, headers={"Authorization": f"Bearer {ADMIN_TOKEN}"})
            assert bearer.status_code == 303, page
        fragment = anonymous.get(_pages(learned, taught)[-1], headers={"HX-Request": "true"})
        assert fragment.status_code == 200
        assert fragment.headers["hx-redirect"].startswith("/ui/login?next=")
        assert fragment.content == b""
        login = anonymous.get("/ui/login", params={"next": "/ui/primitives"})
        assert login.status_code == 200
        assert 'name="token"' in login.text
        assert 'value="/ui/primitives"' in login.text


def test_login_sets_a_strict_http_only_cookie_and_logout_clears_it(dash_server):
    with httpx.Client(base_url=dash_server.url, timeout=60.0) as browser:
        wrong = browser.post("/ui/login", data={"token": "cprim_not-a-token", "next": "/ui/"})
        assert wrong.status_code == 401
        assert "token: unknown or revoked" in wrong.text
        assert "set-cookie" not in wrong.headers
        empty = browser.post("/ui/login", data={"token": ""})
        assert empty.status_code == 401
        assert "paste a token" in empty.text
        too_long = browser.post("/ui/login", data={"token": "x" * 600})
        assert too_long.status_code == 422
        assert "longer than 512" in too_long.text
        forged = browser.post(
            "/ui/login", data={"token": ADMIN_TOKEN}, headers={"Origin": "http://evil.example"}
        )
        assert forged.status_code == 403
        assert "set-cookie" not in forged.headers
        # Only a page of this dashboard may follow a login: no open redirect.
        for target, expected in (
            ("https://evil.example/", "/ui/"),
            ("//evil.example/ui/", "/ui/"),
            ("/primitives", "/ui/"),
            ("/ui/primitives", "/ui/primitives"),
        ):
            answer = browser.post("/ui/login", data={"token": ADMIN_TOKEN, "next": target})
            assert answer.status_code == 303
            assert answer.headers["location"] == expected, target
        cookie = answer.headers["set-cookie"]
        assert cookie.startswith("cprim_dashboard=")
        attributes = {part.strip().lower() for part in cookie.split(";")[1:]}
        assert {"httponly", "samesite=strict", "path=/ui"} <= attributes
        assert browser.get("/ui/").status_code == 200

        out = browser.post("/ui/logout")
        assert out.status_code == 303
        assert out.headers["location"] == "/ui/login"
        assert "max-age=0" in out.headers["set-cookie"].lower()
        assert browser.get("/ui/").status_code == 303


def test_a_revoked_token_is_signed_out(dash_server, api):
    token_id, token = make_token(api, "primitives:read")
    with sign_in(dash_server, token) as browser:
        assert browser.get("/ui/primitives").status_code == 200
        assert api.delete(f"/tokens/{token_id}").status_code == 200
        wait_until(
            lambda: browser.get("/ui/primitives").status_code == 303,
            what="the revoked token's pages to redirect to the login",
        )
        assert "cprim_dashboard" not in browser.cookies  # cleared with the redirect


def test_each_page_takes_its_scope(dash_server, api, learned, taught):
    _, logs_only = make_token(api, "logs:write")  # grants logs:read, not primitives:read
    with sign_in(dash_server, logs_only) as browser:
        assert browser.get(f"/ui/robots/{taught.robot}").status_code == 200
        assert browser.get(f"/ui/logs/{taught.log_ids[0]}").status_code == 200
        refused = browser.get(f"/ui/primitives/{learned.name}/versions/1")
        assert refused.status_code == 403
        assert "lacks the scope 'primitives:read' (it has: logs:write)" in _text(refused)
        figure = browser.get(f"/ui/primitives/{learned.name}/versions/1/figure.png")
        assert figure.status_code == 403
        home = browser.get("/ui/")
        assert home.status_code == 200
        assert taught.robot in home.text
        assert learned.name not in home.text
    _, primitives_only = make_token(api, "primitives:read")
    with sign_in(dash_server, primitives_only) as browser:
        refused = browser.get(f"/ui/logs/{taught.log_ids[0]}")
        assert refused.status_code == 403
        assert "lacks the scope 'logs:read' (it has: primitives:read)" in _text(refused)
        home = browser.get("/ui/")
        assert learned.name in home.text
        assert taught.robot not in home.text


def test_the_pages_show_what_was_learned(admin_ui, api, learned, taught):
    record, name = learned.record, learned.name
    listing = admin_ui.get("/ui/primitives")
    assert listing.status_code == 200
    assert f'href="/ui/primitives/{name}"' in listing.text

    primitive = _text(admin_ui.get(f"/ui/primitives/{name}"))
    assert f"{name}@latest → v1" in primitive
    # v1: learned, alias latest, 2 compliant axes, 2 sources, 1 run, 1 succeeded (100 %).
    assert re.search(r"v1 \S+ \S+ UTC latest 2 2 1 1 \(100 %\)", primitive), primitive

    page = admin_ui.get(f"/ui/primitives/{name}/versions/1")
    assert page.status_code == 200
    assert page.headers["cache-control"] == "no-store"
    assert "script-src 'self'" in page.headers["content-security-policy"]
    text = _text(page)
    direction = "(" + ", ".join(f"{v:.3f}" for v in record["direction"]) + ")"
    assert f"Direction {direction} in {record['frame_id']}" in text
    assert record["direction"][2] < -0.99  # the funnel's axis: down
    axes = " ".join("(" + ", ".join(f"{v:.3f}" for v in a) + ")" for a in record["compliant_axes"])
    assert f"Compliant axes 2 {axes}" in text
    margin = f"{math.degrees(record['evidence']['margin_rad']):.1f}°"
    assert f"Margin {margin}" in text
    warnings = record["evidence"]["warnings"]
    for warning in warnings:
        assert f"{warning['code']}: {warning['message']}" in text
    if not warnings:
        assert "Warnings None." in text
    for log_id in taught.log_ids:  # provenance: each demonstration links its log
        assert f'href="/ui/logs/{log_id}"' in page.text
    report = learned.report
    assert "Last report: succeeded" in text
    assert f"Robot {report['robot']} Stop reason {report['stop_reason']}" in text
    assert "Peak force 12.5 N Duration 3.25 s" in text
    assert "1 run reported, 1 succeeded." in text

    # The figure is the one the worker stored (the API's bytes), not drawn again.
    src = re.search(r'<img id="figure" src="([^"]+)"', page.text).group(1)
    figure = admin_ui.get(src)
    assert figure.status_code == 200
    assert figure.headers["content-type"] == "image/png"
    assert figure.content == api.get(f"/primitives/{name}/versions/1/figure.png").content
    again = admin_ui.get(src, headers={"If-None-Match": figure.headers["etag"]})
    assert again.status_code == 304


def test_robots_logs_teach_events_and_segments(admin_ui, api, learned, taught):
    home = admin_ui.get("/ui/")
    assert f'href="/ui/robots/{taught.robot}"' in home.text
    robot = _text(admin_ui.get(f"/ui/robots/{taught.robot}"))
    assert "2 logs." in robot
    # Each session: start, stop, a discarded try (start, discard); one segment stored.
    assert robot.count("discard 1, start 2, stop 1 1") == 2, robot

    log_id = taught.log_ids[0]
    log = admin_ui.get(f"/ui/logs/{log_id}")
    events = re.findall(r'<span class="tag (\w+)">', log.text.split('id="events"')[1])
    assert events == ["start", "stop", "start", "discard"]
    assert "2026-01-01 00:00:00.000 UTC" in log.text  # the session's first stamp
    assert f'hx-get="/ui/logs/{log_id}/segments"' in log.text
    segments = admin_ui.get(f"/ui/logs/{log_id}/segments")
    assert segments.status_code == 200
    (expected,) = api.get(f"/logs/{log_id}/segments").json()["segments"]
    assert expected["id"] == taught.segment_ids[0]
    assert f"<code>{expected['id']}</code>" in segments.text
    assert "funnel" in segments.text


@pytest.mark.parametrize(
    ("path", "named"),
    [
        ("/ui/primitives/no-such-primitive", "no-such-primitive"),
        ("/ui/primitives/{name}/versions/99", "no version 99"),
        ("/ui/primitives/{name}/versions/zero", "no version 'zero'"),
        ("/ui/primitives/{name}/versions/0", "no version '0'"),
        ("/ui/primitives/Not%20A%20Name", "Not A Name"),
        ("/ui/primitives/no-such/versions/1/figure.png", "no-such"),
        ("/ui/logs/no-such-log", "no-such-log"),
        ("/ui/logs/no-such-log/segments", "no-such-log"),
        ("/ui/robots/nobody_here", "nobody_here"),
        ("/ui/robots/bad%20name", "bad name"),
        ("/ui/nothing/here", "/ui/nothing/here"),
        ("/ui/static/nothing.js", "nothing.js"),
    ],
)
def test_unknown_names_are_404_pages(admin_ui, learned, path, named):
    answer = admin_ui.get(path.format(name=learned.name))
    assert answer.status_code == 404
    assert answer.headers["content-type"].startswith("text/html")
    problem = re.search(r'<p class="problem" id="problem">(.*?)</p>', answer.text, re.DOTALL)
    assert problem, answer.text
    assert named in html.unescape(problem.group(1))
    assert "Traceback" not in answer.text


def test_assets_are_packaged_and_pinned(dash_server, admin_ui):
    readme = (DASHBOARD / "static" / "README.md").read_text(encoding="utf-8")
    pinned = re.search(r"`htmx.min.js` .*\| (\d+\.\d+\.\d+) \| `([0-9a-f]{64})`", readme)
    assert pinned, "static/README.md names htmx's version and sha256"
    data = (DASHBOARD / "static" / "htmx.min.js").read_bytes()
    assert hashlib.sha256(data).hexdigest() == pinned.group(2)
    assert f'version:"{pinned.group(1)}"'.encode() in data  # the file says its version too
    page = admin_ui.get("/ui/").text
    src = re.search(r'<script src="(/ui/static/htmx\.min\.js\?v=[0-9a-f]+)"', page).group(1)
    with httpx.Client(base_url=dash_server.url, timeout=60.0) as anonymous:  # the login needs it
        served = anonymous.get(src)
    assert served.status_code == 200
    assert served.content == data
    assert served.headers["content-type"].startswith("text/javascript")
    # Nothing from elsewhere: every template names this server's own paths only.
    for template in Path(DASHBOARD / "templates").glob("*.html"):
        links = re.findall(r'(?:src|href|action)="([^"]*)"', template.read_text(encoding="utf-8"))
        assert all(link.startswith(("/", "data:", "{{")) for link in links), (template, links)
    schema = httpx.get(dash_server.url + "/openapi.json", timeout=60.0).json()
    assert not [path for path in schema["paths"] if path.startswith("/ui")]


def _vector(values) -> str:
    return "(" + ", ".join(f"{v:.3f}" for v in values) + ")"


def test_a_version_2_page_shows_the_rotation(admin_ui, learned_peg, learned):
    record, name = learned_peg.record, learned_peg.name
    rotation = record["rotation"]
    page = admin_ui.get(f"/ui/primitives/{name}/versions/1")
    assert page.status_code == 200
    text = _text(page)
    assert f"Direction {_vector(record['direction'])} in base" in text  # the translation
    point = _vector(rotation["reference_point_m"])
    assert f"Reference point {point} m, in the tool frame (the centre of compliance)" in text
    if rotation["direction"] is None:
        assert "Angular direction none: the orientation is held" in text
    else:
        assert f"Angular direction {_vector(rotation['direction'])} in base" in text
    axes = " ".join(_vector(a) for a in rotation["compliant_axes"])
    assert f"Rotational compliant axes {len(rotation['compliant_axes'])} {axes}".strip() in text
    gains = rotation["execution"]
    assert f"Gains {gains['stiffness_nm_rad']:g} N m/rad" in text
    evidence = rotation["evidence"]
    assert f"Rotation windows {evidence['n_inliers']} of {evidence['n_windows']} agree" in text
    listed = _text(admin_ui.get(f"/ui/primitives/{name}"))
    assert re.search(r"v1 6-D \S+ \S+ UTC latest", listed), listed  # tagged in the versions
    # A version-1 page has no rotation section, nor its version the tag.
    assert "6-D" not in _text(admin_ui.get(f"/ui/primitives/{learned.name}"))
    flat = _text(admin_ui.get(f"/ui/primitives/{learned.name}/versions/1"))
    assert "Rotation" not in flat
    assert "Reference point" not in flat
