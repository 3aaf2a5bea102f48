"""The client, ``cprim primitives learn`` and ``show``: both record versions, live servers.

A version's body is parsed as the record of its own version (``parse_record``): version 2
from peg logs, version 1 from funnel logs; a major version this client does not know is an
``UnsupportedRecordError`` naming it, one line in the CLI (from a server of a later release,
played by a loopback HTTP server that answers such a body).
"""

import json
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import pytest
from api_helpers import ADMIN_TOKEN, unique
from client_helpers import cprim
from helpers import assert_one_line_error

from cprim.schemas import PrimitiveRecord
from cprim.schemas.api_examples import RECORD
from cprim.schemas.primitive_v2 import PrimitiveRecordV2
from cprim.services.client import Client, InvalidResponseError, NotModified
from cprim.services.client.errors import UnsupportedRecordError


@pytest.fixture
def api(server):
    with Client(server.url, ADMIN_TOKEN, timeout_s=120.0) as client:
        yield client


def test_the_client_learns_and_reads_both_versions(api, peg_recordings, mcap_files):
    pegs = [api.logs.upload(path) for path in peg_recordings.paths]
    learned = api.primitives.learn(
        unique("peg"),
        pegs,
        reference_point_m=peg_recordings.reference_point_m,
        rotation_params=peg_recordings.rotation_params,
        wait_s=120.0,
    )
    assert isinstance(learned.record, PrimitiveRecordV2)
    assert learned.record.rotation is not None
    assert learned.record.rotation.reference_point_m == peg_recordings.reference_point_m
    pulled = api.primitives.version(learned.name, learned.number)
    assert isinstance(pulled.record, PrimitiveRecordV2)
    assert pulled.body == learned.body
    again = api.primitives.fetch(learned.name, etag=pulled.etag)
    assert isinstance(again, NotModified)

    funnels = [api.logs.upload(mcap_files[name]) for name in ("funnel-0", "funnel-90")]
    flat = api.primitives.learn(unique("funnel"), funnels, wait_s=120.0)
    assert type(flat.record) is PrimitiveRecord
    assert api.primitives.by_alias(flat.name).record == flat.record


def test_cprim_primitives_learn_and_show_the_rotation(tmp_path, sqlite_server, peg_recordings):
    env = {"CPRIM_API_URL": sqlite_server.url, "CPRIM_TOKEN": ADMIN_TOKEN}
    with Client(sqlite_server.url, ADMIN_TOKEN, timeout_s=120.0) as client:
        logs = [client.logs.upload(path).id for path in peg_recordings.paths]
    params = peg_recordings.rotation_params
    flags = [
        "--reference-point",
        ",".join(f"{v:g}" for v in peg_recordings.reference_point_m),
        "--contact-torque-nm",
        repr(params.contact_torque_nm),
        "--torque-residual-nm",
        repr(params.torque_residual_nm),
    ]
    name = unique("peg")
    logged = [flag for log_id in logs for flag in ("--log", log_id)]
    made = cprim(
        tmp_path, "primitives", "learn", name, *logged, *flags, "--wait", "--json", env=env
    )
    assert made.returncode == 0, made.stderr
    body = json.loads(made.stdout)
    assert body["schema_version"] == "2"
    assert body["rotation"]["reference_point_m"] == list(peg_recordings.reference_point_m)
    assert body["rotation"]["evidence"]["params"]["contact_torque_nm"] == params.contact_torque_nm
    listed = cprim(tmp_path, "primitives", "versions", name, env={**env, "COLUMNS": "100"})
    assert listed.returncode == 0, listed.stderr
    (row,) = [line for line in listed.stdout.splitlines() if line.strip().startswith("1 ")]
    assert " v2 " in row, row  # the record's version, beside the translational axes
    with Client(sqlite_server.url, ADMIN_TOKEN) as client:
        learned = client.primitives.version(name, 1)
    refused = cprim(
        tmp_path, "primitives", "learn", name, *logged, "--translation-only", *flags, env=env
    )
    assert_one_line_error(refused, "--reference-point: only for a version-2 record")
    shown = cprim(
        tmp_path, "primitives", "show", f"{learned.name}/1", env={**env, "COLUMNS": "100"}
    )
    assert shown.returncode == 0, shown.stderr
    rotation = learned.record.rotation
    assert "schema version  2" in shown.stdout
    assert "reference point" in shown.stdout
    assert "[+0.000, +0.000, -0.060] m, tool frame" in shown.stdout
    assert "rotational compliant axes" in shown.stdout
    expected = (
        "none (the orientation is held)" if rotation.direction is None else "angular direction"
    )
    assert expected in shown.stdout
    as_json = cprim(tmp_path, "primitives", "show", f"{learned.name}/1", "--json", env=env)
    assert as_json.returncode == 0, as_json.stderr
    assert json.loads(as_json.stdout) == json.loads(learned.body)  # the body, as is


class _LaterRelease(BaseHTTPRequestHandler):
    """Answers every GET with a version whose record is of major version 3."""

    body = json.dumps({**RECORD, "schema_version": "3.0"}).encode()

    def do_GET(self):  # the stdlib's name
        self.send_response(200)
        for name, value in (
            ("Content-Type", "application/json"),
            ("ETag", '"later"'),
            ("Cprim-Primitive", "peg"),
            ("Cprim-Version", "1"),
            ("Content-Length", str(len(self.body))),
        ):
            self.send_header(name, value)
        self.end_headers()
        self.wfile.write(self.body)

    def log_message(self, *_args):
        pass


@pytest.fixture
def later_release():
    server = ThreadingHTTPServer(("127.0.0.1", 0), _LaterRelease)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}"
    server.shutdown()
    server.server_close()
    thread.join()


def test_an_unknown_major_version_is_one_line_naming_it(tmp_path, later_release):
    with Client(later_release, "token") as client, pytest.raises(UnsupportedRecordError) as caught:
        client.primitives.version("peg", 1)
    assert isinstance(caught.value, InvalidResponseError)  # the executor's pull refuses it so
    assert "'3.0'" in str(caught.value)
    assert "\n" not in str(caught.value)
    assert_one_line_error(
        cprim(tmp_path, "primitives", "show", "peg/1", "--url", later_release, "--token", "t"),
        "GET /primitives/peg/versions/1",
        "schema_version '3.0' is of a major version this reader does not know",
    )
