"""A tool pose from TF: the chain of ``tf2_msgs/msg/TFMessage`` transforms from BASE to TOOL.

Bags from other projects often have no ``PoseStamped`` of the tool but the robot's TF tree
(``/tf``, and ``/tf_static`` for fixed links). :func:`pose_from_tf` composes, along the one
path between the two named frames (parent -> child links walked either way, inverted where
walked against their direction), the transform ``base_from_tool``. Its clock is the moving
link of the path with the most samples; every other link contributes its latest sample at
or before each of those stamps (a static link: its one value), so no value is invented
between samples. Stamps before every link on the path has a sample are left out.

Frame names are compared without a leading ``/`` (ROS 1 trees often carry one).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cprim.pipeline.errors import InvalidDemonstrationError, MissingChannelError
from cprim.pipeline.frames import compose_poses, invert_poses
from cprim.pipeline.logs.ros2 import TF_TYPES, StampedBatch

_NS_PER_S = 1_000_000_000


def parse_frame_pair(text: str) -> tuple[str, str]:
    """``"BASE:TOOL"`` -> ``("BASE", "TOOL")`` (leading ``/`` dropped).

    Raises
    ------
    ValueError
        If the text is not two non-empty, different frame names joined by ``:``.
    """
    base, sep, tool = text.partition(":")
    base, tool = base.strip().lstrip("/"), tool.strip().lstrip("/")
    if not sep or not base or not tool or ":" in tool:
        raise ValueError(f"{text!r} is not BASE:TOOL (two frame names, e.g. base_link:tool0)")
    if base == tool:
        raise ValueError(f"{text!r} names the same frame twice")
    return base, tool


@dataclass
class _Link:
    """The samples of one parent -> child transform."""

    static: bool
    t_ns: list[int] = field(default_factory=list)
    rows: list[tuple[float, ...]] = field(default_factory=list)


def _frame(name: str) -> str:
    return str(name).lstrip("/")


def _collect(messages: Iterable[tuple[Any, bool]]) -> dict[tuple[str, str], _Link]:
    links: dict[tuple[str, str], _Link] = {}
    for message, static in messages:
        for item in message.transforms:
            key = (_frame(item.header.frame_id), _frame(item.child_frame_id))
            link = links.get(key)
            if link is None:
                link = links[key] = _Link(static=static)
            stamp = item.header.stamp
            translation, rotation = item.transform.translation, item.transform.rotation
            link.t_ns.append(int(stamp.sec) * _NS_PER_S + int(stamp.nanosec))
            link.rows.append(
                (
                    translation.x,
                    translation.y,
                    translation.z,
                    rotation.x,
                    rotation.y,
                    rotation.z,
                    rotation.w,
                )
            )
    return links


def _path(
    links: dict[tuple[str, str], _Link], base: str, tool: str
) -> list[tuple[tuple[str, str], bool]] | None:
    """The links from ``base`` to ``tool``, each with whether it is walked parent -> child."""
    neighbours: dict[str, list[tuple[str, tuple[str, str], bool]]] = {}
    for parent, child in links:
        neighbours.setdefault(parent, []).append((child, (parent, child), True))
        neighbours.setdefault(child, []).append((parent, (parent, child), False))
    came: dict[str, tuple[str, tuple[str, str], bool] | None] = {base: None}
    queue = deque([base])
    while queue:
        frame = queue.popleft()
        if frame == tool:
            break
        for other, key, forward in neighbours.get(frame, []):
            if other not in came:
                came[other] = (frame, key, forward)
                queue.append(other)
    if tool not in came:
        return None
    steps: list[tuple[tuple[str, str], bool]] = []
    frame = tool
    while (step := came[frame]) is not None:
        frame, key, forward = step
        steps.append((key, forward))
    return steps[::-1]


def _held(link: _Link, at_ns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each stamp's latest sample at or before it (index -1 where there is none)."""
    order = np.argsort(np.asarray(link.t_ns, dtype=np.int64), kind="stable")
    t_ns = np.asarray(link.t_ns, dtype=np.int64)[order]
    rows = np.asarray(link.rows, dtype=np.float64)[order]
    if link.static:
        return np.zeros(len(at_ns), dtype=np.int64), rows[-1:]
    index = np.searchsorted(t_ns, at_ns, side="right") - 1
    return index, rows


def pose_from_tf(
    where: str,
    messages: Sequence[tuple[Any, bool]],
    base: str,
    tool: str,
) -> StampedBatch:
    """The pose of ``tool`` in ``base`` from TF messages.

    Parameters
    ----------
    where
        The log's name, the start of every message.
    messages
        Decoded ``TFMessage`` objects (any typestore), each with whether it came from a
        static topic (``/tf_static``).
    base, tool
        The frame names (see :func:`parse_frame_pair`).

    Returns
    -------
    StampedBatch
        Stamps (ns, strictly increasing), ``frame_ids`` all ``base``, values (N, 7): the
        tool's position in ``base`` (m) and orientation (x, y, z, w).

    Raises
    ------
    MissingChannelError
        If a frame is not in the tree, no chain joins them, or the chain never moves.
    InvalidDemonstrationError
        If the chain is never complete at a moving link's stamp.
    """
    pair = f"--pose-from-tf {base}:{tool}"
    links = _collect(messages)
    frames = sorted({frame for key in links for frame in key})
    shown = ", ".join(frames) if frames else "no transforms"
    for name in (base, tool):
        if name not in frames:
            raise MissingChannelError(f"{where}: {pair}: no frame {name!r} in TF; frames: {shown}")
    steps = _path(links, base, tool)
    if steps is None:
        raise MissingChannelError(
            f"{where}: {pair}: no chain of transforms joins {base!r} and {tool!r}; frames: {shown}"
        )
    moving = [key for key, _forward in steps if not links[key].static]
    if not moving:
        raise MissingChannelError(
            f"{where}: {pair}: every link between them is static (/tf_static): the tool never moves"
        )
    clock = max(moving, key=lambda key: len(links[key].t_ns))
    at_ns = np.unique(np.asarray(links[clock].t_ns, dtype=np.int64))
    complete = np.ones(len(at_ns), dtype=bool)
    held = []
    for key, forward in steps:
        index, rows = _held(links[key], at_ns)
        complete &= index >= 0
        held.append((index, rows, forward))
    at_ns = at_ns[complete]
    if at_ns.size < 2:
        raise InvalidDemonstrationError(
            f"{where}: {pair}: the chain {base} -> {tool} is complete at {at_ns.size} stamps; "
            "needs at least 2"
        )
    xyzw = np.tile(np.array([0.0, 0.0, 0.0, 1.0]), (at_ns.size, 1))
    position = np.zeros((at_ns.size, 3))
    for index, rows, forward in held:
        sample = rows[index[complete]]
        norms = np.linalg.norm(sample[:, 3:7], axis=1)
        if (norms < 1e-9).any() or not np.isfinite(sample).all():
            raise InvalidDemonstrationError(f"{where}: {pair}: a transform is not finite or unit")
        link_q, link_t = sample[:, 3:7] / norms[:, None], sample[:, 0:3]
        if not forward:
            link_q, link_t = invert_poses(link_q, link_t)
        xyzw, position = compose_poses(xyzw, position, link_q, link_t)
    values = np.hstack([position, xyzw])
    return StampedBatch(stamp_ns=at_ns, frame_ids=[base] * int(at_ns.size), values=values)


__all__ = ["TF_TYPES", "parse_frame_pair", "pose_from_tf"]
