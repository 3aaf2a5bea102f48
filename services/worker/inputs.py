"""A job's demonstrations: read the catalogued logs, cut them to spans, compensate them.

Each demonstration of a job request names a log (and, for a segment, its span, resolved at
submission). The log is read with ``pipeline.logs.read_demonstration`` (an MCAP file cut
short by a crash gives every complete message, with a warning), once per job however many
spans it gives; a span keeps the samples with header stamps in ``[start_ns, end_ns]``.

**Compensation seam.** A request may carry a ``tool`` (the fields of
:class:`schemas.tool.ToolModel`): the log then holds the raw sensor wrench and the tracked
frame's pose, and :func:`compensate` turns them into the contact force on the tool in the
base frame with ``pipeline.compensation.compensate_demonstration`` (gravity, bias, sensor ->
tool -> base). Without a tool the log is taken as already compensated, as ``cprim learn``
takes its files, and :func:`compensate` returns the demonstration unchanged.
"""

from __future__ import annotations

from collections.abc import Mapping
from contextlib import suppress
from dataclasses import dataclass
from typing import Any

from cprim.pipeline.compensation import compensate_demonstration
from cprim.pipeline.logs import DecodeLimits, read_demonstration
from cprim.pipeline.segmentation import cut_span
from cprim.schemas import Demonstration
from cprim.schemas.tool import ToolModel
from cprim.services.registry.catalog import Catalog
from cprim.services.registry.database import Database
from cprim.services.registry.errors import RegistryNotFoundError
from cprim.services.registry.segments import get_segment


@dataclass(frozen=True)
class JobInputs:
    """The demonstrations of a job, warnings from reading them, and each one's provenance.

    ``sources`` holds ``log_id``, ``segment_id``, ``start_ns``, ``end_ns`` and ``source``.
    """

    demonstrations: list[Demonstration]
    warnings: list[str]
    sources: list[dict[str, Any]]


def cut(demo: Demonstration, start_ns: int | None, end_ns: int | None) -> Demonstration:
    """The samples of ``demo`` with stamps in ``[start_ns, end_ns]`` (open ends: all).

    Raises
    ------
    InvalidDemonstrationError
        If either stream keeps fewer than 2 samples; names the span.
    """
    if start_ns is None and end_ns is None:
        return demo
    low = start_ns if start_ns is not None else int(min(demo.pose_t_ns[0], demo.wrench_t_ns[0]))
    high = end_ns if end_ns is not None else int(max(demo.pose_t_ns[-1], demo.wrench_t_ns[-1]))
    return cut_span(demo, low, high)


def compensate(demo: Demonstration, tool: ToolModel | None) -> Demonstration:
    """The compensation seam (module docstring): with a tool, compensate; else as it is."""
    if tool is None:
        return demo
    return compensate_demonstration(demo, tool)


def _describe(item: dict[str, Any]) -> str:
    where = f"log:{item['log_id']}"
    if item.get("segment_id"):
        return f"{where}/segment:{item['segment_id']}"
    if item.get("start_ns") is not None or item.get("end_ns") is not None:
        return f"{where}[{item.get('start_ns', '')}..{item.get('end_ns', '')}]"
    return where


def log_paths(catalog: Catalog, request: dict[str, Any]) -> dict[str, str]:
    """The file of every log a job ``request`` names (log id -> path).

    Raises
    ------
    services.registry.errors.LogNotFoundError
        If a log is no longer in the catalog.
    """
    ids = {str(item["log_id"]) for item in request.get("demonstrations", [])}
    return {log_id: catalog.get(log_id).path for log_id in sorted(ids)}


def demonstration_labels(
    catalog: Catalog, database: Database, request: dict[str, Any]
) -> list[str]:
    """A reader's name for each demonstration of a job ``request``, for its figures.

    The log's robot and the segment's label, numbered per robot and label in the request's
    order (``robot_7 · funnel 1``, ``robot_7 · funnel 2``); a whole log or a span of one is
    ``<robot> · demo <k>``. Ids are left to the record's sources: they say nothing on a
    figure. A segment no longer stored is named as a span.

    Raises
    ------
    services.registry.errors.LogNotFoundError
        If a log is no longer in the catalog.
    """
    robots: dict[str, str] = {}
    counts: dict[tuple[str, str], int] = {}
    labels = []
    for item in request.get("demonstrations", []):
        log_id = str(item["log_id"])
        if log_id not in robots:
            robots[log_id] = catalog.get(log_id).robot
        kind = "demo"
        if item.get("segment_id"):
            with suppress(RegistryNotFoundError):  # no longer stored: named as a span
                kind = get_segment(database, str(item["segment_id"])).label or kind
        key = (robots[log_id], kind)
        counts[key] = counts.get(key, 0) + 1
        labels.append(f"{key[0]} · {kind} {counts[key]}")
    return labels


def load_inputs(
    paths: Mapping[str, str], request: dict[str, Any], limits: DecodeLimits | None = None
) -> JobInputs:
    """Read, cut and compensate the demonstrations of a job ``request``.

    Parameters
    ----------
    paths
        The file of each log (:func:`log_paths`).
    request
        The job's request.
    limits
        How much an MCAP log may decompress to.

    Raises
    ------
    pipeline.errors.PipelineError
        If a log cannot be read (``LogTooLargeError`` past ``limits``), or a span or the
        compensation fails.
    """
    tool_fields = request.get("tool")
    tool = ToolModel.model_validate(tool_fields) if tool_fields else None
    logs: dict[str, Demonstration] = {}
    demonstrations: list[Demonstration] = []
    warnings: list[str] = []
    sources: list[dict[str, Any]] = []
    for item in request.get("demonstrations", []):
        log_id = str(item["log_id"])
        if log_id not in logs:
            loaded = read_demonstration(paths[log_id], limits=limits)
            warnings.extend(f"log {log_id}: {message}" for message in loaded.warnings)
            logs[log_id] = loaded.demonstration
        name = _describe(item)
        named = logs[log_id].model_copy(update={"source": name})
        demo = compensate(cut(named, item.get("start_ns"), item.get("end_ns")), tool)
        demonstrations.append(demo)
        sources.append(
            {
                "log_id": log_id,
                "segment_id": item.get("segment_id"),
                "start_ns": item.get("start_ns"),
                "end_ns": item.get("end_ns"),
                "source": name,
            }
        )
    return JobInputs(demonstrations, warnings, sources)


__all__ = ["JobInputs", "compensate", "cut", "demonstration_labels", "load_inputs", "log_paths"]
