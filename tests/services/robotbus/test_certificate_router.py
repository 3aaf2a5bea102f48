"""Certificate identities: the router ``provision --certificate-identities`` writes, real sessions.

The router requires mutual TLS and names its ACL subjects by the client certificates' common
names (zenohd's ``cert_common_names``), with no password dictionary: a robot's certificate
alone gives it its rights. robot_7's certificate cannot publish robot_8's F/T nor receive
robot_8's commands; the cell's executor certificate commands only robot_7; a session
without a certificate of the fleet's CA is refused. "Did not arrive" is decided on
observable order, as in test_per_robot_router: the forger follows its forgery with a marker
it may send; once the router's witness has routed the marker, the forgery was dropped or is
queued ahead of the legitimate message sent next on the same links.
"""

from __future__ import annotations

import os
import re

import pytest
import zenoh
from helpers import wait_until
from test_per_robot_router import command, commands_to, wrench

from cprim.services.errors import ConfigError
from cprim.services.robotbus import keys
from cprim.services.robotbus.messages import decode_wrench
from cprim.services.robotbus.provision import issue, make_ca
from cprim.services.robotbus.security import BusSecurity
from cprim.services.robotbus.session import RmwPublisher, open_session

R7, R8 = "robot_7", "robot_8"


def client(router, secrets, user: str) -> zenoh.Session:
    return open_session("client", [], [router.endpoint], secrets.certificate(user))


def publisher(session: zenoh.Session, robot: str, topic: str) -> RmwPublisher:
    return RmwPublisher(session, keys.publish_key(robot, topic), os.urandom(16))


def test_provision_mtls_writes_certificates_and_no_passwords(certificate_secrets):
    folder = certificate_secrets.folder
    assert not (folder / "users.txt").exists()
    assert not list(folder.glob("*.password"))
    for user in (R7, R8, "executor", "cell_7", "ingest"):
        assert (folder / "tls" / f"{user}.pem").is_file()
    config = (folder / "router.json5").read_text()
    assert "enable_mtls: true" in config
    assert "usrpwd" not in config
    assert '{"id": "robot_7", "cert_common_names": ["robot_7"]}' in config
    assert "usernames" not in config


def test_a_session_without_a_fleet_certificate_is_refused(
    certificate_router, certificate_secrets, tmp_path
):
    tls = certificate_secrets.tls
    (tmp_path / "rogue").mkdir()
    make_ca(tmp_path / "rogue", days=2)  # a CA of the attacker's, a certificate named robot_7
    issue(tmp_path / "rogue", R7, R7, [], days=2)
    refused = {
        "no certificate": BusSecurity(tls_root_ca=tls / "ca.pem"),
        "a password instead": BusSecurity(
            user=R7,
            password="a-guess",  # noqa: S106 - a made-up password, never valid
            tls_root_ca=tls / "ca.pem",
        ),
        "robot_7's name from another CA": BusSecurity(
            tls_root_ca=tls / "ca.pem",
            tls_cert=tmp_path / "rogue" / f"{R7}.pem",
            tls_key=tmp_path / "rogue" / f"{R7}.key",
        ),
    }
    for what, security in refused.items():
        with pytest.raises(ConfigError, match=re.escape(certificate_router.endpoint)) as caught:
            open_session("client", [], [certificate_router.endpoint], security)
        assert "presenting" in str(caught.value), what
    client(certificate_router, certificate_secrets, R7).close()  # the fleet's certificate


def test_robot_7s_certificate_publishes_only_its_own_state(certificate_router, certificate_secrets):
    certificate_router.witness(f"*/{R7}/ft_sensor/wrench/**")
    ingest = client(certificate_router, certificate_secrets, "ingest")
    r7 = client(certificate_router, certificate_secrets, R7)
    r8 = client(certificate_router, certificate_secrets, R8)
    recorded: dict[str, list[str]] = {R7: [], R8: []}
    try:
        for robot, frames in recorded.items():
            ingest.declare_subscriber(
                keys.subscribe_key(robot, keys.WRENCH),
                lambda sample, frames=frames: frames.append(
                    decode_wrench(sample.payload.to_bytes()).frame_id
                ),
            )
        forged = publisher(r7, R8, keys.WRENCH)
        own = publisher(r7, R7, keys.WRENCH)
        wait_until(lambda: forged.matched and own.matched, what="robot_7 to see the subscribers")
        for _ in range(5):
            forged.put(wrench("forged"))
        own.put(wrench(R7))  # the marker, and robot_7's own state
        wait_until(lambda: certificate_router.seen, what="the router to route robot_7's marker")
        state = publisher(r8, R8, keys.WRENCH)
        wait_until(lambda: state.matched, what="robot_8 to see the ingest's subscriber")
        state.put(wrench(R8))
        wait_until(lambda: recorded[R7] and recorded[R8], what="both robots' state at the ingest")
    finally:
        for session in (r7, r8, ingest):
            session.close()
    assert recorded == {R7: [R7], R8: [R8]}


def test_robot_7s_certificate_does_not_receive_robot_8s_commands(
    certificate_router, certificate_secrets
):
    r7 = client(certificate_router, certificate_secrets, R7)
    r8 = client(certificate_router, certificate_secrets, R8)
    executor = client(certificate_router, certificate_secrets, "executor")
    try:
        at_r8 = commands_to(r8, R8)
        overheard = commands_to(r7, R8)
        at_r7 = commands_to(r7, R7)
        to_r8 = publisher(executor, R8, keys.COMMAND)
        to_r7 = publisher(executor, R7, keys.COMMAND)
        wait_until(lambda: to_r8.matched and to_r7.matched, what="the executor to see both")
        to_r8.put(command("executor-to-8"))
        to_r7.put(command("executor-to-7"))  # after robot_8's, on the same links
        wait_until(lambda: at_r8 and at_r7, what="the executor's commands at both robots")
        assert at_r8 == ["executor-to-8"]
        assert at_r7 == ["executor-to-7"]
        assert overheard == []
    finally:
        for session in (r7, r8, executor):
            session.close()


def test_an_executor_certificate_commands_only_its_robots(certificate_router, certificate_secrets):
    certificate_router.witness(f"*/{R7}/impedance/command/**")
    r7 = client(certificate_router, certificate_secrets, R7)
    r8 = client(certificate_router, certificate_secrets, R8)
    cell = client(certificate_router, certificate_secrets, "cell_7")
    executor = client(certificate_router, certificate_secrets, "executor")
    try:
        at_r8 = commands_to(r8, R8)
        at_r7 = commands_to(r7, R7)
        forged = publisher(cell, R8, keys.COMMAND)
        own = publisher(cell, R7, keys.COMMAND)
        wait_until(lambda: forged.matched and own.matched, what="cell_7 to see both robots")
        for _ in range(5):
            forged.put(command("cell-to-8"))
        own.put(command("cell-to-7"))  # the marker, and the cell's own robot's command
        wait_until(lambda: certificate_router.seen, what="the router to route the cell's marker")
        legitimate = publisher(executor, R8, keys.COMMAND)
        wait_until(lambda: legitimate.matched, what="the executor to see robot_8's subscriber")
        legitimate.put(command("executor-to-8"))
        wait_until(lambda: at_r8 and at_r7, what="the commands at both robots")
        assert at_r8 == ["executor-to-8"]
        assert at_r7 == ["cell-to-7"]
    finally:
        for session in (r7, r8, cell, executor):
            session.close()
