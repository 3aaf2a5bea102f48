"""Per-robot access control for the fleet's router: each robot and each executor a user.

``deploy/zenohd/router.json5`` grants by role: any ``robot`` credential may publish any
robot's state, and the ``executor`` may command every robot. :func:`access_control` grants
by identity instead (the same rule shapes, ROS 2's zenoh_security_tools: rules x subjects ->
policies, default deny):

- robot ``R`` (user ``R``, its namespace): put only its own state
  (``*/R/ft_sensor/wrench/**``, ``*/R/tcp_pose/**``, ``*/R/teach/events/**``), subscribe
  only to its own ``*/R/impedance/command/**``, serve only its own ``R/sim/**``;
- an executor (user of its own name) for robots ``S``: put commands to the robots of ``S``
  only, subscribe to their state, query their ``sim/``;
- ``ingest``: subscribe to every robot's state (compose's partition keys,
  ``*/robot_a$*/...``, lie within ``*/*/<topic>/**``) and commands (it leaves out the state
  of a robot while it executes), put nothing, and watch the ROS graph.

The ROS graph (rmw_zenoh's liveliness tokens, :data:`GRAPH`): robot ``R`` may declare the
tokens of its own nodes (namespace ``/R``) and of their publishers, subscriptions and
services on names under ``/R/`` (``@ros2_lv/*/*/*/*/*/*/%R/*/%R%$*/**``: rmw_zenoh writes
``/`` as ``%``), never another robot's; ``ingest`` (the read-only identity that ROS graph
tools may run as) sees every token. A node's tokens for global names (``/rosout``,
``/parameter_events``) are not granted, like their data.

Identities are user names (``transport/auth/usrpwd``) or, with ``identity="certificate"``,
the common names of the sessions' client certificates (``cert_common_names``: a router
that requires mutual TLS, where a robot's certificate alone gives its rights).

Robots and executors see every subscription to state and commands (``subscribers-seen``):
a session puts only what some subscriber it knows of matches, so a robot must see the
ingest's ``*/robot_a$*/...``, and what they then put is checked by the router. As in the
per-role file, explicit denies keep state puts from executors and the ingest and command
puts from robots and the ingest, and nothing else passes: no deletes, no liveliness beyond
the graph above, no admin space. Zenoh matches a key by inclusion (the allowed expression
must include the one used), so a robot's ``*/r1/...`` grant never covers ``*/r2/...`` nor a
wildcard wider than its own namespace.

:func:`router_config` writes the router file: ``deploy/zenohd/router.json5`` (TLS,
user/password, no REST plugin) with its ``access_control`` block, the file's last key,
replaced by the generated one; for certificate identities it also requires mutual TLS and
drops the user/password dictionary (a session that presents a password to a router that
does not check them is refused).
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

from cprim.services.errors import ConfigError, InvalidArgumentError
from cprim.services.robotbus import keys

#: The per-role router file, the template of :func:`router_config`.
ROUTER_TEMPLATE = Path(__file__).resolve().parents[2] / "deploy" / "zenohd" / "router.json5"
#: The user of the ingests.
INGEST = "ingest"
#: The executor's user when none is named: it may command every robot.
DEFAULT_EXECUTOR = "executor"
_STATE = (keys.WRENCH, keys.POSE, keys.TEACH)
_USER = re.compile(r"[A-Za-z_][A-Za-z0-9_-]*\Z")
_ACL_KEY = "\n  access_control: {"
#: rmw_zenoh's liveliness tokens, the ROS graph: ``@ros2_lv/<domain>/<zid>/<node id>/
#: <entity id>/<kind>/<enclave>/<namespace>/<node>[/<name>/<type>/<hash>/<qos>]``.
GRAPH = "@ros2_lv"
#: How the router knows a session: its user (password) or its certificate's common name.
Identity = Literal["user", "certificate"]
_MTLS_OFF = "enable_mtls: false,"
_USRPWD = re.compile(r"\n    auth: \{\n      usrpwd: \{[^{}]*\},\n    \},")


def _state(robot: str) -> list[str]:
    return [f"*/{robot}/{topic}/**" for topic in _STATE]


def _commands(robot: str) -> list[str]:
    return [f"*/{robot}/{keys.COMMAND}/**"]


def graph_keys(robot: str) -> list[str]:
    """The liveliness tokens ``robot`` may declare: its nodes and their names under ``/R/``."""
    namespace = f"%{robot}"
    return [
        f"{GRAPH}/*/*/*/*/NN/*/{namespace}/*",
        f"{GRAPH}/*/*/*/*/*/*/{namespace}/*/{namespace}%$*/**",
    ]


def _rule(
    rule_id: str, flows: list[str], messages: list[str], key_exprs: Sequence[str]
) -> dict[str, Any]:
    return {
        "id": rule_id,
        "permission": "allow",
        "flows": flows,
        "messages": messages,
        "key_exprs": list(key_exprs),
    }


def _grants(
    user: str,
    *,
    publish: Sequence[str] = (),
    receive: Sequence[str] = (),
    serve: Sequence[str] = (),
    query: Sequence[str] = (),
) -> list[dict[str, Any]]:
    """The allow rules of ``user``.

    Puts on ``publish``, subscriptions to ``receive`` (and their samples delivered),
    queryables on ``serve``, queries on ``query``.
    """
    rules = []
    if publish:
        rules.append(_rule(f"{user}-put", ["ingress"], ["put"], publish))
    if receive:
        flows = ["ingress", "egress"]
        rules.append(_rule(f"{user}-subscribe", flows, ["declare_subscriber"], receive))
        rules.append(_rule(f"{user}-deliver", ["egress"], ["put"], receive))
    if serve:
        rules.append(_rule(f"{user}-serve", ["ingress"], ["declare_queryable", "reply"], serve))
        rules.append(_rule(f"{user}-serve-deliver", ["egress"], ["query"], serve))
    if query:
        rules.append(_rule(f"{user}-query", ["ingress"], ["query"], query))
        flows = ["egress"]
        rules.append(_rule(f"{user}-query-deliver", flows, ["declare_queryable", "reply"], query))
    return rules


def _deny(rule_id: str, key_exprs: list[str]) -> dict[str, Any]:
    return {**_rule(rule_id, ["ingress"], ["put", "delete"], key_exprs), "permission": "deny"}


def check_identities(robots: Sequence[str], executors: Mapping[str, Sequence[str]]) -> None:
    """Every robot a one-chunk namespace, every user name distinct, executors' robots known.

    Raises
    ------
    ConfigError
        One line naming the flag and the name.
    """
    if not robots:
        raise ConfigError("provision: --executor needs the robots (--robot NAME ...)")
    for robot in robots:
        try:
            keys.check_robot(robot)
        except InvalidArgumentError as exc:
            raise ConfigError(f"provision: --robot: {exc}") from None
    seen: set[str] = set()
    for user in [INGEST, *robots, *executors]:
        if not _USER.match(user):
            raise ConfigError(f"provision: --executor: invalid user name {user!r}")
        if user in seen:
            raise ConfigError(f"provision: the user name {user!r} is given twice")
        seen.add(user)
    for executor, commanded in executors.items():
        if not commanded:
            raise ConfigError(f"provision: --executor {executor}: name its robots")
        unknown = sorted(set(commanded) - set(robots))
        if unknown:
            raise ConfigError(
                f"provision: --executor {executor}: {', '.join(unknown)} is not a --robot"
            )


def access_control(
    robots: Sequence[str],
    executors: Mapping[str, Sequence[str]],
    identity: Identity = "user",
) -> dict[str, Any]:
    """The router's ``access_control`` block for these identities (module docstring).

    ``executors`` maps each executor's user name to the robots it may command;
    ``identity``: the subjects are user names, or certificates' common names.

    Raises
    ------
    ConfigError
        As :func:`check_identities`.
    """
    check_identities(robots, executors)
    every_state = [f"*/*/{topic}/**" for topic in _STATE]
    every_command = [f"*/*/{keys.COMMAND}/**"]
    seen = _rule(
        "subscribers-seen", ["egress"], ["declare_subscriber"], every_state + every_command
    )
    rules = [_deny("state-forge", every_state), _deny("command-forge", every_command), seen]
    policies: list[dict[str, Any]] = []

    def grant(user: str, own: list[dict[str, Any]], shared: list[str]) -> None:
        rules.extend(own)
        policies.append({"id": user, "subjects": [user], "rules": [r["id"] for r in own] + shared})

    for robot in robots:
        own = _grants(
            robot, publish=_state(robot), receive=_commands(robot), serve=[f"{robot}/sim/**"]
        )
        own.append(_rule(f"{robot}-graph", ["ingress"], ["liveliness_token"], graph_keys(robot)))
        grant(robot, own, ["subscribers-seen", "command-forge"])
    for executor, commanded in executors.items():
        own = _grants(
            executor,
            publish=[key for robot in commanded for key in _commands(robot)],
            receive=[key for robot in commanded for key in _state(robot)],
            query=[f"{robot}/sim/**" for robot in commanded],
        )
        grant(executor, own, ["subscribers-seen", "state-forge"])
    watch = ["declare_liveliness_subscriber", "liveliness_query"]
    ingest = [
        # Commands too: the ingest leaves out an executing robot's state (issue 13).
        *_grants(INGEST, receive=every_state + every_command),
        _rule(f"{INGEST}-graph", ["ingress"], watch, [f"{GRAPH}/**"]),
        _rule(f"{INGEST}-graph-deliver", ["egress"], ["liveliness_token"], [f"{GRAPH}/**"]),
    ]
    grant(INGEST, ingest, ["state-forge", "command-forge"])
    users = [*robots, *executors, INGEST]
    field = "cert_common_names" if identity == "certificate" else "usernames"
    return {
        "enabled": True,
        "default_permission": "deny",
        "rules": rules,
        "subjects": [{"id": user, field: [user]} for user in users],
        "policies": policies,
    }


def router_config(
    template: str, acl: dict[str, Any], command: str, identity: Identity = "user"
) -> str:
    """The router file: ``template``'s settings with ``acl`` as its access control.

    ``command`` is what generated it (for the file's header); with ``identity``
    ``"certificate"`` the router requires mutual TLS and checks no passwords.

    Raises
    ------
    ConfigError
        If the template does not end with its ``access_control`` block (or, for certificate
        identities, lacks ``enable_mtls: false,`` or the ``auth: { usrpwd: ... }`` block).
    """
    head, found, _ = template.partition(_ACL_KEY)
    if not found:
        raise ConfigError("provision: the router template has no top-level access_control")
    settings = "\n".join(line for line in head.splitlines() if not line.startswith("//"))
    how = "by user and password; enable_mtls may be set here"
    if identity == "certificate":
        settings, dropped = _USRPWD.subn("", settings)
        if not dropped or settings.count(_MTLS_OFF) != 1:
            raise ConfigError(
                "provision: --mtls: the router template needs `enable_mtls: false,` and an "
                "`auth: { usrpwd: ... }` block to replace"
            )
        settings = settings.replace(_MTLS_OFF, "enable_mtls: true,")
        how = "by client certificate (mutual TLS, no passwords)"
    return (
        f"// The fleet's zenohd router, per-robot identities: written by `{command}`.\n"
        f"// Settings as deploy/zenohd/router.json5; sessions known {how}.\n"
        "// For other users, provision into a new directory (the README's fleet section).\n"
        f"{settings.strip()}\n  access_control: {_block(acl)},\n}}\n"
    )


def _block(acl: dict[str, Any]) -> str:
    """``acl`` as JSON (valid JSON5), one rule, subject or policy a line."""
    lines = ["{"]
    for name, value in acl.items():
        if isinstance(value, list):
            items = "".join(f"      {json.dumps(item)},\n" for item in value)
            lines.append(f"    {json.dumps(name)}: [\n{items}    ],")
        else:
            lines.append(f"    {json.dumps(name)}: {json.dumps(value)},")
    return "\n".join([*lines, "  }"])


__all__ = [
    "DEFAULT_EXECUTOR",
    "GRAPH",
    "INGEST",
    "ROUTER_TEMPLATE",
    "Identity",
    "access_control",
    "check_identities",
    "graph_keys",
    "router_config",
]
