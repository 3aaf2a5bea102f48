"""POST /logs (multipart and raw) and the log routes, against live servers."""

import hashlib

from api_helpers import assert_error
from mcap.writer import Writer


def test_upload_multipart_and_raw(client, mcap_files):
    path = mcap_files["groove-a"]
    data = path.read_bytes()
    answer = client.post("/logs", files={"file": (path.name, data)})
    assert answer.status_code == 201, answer.text
    log = answer.json()
    assert answer.headers["location"] == f"/logs/{log['id']}"
    assert log["robot"] == "sim"  # from the file's cprim metadata record
    assert log["status"] == "closed"
    assert log["sha256"] == hashlib.sha256(data).hexdigest()
    assert log["size_bytes"] == len(data)
    assert log["topics"]["/ft_sensor/wrench"] == "geometry_msgs/msg/WrenchStamped"
    assert log["message_counts"]["/tcp_pose"] > 100
    assert log["start_ns"] < log["end_ns"]
    assert "path" not in log
    assert client.get(f"/logs/{log['id']}").json() == log

    raw = client.post(
        "/logs",
        params={"robot": "robot_7"},
        content=data,
        headers={"content-type": "application/octet-stream"},
    )
    assert raw.status_code == 201, raw.text
    assert raw.json()["robot"] == "robot_7"
    assert raw.json()["id"] != log["id"]
    listed = client.get("/logs", params={"robot": "robot_7"}).json()["logs"]
    assert raw.json()["id"] in {entry["id"] for entry in listed}


def test_a_log_cut_short_is_accepted(client, mcap_files):
    data = mcap_files["funnel-0"].read_bytes()
    answer = client.post(
        "/logs",
        content=data[: int(len(data) * 0.7)],
        headers={"content-type": "application/octet-stream"},
    )
    assert answer.status_code == 201, answer.text


def test_bad_uploads(client, tmp_path):
    not_mcap = client.post("/logs", files={"file": ("notes.txt", b"just some text\n" * 10)})
    error = assert_error(not_mcap, 400, "not_mcap")
    assert "not an MCAP file" in error["message"]
    assert "notes.txt" in error["message"]

    empty_mcap = tmp_path / "empty.mcap"
    with empty_mcap.open("wb") as stream:
        writer = Writer(stream)
        writer.start(profile="ros2", library="test")
        writer.finish()
    error = assert_error(
        client.post("/logs", files={"file": ("empty.mcap", empty_mcap.read_bytes())}),
        400,
        "invalid_log",
    )
    assert "not a demonstration log" in error["message"]
    assert str(tmp_path) not in error["message"]

    assert_error(
        client.post("/logs", content=b"", headers={"content-type": "application/octet-stream"}), 400
    )
    assert_error(client.post("/logs", json={"file": "x"}), 415, "unsupported_media_type")
    assert_error(client.post("/logs", files={"other": ("a.mcap", b"x")}), 400)


def test_unknown_logs(client):
    error = assert_error(client.get("/logs/no-such-log"), 404, "not_found", "log_id")
    assert "no-such-log" in error["message"]
    assert_error(client.get("/logs/no-such-log/segments"), 404, "not_found", "log_id")
    assert_error(client.get("/logs/%00weird"), 404, "not_found", "log_id")
