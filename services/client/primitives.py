"""``client.primitives``: learn versions, list primitives, pull records, aliases, figures.

A version's body is the record itself, of its own version: parsed with
:func:`schemas.primitive_v2.parse_record`, a :class:`~schemas.primitive.PrimitiveRecord`
(version 1) or a :class:`~schemas.primitive_v2.PrimitiveRecordV2` (version 2); a major
version this client does not know is an :class:`~.errors.UnsupportedRecordError`. Its identity
comes in headers (``Cprim-Primitive``, ``Cprim-Version``, ``ETag``, ...), so a pulled
version is a :class:`VersionRecord`. :meth:`Primitives.fetch` sends ``If-None-Match`` with
the ETag of a copy the caller has, and answers :class:`NotModified` when it is current.
"""

from __future__ import annotations

import builtins
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from datetime import datetime
from typing import Any
from urllib.parse import quote

import httpx
from pydantic import ValidationError

from cprim.schemas.api import (
    AliasView,
    DemonstrationRef,
    JobView,
    LogView,
    PrimitiveList,
    PrimitiveView,
    SegmentView,
    VersionView,
)
from cprim.schemas.params import LearningParams
from cprim.schemas.primitive_v2 import AnyRecord, UnknownRecordVersionError, parse_record
from cprim.schemas.rotation import RotationParams
from cprim.schemas.tool import ToolModel
from cprim.services.client.errors import (
    InvalidResponseError,
    LearningFailedError,
    UnsupportedRecordError,
    validation_problem,
)
from cprim.services.client.runs import Jobs
from cprim.services.client.transport import Transport

#: What :meth:`Primitives.learn` takes as a demonstration: a reference, or a segment or a
#: whole log as listed by ``client.logs``.
Demonstration = DemonstrationRef | SegmentView | LogView
#: The longest ``?wait=`` the API takes, seconds.
MAX_WAIT_S = 3600.0


@dataclass(frozen=True)
class VersionRecord:
    """A version as pulled: its record and its identity.

    Attributes
    ----------
    name, number
        The primitive and the version number.
    etag
        The ETag of the body (send it back to :meth:`Primitives.fetch`).
    record
        The validated record, of its own version (1 or 2).
    body
        The body exactly as the API sent it (``cprim learn --json``'s form).
    job_id, created_at
        The job that learned it and when (``None`` if the API did not say).
    """

    name: str
    number: int
    etag: str
    record: AnyRecord
    body: bytes
    job_id: str | None = None
    created_at: datetime | None = None


@dataclass(frozen=True)
class _Rotation:
    """The version-2 choices of a learning request (only those given are sent)."""

    reference_point_m: Sequence[float] | None = None
    rotation_params: RotationParams | None = None
    translation_only: bool = False

    def body(self) -> dict[str, Any]:
        fields: dict[str, Any] = {}
        if self.reference_point_m is not None:
            fields["reference_point_m"] = [float(v) for v in self.reference_point_m]
        if self.rotation_params is not None:
            fields["rotation_params"] = self.rotation_params.model_dump(
                mode="json", exclude_unset=True
            )
        if self.translation_only:
            fields["translation_only"] = True
        return fields


@dataclass(frozen=True)
class NotModified:
    """304: the copy with ``etag`` is current; ``number`` is the version now named."""

    name: str
    number: int | None
    etag: str


def _reference(item: Demonstration) -> dict[str, Any]:
    if isinstance(item, SegmentView):
        return {"segment_id": item.id}
    if isinstance(item, LogView):
        return {"log_id": item.id}
    return item.model_dump(mode="json", exclude_none=True)


def _name(name: str) -> str:
    return quote(name, safe="")


def _record(response: httpx.Response) -> AnyRecord:
    """A version's body as the record of its own version (module docstring)."""
    method, path = response.request.method, response.request.url.path
    try:
        return parse_record(response.content)
    except UnknownRecordVersionError as exc:
        raise UnsupportedRecordError(method, path, str(exc)) from None
    except ValidationError as exc:
        detail = f"is not a {exc.title}: {validation_problem(exc)}"
        raise InvalidResponseError(method, path, detail) from None
    except ValueError as exc:  # not JSON, or not an object
        raise InvalidResponseError(method, path, f"is not a primitive record: {exc}") from None


class Primitives:
    """The ``/primitives`` routes.

    Reading takes ``primitives:read``, learning ``primitives:write``, aliases ``admin``.
    """

    def __init__(self, transport: Transport, jobs: Jobs) -> None:
        self._transport = transport
        self._jobs = jobs

    # ------------------------------------------------------------------ learn
    def _request(
        self,
        name: str,
        demonstrations: Sequence[Demonstration],
        params: LearningParams | None,
        tool: ToolModel | None,
        rotation: _Rotation | None = None,
    ) -> dict[str, Any]:
        body: dict[str, Any] = {
            "name": name,
            "demonstrations": list(map(_reference, demonstrations)),
        }
        if params is not None:  # only what was set: the API fills in the rest, as cprim learn
            body["params"] = params.model_dump(mode="json", exclude_unset=True)
        if tool is not None:
            body["tool"] = tool.model_dump(mode="json")
        if rotation is not None:
            body.update(rotation.body())
        return body

    def submit(
        self,
        name: str,
        demonstrations: Sequence[Demonstration],
        *,
        params: LearningParams | None = None,
        tool: ToolModel | None = None,
        reference_point_m: Sequence[float] | None = None,
        rotation_params: RotationParams | None = None,
        translation_only: bool = False,
    ) -> JobView:
        """``POST /primitives``: queue learning a new version of ``name``; the job.

        Parameters
        ----------
        name
            The primitive (``^[a-z0-9][a-z0-9._-]{0,63}$``).
        demonstrations
            1 to 100: :class:`~schemas.api.DemonstrationRef` (a log, a span of one, a
            segment), or segments and logs as ``client.logs`` lists them.
        params
            Learning parameters; only those set are sent (the API's defaults for the rest).
        tool
            Compensate raw logs with this tool model.
        reference_point_m, rotation_params
            Version 2 (data with orientation and torque): the centre of compliance in the
            tool frame (m) and the rotational thresholds; the API's defaults if not given.
        translation_only
            Learn version 1 whatever the data carries.

        Raises
        ------
        NotFoundError, ConflictError, InvalidRequestError
            An unknown log or segment, a log still recording, an invalid request; ``field``
            names the demonstration (``demonstrations[1].segment_id``).
        """
        rotation = _Rotation(reference_point_m, rotation_params, translation_only)
        body = self._request(name, demonstrations, params, tool, rotation)
        return self._transport.send("POST", "/primitives", JobView, json=body)

    def learn(
        self,
        name: str,
        demonstrations: Sequence[Demonstration],
        *,
        params: LearningParams | None = None,
        tool: ToolModel | None = None,
        reference_point_m: Sequence[float] | None = None,
        rotation_params: RotationParams | None = None,
        translation_only: bool = False,
        wait_s: float = 300.0,
        on_change: Callable[[JobView], None] | None = None,
    ) -> VersionRecord:
        """Learn a new version of ``name`` and wait for it (as :meth:`submit`).

        The API holds the request up to its ``max_wait_s``; past it, the job is polled
        (:meth:`~services.client.runs.Jobs.wait`, calling ``on_change``) until ``wait_s``.

        Raises
        ------
        LearningFailedError
            If the job failed (``code``: the pipeline's reason).
        JobTimeoutError
            If it is still queued or running after ``wait_s``.
        """
        rotation = _Rotation(reference_point_m, rotation_params, translation_only)
        body = self._request(name, demonstrations, params, tool, rotation)
        deadline_s = time.monotonic() + wait_s
        response = self._transport.request(
            "POST",
            "/primitives",
            params={"wait": min(wait_s, MAX_WAIT_S)},
            json=body,
            timeout_s=wait_s + self._transport.timeout_s,
        )
        if response.status_code == 201:
            return self._version(response, name)
        job = self._transport.model(response, JobView)
        left_s = max(deadline_s - time.monotonic(), 0.0)
        job = self._jobs.wait(job.id, timeout_s=left_s, on_change=on_change)
        if job.state == "failed" or job.version is None:
            code = job.error.code if job.error else "learning_failed"
            reason = job.error.message if job.error else "no version"
            message = f"learning failed (job {job.id}): {reason}"
            raise LearningFailedError(code, message, job.id, "POST", "/primitives")
        return self.version(job.name, job.version)

    # ------------------------------------------------------------------- read
    def list(self, *, limit: int | None = None) -> PrimitiveList:
        """``GET /primitives``: every primitive with its latest version number."""
        query = {} if limit is None else {"limit": limit}
        return self._transport.get("/primitives", PrimitiveList, params=query)

    def get(self, name: str) -> PrimitiveView:
        """``GET /primitives/{name}``: a primitive, its aliases and its versions' metadata."""
        return self._transport.get(f"/primitives/{_name(name)}", PrimitiveView)

    def versions(self, name: str) -> builtins.list[VersionView]:
        """The versions of ``name``, oldest first (from :meth:`get`)."""
        return self.get(name).versions

    def fetch(
        self,
        name: str,
        *,
        alias: str | None = None,
        version: int | None = None,
        etag: str | None = None,
    ) -> VersionRecord | NotModified:
        """A version's record by ``alias`` (default ``latest``) or ``version`` number.

        With ``etag`` (of a copy the caller has) the API answers 304 if it is current:
        :class:`NotModified`, with the number the reference names now.

        Raises
        ------
        NotFoundError
            An unknown primitive, version or alias (the message names it).
        InvalidResponseError
            A body that is not a valid record, or no ``Cprim-Version``/``ETag`` header.
        """
        if version is not None and alias is not None:
            raise ValueError("give alias or version, not both")
        if version is not None:
            path = f"/primitives/{_name(name)}/versions/{version}"
        else:
            path = f"/primitives/{_name(name)}@{_name(alias or 'latest')}"
        headers = {"If-None-Match": etag} if etag else {}
        response = self._transport.request("GET", path, headers=headers)
        if response.status_code == 304 and etag:
            number = response.headers.get("cprim-version", "")
            return NotModified(
                response.headers.get("cprim-primitive", name),
                int(number) if number.isdigit() else None,
                response.headers.get("etag", etag),
            )
        return self._version(response, name)

    def version(self, name: str, number: int) -> VersionRecord:
        """``GET /primitives/{name}/versions/{n}``: a numbered version (never changes)."""
        pulled = self.fetch(name, version=number)
        assert isinstance(pulled, VersionRecord)  # no ETag sent, so never 304
        return pulled

    def by_alias(self, name: str, alias: str = "latest") -> VersionRecord:
        """``GET /primitives/{name}@{alias}``: the version an alias names now."""
        pulled = self.fetch(name, alias=alias)
        assert isinstance(pulled, VersionRecord)
        return pulled

    def _version(self, response: httpx.Response, name: str) -> VersionRecord:
        method, path = response.request.method, response.request.url.path
        number = response.headers.get("cprim-version", "")
        etag = response.headers.get("etag", "")
        if not number.isdigit() or not etag:
            raise InvalidResponseError(method, path, "has no Cprim-Version or ETag header")
        created = response.headers.get("cprim-created-at")
        return VersionRecord(
            name=response.headers.get("cprim-primitive", name),
            number=int(number),
            etag=etag,
            record=_record(response),
            body=response.content,
            job_id=response.headers.get("cprim-job") or None,
            created_at=datetime.fromisoformat(created) if created else None,
        )

    def figure(self, name: str, number: int) -> bytes:
        """``GET .../figure.png``: a version's learning figures, PNG bytes."""
        path = f"/primitives/{_name(name)}/versions/{number}/figure.png"
        response = self._transport.request("GET", path)
        if not response.content.startswith(b"\x89PNG"):
            raise InvalidResponseError("GET", path, "is not a PNG image")
        return response.content

    # ---------------------------------------------------------------- aliases
    def set_alias(self, name: str, alias: str, version: int) -> AliasView:
        """``PUT /primitives/{name}/aliases/{alias}``: point ``alias`` at ``version``."""
        path = f"/primitives/{_name(name)}/aliases/{_name(alias)}"
        return self._transport.send("PUT", path, AliasView, json={"version": version})

    def alias(self, name: str, alias: str) -> AliasView:
        """The version ``alias`` names now (:class:`NotFoundError` if it names none)."""
        pulled = self.by_alias(name, alias)
        return AliasView(name=pulled.name, alias=alias, version=pulled.number)

    def delete_alias(self, name: str, alias: str) -> None:
        """``DELETE /primitives/{name}/aliases/{alias}``: remove an alias."""
        self._transport.request("DELETE", f"/primitives/{_name(name)}/aliases/{_name(alias)}")


__all__ = ["Demonstration", "NotModified", "Primitives", "VersionRecord"]
