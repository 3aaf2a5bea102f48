"""The ROS graph on the per-robot router: rmw_zenoh's liveliness tokens, real sessions.

A robot may declare the tokens of its own nodes and of their topics (what ``ros2 node
list`` and rmw_zenoh's graph read), never another robot's; the ingest's identity (the
read-only one graph tools may run as) sees them. Both forms of the router: users with
passwords, and certificates (``provision --certificate-identities``). "Not declared" is
decided on order:
robot_7 declares its forgeries first, then its own tokens on the same link; the router
checks a link's declarations in order, so once the ingest sees the own tokens, the forged
ones were dropped or are already ahead of them.
"""

from __future__ import annotations

import pytest
import zenoh
from helpers import wait_until

from cprim.services.robotbus.acl import GRAPH
from cprim.services.robotbus.session import open_session

R7, R8 = "robot_7", "robot_8"
WRENCH_TYPE = "geometry_msgs::msg::dds_::WrenchStamped_/RIHS01_0"
QOS = "::,10:,:,:,,"


def node_token(namespace: str, node: str = "controller") -> str:
    """rmw_zenoh's token of a node (``NN``) in ``/namespace``."""
    return f"{GRAPH}/0/{'a' * 32}/0/0/NN/%/%{namespace}/{node}"


def publisher_token(namespace: str, topic: str) -> str:
    """rmw_zenoh's token of a publisher (``MP``) of node ``/namespace/controller``."""
    mangled = topic.replace("/", "%")
    return f"{GRAPH}/0/{'a' * 32}/0/1/MP/%/%{namespace}/controller/{mangled}/{WRENCH_TYPE}/{QOS}"


@pytest.fixture(params=["user", "certificate"])
def fleet(request):
    """The per-robot router and a way to open a session as one of its identities."""
    if request.param == "user":
        router = request.getfixturevalue("robot_router")
        secrets = request.getfixturevalue("robot_secrets")
        security = lambda user: secrets.security(user, tls=False)  # noqa: E731
    else:
        router = request.getfixturevalue("certificate_router")
        secrets = request.getfixturevalue("certificate_secrets")
        security = secrets.certificate

    def session(user: str) -> zenoh.Session:
        return open_session("client", [], [router.endpoint], security(user))

    return router, session


def test_a_robot_declares_its_own_graph_tokens_and_no_other_robots(fleet):
    router, session = fleet
    witnessed: list[str] = []
    # history=True: a subscriber whose declaration reaches the router after the tokens still
    # hears of them (without it, which comes first decides the test).
    router.session.liveliness().declare_subscriber(
        f"{GRAPH}/**", lambda sample: witnessed.append(str(sample.key_expr)), history=True
    )
    ingest, r7 = session("ingest"), session(R7)
    watched: list[str] = []
    try:
        ingest.liveliness().declare_subscriber(
            f"{GRAPH}/**", lambda sample: watched.append(str(sample.key_expr)), history=True
        )
        forged = [
            node_token(R8),  # a node in robot_8's namespace
            publisher_token(R7, f"/{R8}/ft_sensor/wrench"),  # its node, robot_8's topic
            publisher_token(f"{R7}0", f"/{R7}0/ft_sensor/wrench"),  # a name robot_7 prefixes
        ]
        own = [node_token(R7), publisher_token(R7, f"/{R7}/ft_sensor/wrench")]
        tokens = [r7.liveliness().declare_token(key) for key in [*forged, *own]]
        wait_until(lambda: set(own) <= set(watched), what="the ingest to see robot_7's tokens")
        assert sorted(watched) == sorted(own)
        # The router's own session hears of them on its own schedule, not the ingest's: wait
        # for the own tokens there too (the forged, declared first, would be in by then).
        wait_until(lambda: set(own) <= set(witnessed), what="the router to see the tokens")
        assert sorted(witnessed) == sorted(own)  # what passed the router's ingress

        def alive() -> list[str]:
            # A liveliness query that times out on a loaded machine answers nothing: ask
            # again until the router's answer is in; no forged token may ever be in it.
            replies = ingest.liveliness().get(f"{GRAPH}/**")
            found = sorted(str(reply.ok.key_expr) for reply in replies if reply.ok)
            assert not set(found) & set(forged), found
            return found

        wait_until(lambda: alive() == sorted(own), what="the liveliness query to answer own")
        for token in tokens:
            token.undeclare()
    finally:
        for opened in (r7, ingest):
            opened.close()
