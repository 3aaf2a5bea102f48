"""``client.logs``: catalogued logs, uploading one, and the demonstrations found in them."""

from __future__ import annotations

import builtins
from pathlib import Path
from typing import Any
from urllib.parse import quote

from cprim.schemas.api import LogList, LogView, SegmentList, SegmentView
from cprim.services.client.transport import Transport

#: Log states a job may learn from (the API refuses the others with 409).
LEARNABLE = ("closed", "recovered")
#: The reason of a segment cut by a teach ``start`` and its ``stop``.
TEACH_EVENTS = "teach_events"


def _in_range(log: LogView, since_ns: int | None, until_ns: int | None) -> bool:
    # A log's range is its first and last message times; one without messages has none.
    if log.start_ns is None or log.end_ns is None:
        return since_ns is None and until_ns is None
    return (since_ns is None or log.end_ns >= since_ns) and (
        until_ns is None or log.start_ns <= until_ns
    )


class Logs:
    """The ``/logs`` routes (scope ``logs:read``; uploading takes ``logs:write``)."""

    def __init__(self, transport: Transport) -> None:
        self._transport = transport

    def list(
        self, *, robot: str | None = None, status: str | None = None, limit: int | None = None
    ) -> LogList:
        """``GET /logs``: the catalogued logs, oldest first.

        Parameters
        ----------
        robot
            Only this robot's.
        status
            Only logs in this state: ``recording``, ``closed``, ``recovered``, ``failed``.
        limit
            At most this many (the API's default: 1000).
        """
        params = {"robot": robot, "status": status, "limit": limit}
        query = {key: value for key, value in params.items() if value is not None}
        return self._transport.get("/logs", LogList, params=query)

    def get(self, log_id: str) -> LogView:
        """``GET /logs/{id}``: one log (:class:`~services.client.errors.NotFoundError`)."""
        return self._transport.get(f"/logs/{quote(log_id, safe='')}", LogView)

    def upload(self, path: str | Path, *, robot: str | None = None) -> LogView:
        """``POST /logs``: upload an MCAP file recorded on a robot (streamed from disk).

        Parameters
        ----------
        path
            The ``.mcap`` file.
        robot
            Its robot (default: the file's ``cprim`` metadata).

        Raises
        ------
        OSError
            If the file cannot be opened.
        BadRequestError, PayloadTooLargeError, InvalidRequestError
            If it is not an MCAP demonstration log, is too large, or names no valid robot.
        """
        source = Path(path)
        query: dict[str, Any] = {} if robot is None else {"robot": robot}
        with source.open("rb") as stream:
            files = {"file": (source.name, stream, "application/octet-stream")}
            response = self._transport.request("POST", "/logs", params=query, files=files)
        return self._transport.model(response, LogView)

    def segments(self, log_id: str) -> SegmentList:
        """``GET /logs/{id}/segments``: the demonstrations in a log (cut on first ask).

        Cut by the log's teach events if it has any, else where the tool moves and touches;
        a segment's ``id`` is a ``segment_id`` to learn from.
        """
        return self._transport.get(f"/logs/{quote(log_id, safe='')}/segments", SegmentList)

    def taught_segments(
        self,
        robot: str,
        *,
        since_ns: int | None = None,
        until_ns: int | None = None,
        label: str | None = None,
    ) -> builtins.list[SegmentView]:
        """The demonstrations a robot's teach events mark, in its finished logs.

        Parameters
        ----------
        robot
            The robot.
        since_ns, until_ns
            Only logs whose time range (first to last message, ns since the epoch) reaches
            into ``[since_ns, until_ns]``; either may be ``None``.
        label
            Only segments with this teach label.

        Returns
        -------
        list of SegmentView
            Between a teach ``start`` and its ``stop`` (discarded ones left out), of the
            ``closed`` and ``recovered`` logs, in the logs' time order.
        """
        logs = [
            log
            for log in self.list(robot=robot).logs
            if log.status in LEARNABLE and _in_range(log, since_ns, until_ns)
        ]
        logs.sort(key=lambda log: (log.start_ns or 0, log.created_at))
        return [
            segment
            for log in logs
            for segment in self.segments(log.id).segments
            if segment.reason == TEACH_EVENTS and (label is None or segment.label == label)
        ]


__all__ = ["LEARNABLE", "TEACH_EVENTS", "Logs"]
