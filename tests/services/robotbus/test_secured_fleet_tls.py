"""The fleet's router as deployed, TLS only (and with mutual TLS required), with the real
parts on it: the simulated robot (``SimRobot``), the executor's ``ZenohRobot`` and the
ingest, each presenting its role's credentials as ``cprim`` would take them."""

from __future__ import annotations

import re

import pytest
from helpers import wait_until
from mcap.reader import make_reader

from cprim.services.errors import ConfigError
from cprim.services.executor.zenoh_backend import ZenohRobot
from cprim.services.ingest.service import Ingest
from cprim.services.ingest.settings import load_settings
from cprim.services.robotbus.messages import decode_wrench
from cprim.services.robotbus.security import BusSecurity
from cprim.services.robotbus.session import open_session
from cprim.services.sim.params import RobotParams
from cprim.services.sim.robot import SimRobot

ROBOT = "robot_b1"


def test_sessions_without_tls_or_the_fleets_ca_are_refused(tls_router, fleet_secrets):
    port = tls_router.endpoint.rsplit(":", 1)[1]
    with_ca = fleet_secrets.security("robot", tls=True)
    no_ca = fleet_secrets.security("robot", tls=False)
    refused = [
        (f"tcp/127.0.0.1:{port}", no_ca),  # the router speaks TLS only
        (tls_router.endpoint, no_ca),  # a certificate the session cannot check
    ]
    if tls_router.mtls:
        refused.append((tls_router.endpoint, with_ca))  # no client certificate
    for endpoint, security in refused:
        with pytest.raises(ConfigError, match=re.escape(endpoint)):
            open_session("client", [], [endpoint], security)
    # The right CA (and certificate), but no user: refused too.
    anonymous = BusSecurity(
        tls_root_ca=with_ca.tls_root_ca,
        tls_cert=fleet_secrets.tls / "robot.pem" if tls_router.mtls else None,
        tls_key=fleet_secrets.tls / "robot.key" if tls_router.mtls else None,
    )
    with pytest.raises(ConfigError, match=r"presenting (mutual )?TLS"):
        open_session("client", [], [tls_router.endpoint], anonymous)
    open_session(
        "client", [], [tls_router.endpoint], fleet_secrets.security("robot", tls=True, mtls=True)
    ).close()


def test_robot_executor_and_ingest_work_through_the_secured_router(
    tls_router, fleet_secrets, tmp_path
):
    mtls = tls_router.mtls
    connect = [tls_router.endpoint]
    tls = fleet_secrets.tls
    settings = load_settings(
        data_dir=tmp_path / "data",
        mode="client",
        listen=[],
        connect=connect,
        keys=[f"*/{ROBOT}/ft_sensor/wrench/**", f"*/{ROBOT}/tcp_pose/**"],
        zenoh_user="ingest",
        zenoh_password_file=fleet_secrets.folder / "ingest.password",
        zenoh_tls_root_ca=tls / "ca.pem",
        zenoh_tls_cert=tls / "ingest.pem" if mtls else None,
        zenoh_tls_key=tls / "ingest.key" if mtls else None,
    )
    ingest = Ingest(settings)
    ingest.start()
    robot = SimRobot(
        ROBOT,
        "funnel",
        params=RobotParams(real_time_factor=2.0),
        mode="client",
        connect=connect,
        security=fleet_secrets.security("robot", tls=True, mtls=mtls),
    )
    try:
        robot.open()
        robot.start()
        with ZenohRobot.connect(
            ROBOT,
            connect=connect,
            mode="client",
            security=fleet_secrets.security("executor", tls=True, mtls=mtls),
        ) as link:
            state = link.first_state(timeout_s=30.0)  # the robot's state reaches the executor
            status = link.status()  # and so do the simulated robot's services
            assert status is not None
            assert status["robot"] == ROBOT
            link.hold(state.frame_id, state.stamp_ns, state.position_m, "over-tls")
            wait_until(
                lambda: (link.status() or {}).get("commands", 0) >= 3,
                what="the robot to accept the executor's commands",
            )
        wait_until(
            lambda: ingest.stats().total >= 20, what="the ingest to record the robot's state"
        )
    finally:
        robot.close()
        ingest.stop()
    frames = []
    for path in sorted((tmp_path / "data").glob(f"{ROBOT}/*.mcap")):
        with path.open("rb") as stream:
            for _schema, channel, message in make_reader(stream).iter_messages():
                if "/ft_sensor/wrench" in channel.topic:
                    frames.append(decode_wrench(message.data).frame_id)
    assert len(frames) >= 10
    assert set(frames) == {state.frame_id}
