"""Bearer tokens and scopes, `cprim token create`, and no token in any log line."""

import subprocess

import httpx
from api_helpers import ADMIN_TOKEN, assert_error, unique, upload
from harness.launch import CPRIM
from helpers import assert_one_line_error


def token(client, *scopes):
    answer = client.post("/tokens", json={"scopes": list(scopes), "label": "test"})
    assert answer.status_code == 201, answer.text
    assert answer.headers["cache-control"] == "no-store"
    return answer.json()["token"]


def as_(server, secret):
    return httpx.Client(
        base_url=server.url, headers={"Authorization": f"Bearer {secret}"}, timeout=60.0
    )


def test_401_and_403(sqlite_server, mcap_files):
    server = sqlite_server
    anonymous = httpx.get(server.url + "/primitives")
    error = assert_error(anonymous, 401, "unauthorized")
    assert "Bearer" in error["message"]
    assert anonymous.headers["www-authenticate"] == "Bearer"
    assert_error(
        httpx.get(server.url + "/primitives", headers={"Authorization": "Basic abc"}),
        401,
        "unauthorized",
    )
    assert_error(
        httpx.get(
            server.url + "/primitives/x@latest", headers={"Authorization": "Bearer not-a-token"}
        ),
        401,
        "unauthorized",
    )
    with as_(server, ADMIN_TOKEN) as admin:
        robot = token(admin, "primitives:read")
        teacher = token(admin, "primitives:write")
        recorder = token(admin, "logs:write")
        log_id = upload(admin, mcap_files["funnel-0"])
    with as_(server, robot) as client:
        assert client.get("/primitives").status_code == 200
        error = assert_error(
            client.post("/primitives", json={"name": "x", "demonstrations": [{"log_id": log_id}]}),
            403,
            "forbidden",
        )
        assert "primitives:write" in error["message"]
        assert "primitives:read" in error["message"]
        assert_error(client.get("/logs"), 403, "forbidden")
        assert_error(client.put("/primitives/x/aliases/y", json={"version": 1}), 403)
        assert_error(client.post("/tokens", json={"scopes": ["admin"]}), 403)
    with as_(server, recorder) as client:
        assert (
            client.post(
                "/logs", files={"file": ("a.mcap", mcap_files["funnel-0"].read_bytes())}
            ).status_code
            == 201
        )
        assert_error(client.get("/primitives"), 403, "forbidden")
    with as_(server, teacher) as client:
        answer = client.post(
            "/primitives",
            params={"wait": 60},
            json={"name": unique("taught"), "demonstrations": [{"log_id": log_id}]},
        )
        assert answer.status_code == 201, answer.text
        assert client.get("/logs").status_code == 200  # primitives:write grants logs:read
        assert_error(client.post("/logs", content=b"x"), 403, "forbidden")


def test_revoked_token_is_refused(sqlite_server):
    with as_(sqlite_server, ADMIN_TOKEN) as admin:
        made = admin.post("/tokens", json={"scopes": ["primitives:read"]}).json()
        with as_(sqlite_server, made["token"]) as robot:
            assert robot.get("/primitives").status_code == 200
            revoked = admin.delete(f"/tokens/{made['id']}")
            assert revoked.status_code == 200
            assert revoked.json()["revoked_at"] is not None
            assert "token" not in revoked.json() or revoked.json()["token"] is None
            assert_error(robot.get("/primitives"), 401, "unauthorized")
        listed = admin.get("/tokens").json()["tokens"]
        assert made["id"] in {t["id"] for t in listed}
        assert all(t["token"] is None for t in listed)


def test_token_create_command(sqlite_server, tmp_path):
    data_dir = sqlite_server.args[sqlite_server.args.index("--data-dir") + 1]
    made = subprocess.run(
        [
            *CPRIM,
            "token",
            "create",
            "--scope",
            "primitives:read",
            "--label",
            "robot 9",
            "--data-dir",
            data_dir,
        ],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert made.returncode == 0, made.stderr
    secret = made.stdout.strip()
    assert secret.startswith("cprim_")
    assert secret not in made.stderr
    assert "not shown again" in made.stderr
    with as_(sqlite_server, secret) as robot:
        assert robot.get("/primitives").status_code == 200
    bad = subprocess.run(
        [*CPRIM, "token", "create", "--scope", "everything", "--data-dir", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert_one_line_error(bad, "unknown scope 'everything'", "scopes are primitives:read")
    listed = subprocess.run(
        [*CPRIM, "token", "list", "--data-dir", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert (listed.returncode, listed.stdout) == (0, "")  # the refused token was not made


def test_no_token_is_ever_logged(sqlite_server):
    secrets = [ADMIN_TOKEN, "cprim_wrong-but-plausible-token-0123456789"]
    with as_(sqlite_server, ADMIN_TOKEN) as admin:
        secrets.append(token(admin, "primitives:read"))
        for secret in secrets:
            for path in ("/primitives", "/primitives/nope@latest", "/logs", "/tokens"):
                httpx.get(sqlite_server.url + path, headers={"Authorization": f"Bearer {secret}"})
    output = sqlite_server.output()
    assert "GET /tokens" in output  # the access log is on, and was read
    for secret in secrets:
        assert secret not in output
        assert secret.removeprefix("cprim_") not in output
