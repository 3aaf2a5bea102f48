"""``POST /logs``: receive an MCAP file, check it is a demonstration log, store, catalogue.

The body is a multipart form with the file in field ``file``, or the raw file
(``application/octet-stream``). It is streamed to ``<data_dir>/uploads/.incoming/`` while
counted and hashed: a ``Content-Length`` over the limit is refused before reading, and a
body that grows past it is cut off, both with 413. Then:

1. it must start with the MCAP magic bytes (else 400 "not an MCAP file");
2. its records are read front to back, one at a time, with bounded decompression
   (:func:`pipeline.logs.mcap_stream.iter_records`: a chunk declaring more than
   ``CPRIM_MAX_CHUNK_BYTES``, or a file more than ``CPRIM_MAX_DECOMPRESSED_BYTES``, is
   refused with 413 naming the limit before it is decompressed; a file cut short by a
   crash gives its complete records) for the topics, counts, span and the ``cprim``
   metadata record that names the robot;
3. ``pipeline.logs.read_recording`` must make a demonstration of it (wrench and pose
   channels), and reads its teach events (else 400 with the reader's reason), under the
   same limits;
4. the robot (``?robot=``, else the file's metadata, else ``upload``) must be a robot name
   (:mod:`schemas.robot`); the file is moved to ``<data_dir>/uploads/<robot dir>/<id>.mcap``
   and registered in the catalog (status ``closed``, with its teach events). A full disk
   is 507 and leaves nothing behind.
"""

from __future__ import annotations

import hashlib
import shutil
import struct
import uuid
from collections import Counter
from collections.abc import AsyncGenerator
from dataclasses import dataclass, field
from pathlib import Path

from fastapi import Request
from mcap.exceptions import McapError
from mcap.records import Channel, Message, Metadata, Schema
from starlette.datastructures import UploadFile
from starlette.formparsers import MultiPartException, MultiPartParser

from cprim.pipeline.errors import LogReadError, LogTooLargeError
from cprim.pipeline.logs.mcap_stream import DecodeLimits, iter_records
from cprim.schemas.robot import robot_dirname, robot_name_problem
from cprim.services.api.errors import UploadError, UploadTooLargeError
from cprim.services.limits import LIMIT_VARIABLES
from cprim.services.registry.catalog import Catalog, LogRecord, TeachEvent
from cprim.services.registry.database import is_disk_full
from cprim.services.registry.errors import StorageFullError

#: The first bytes of every MCAP file.
MCAP_MAGIC = b"\x89MCAP0\r\n"
#: Media types accepted as a raw MCAP body.
RAW_TYPES = ("application/octet-stream", "application/x-mcap", "application/mcap")
_COPY_CHUNK = 1024 * 1024


@dataclass(frozen=True)
class McapSummary:
    """What the records of an MCAP file say: topic -> type, topic -> count, log-time span."""

    topics: dict[str, str] = field(default_factory=dict)
    message_counts: dict[str, int] = field(default_factory=dict)
    start_ns: int | None = None
    end_ns: int | None = None
    robot: str | None = None


def _too_large(limit: int) -> UploadTooLargeError:
    return UploadTooLargeError(
        f"the upload is larger than the limit of {limit} bytes (CPRIM_MAX_UPLOAD_BYTES)"
    )


def decoded_too_large(exc: LogTooLargeError, name: str, path: Path) -> UploadTooLargeError:
    """The 413 of an upload that decompresses past a limit, naming the setting."""
    message = " ".join(str(exc).replace(str(path), name).split())
    variable = LIMIT_VARIABLES.get(exc.limit, exc.limit)
    return UploadTooLargeError(f"{message}; the server's limit is {variable}")


def _storage_full(exc: OSError) -> StorageFullError | OSError:
    if is_disk_full(exc):
        return StorageFullError(f"the data directory's disk is full ({exc.strerror})")
    return exc


async def _limited(request: Request, limit: int) -> AsyncGenerator[bytes, None]:
    received = 0
    async for chunk in request.stream():
        received += len(chunk)
        if received > limit:
            raise _too_large(limit)
        yield chunk


async def receive(request: Request, incoming: Path, limit: int) -> tuple[Path, str, str]:
    """Stream the request's file to ``incoming/<random>/upload.mcap``.

    Returns
    -------
    path, sha256, name
        Where it is, its hash, and the client's file name (for messages).

    Raises
    ------
    UploadError
        Wrong media type, no ``file`` field, an empty body; ``UploadTooLargeError`` past
        ``limit`` bytes.
    """
    declared = request.headers.get("content-length", "")
    if declared.isdigit() and int(declared) > limit:
        raise _too_large(limit)
    media_type = request.headers.get("content-type", "").split(";")[0].strip().lower()
    folder = incoming / uuid.uuid4().hex
    path = folder / "upload.mcap"
    try:
        folder.mkdir(parents=True)
        digest, name = await _write(request, media_type, path, limit)
    except OSError as exc:
        shutil.rmtree(folder, ignore_errors=True)
        raise _storage_full(exc) from None
    except BaseException:
        shutil.rmtree(folder, ignore_errors=True)
        raise
    return path, digest, name


async def _write(request: Request, media_type: str, path: Path, limit: int) -> tuple[str, str]:
    digest = hashlib.sha256()
    if media_type == "multipart/form-data":
        parser = MultiPartParser(request.headers, _limited(request, limit), max_files=1)
        try:
            form = await parser.parse()
        except MultiPartException as exc:
            raise UploadError(f"malformed multipart body: {exc.message}") from None
        item = form.get("file")
        if not isinstance(item, UploadFile):
            raise UploadError("the multipart body has no file in field 'file'")
        name = item.filename or "upload.mcap"
        with path.open("wb") as out:
            while chunk := await item.read(_COPY_CHUNK):
                digest.update(chunk)
                out.write(chunk)
        await form.close()
    elif media_type in RAW_TYPES or not media_type:
        name = "upload.mcap"
        with path.open("wb") as out:
            async for chunk in _limited(request, limit):
                digest.update(chunk)
                out.write(chunk)
    else:
        raise UploadError(
            f"unsupported content type {media_type!r}: send multipart/form-data with the file "
            "in field 'file', or the file as application/octet-stream",
            code="unsupported_media_type",
        )
    if path.stat().st_size == 0:
        raise UploadError("the upload is empty")
    return digest.hexdigest(), name


def summarise(path: Path, name: str, limits: DecodeLimits) -> McapSummary:
    """Topics, counts, span and robot of an MCAP file, read front to back, record by record.

    Raises
    ------
    UploadError
        If it is not MCAP, or not one complete record can be read;
        ``UploadTooLargeError`` if it decompresses past ``limits``.
    """
    with path.open("rb") as stream:
        if stream.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
            raise UploadError(
                f"{name}: not an MCAP file (it does not start with the MCAP magic bytes)",
                code="not_mcap",
            )
        stream.seek(0)
        size = path.stat().st_size
        schemas: dict[int, str] = {}
        channels: dict[int, tuple[str, int]] = {}
        counts: Counter[str] = Counter()
        start = end = None
        robot = None
        try:
            for record in iter_records(stream, size, name, limits):
                if isinstance(record, Schema):
                    schemas[record.id] = record.name
                elif isinstance(record, Channel):
                    channels[record.id] = (record.topic, record.schema_id)
                elif isinstance(record, Message) and record.channel_id in channels:
                    counts[channels[record.channel_id][0]] += 1
                    start = record.log_time if start is None else min(start, record.log_time)
                    end = record.log_time if end is None else max(end, record.log_time)
                elif isinstance(record, Metadata) and record.name == "cprim":
                    robot = record.metadata.get("robot") or robot
        except LogTooLargeError as exc:
            raise decoded_too_large(exc, name, path) from None
        except (McapError, struct.error, EOFError, ValueError, LogReadError) as exc:
            if not channels:
                raise UploadError(
                    f"{name}: not a readable MCAP file ({exc})", code="not_mcap"
                ) from None
    topics = {topic: schemas.get(schema_id, "") for topic, schema_id in channels.values()}
    return McapSummary(topics, dict(counts), start, end, robot)


def read_events(path: Path, name: str, limits: DecodeLimits) -> list[TeachEvent]:
    """The teach events of a log that must make a demonstration.

    Raises
    ------
    UploadError
        With the reader's reason if it does not (no wrench or pose channel, bad data);
        ``UploadTooLargeError`` if it decompresses past ``limits``.
    """
    from cprim.pipeline.errors import PipelineError  # noqa: PLC0415 - the numeric stack on demand
    from cprim.pipeline.logs import read_recording  # noqa: PLC0415

    try:
        recording = read_recording(path, limits=limits)
    except LogTooLargeError as exc:
        raise decoded_too_large(exc, name, path) from None
    except PipelineError as exc:
        message = " ".join(str(exc).replace(str(path), name).split())
        raise UploadError(f"not a demonstration log: {message}") from None
    return [TeachEvent(e.t_ns, str(e.event), e.label) for e in recording.events]


def upload_robot(query: str | None, summary: McapSummary) -> str:
    """The robot of an upload: ``?robot=`` (checked by the route), else the file's metadata.

    Raises
    ------
    UploadError
        If the file's ``cprim`` metadata names an invalid robot (:mod:`schemas.robot`).
    """
    if query:
        return query
    if summary.robot is None:
        return "upload"
    problem = robot_name_problem(summary.robot)
    if problem is not None:
        raise UploadError(
            f"the file's cprim metadata names an {problem.removeprefix('invalid ')}; "
            "name the robot with ?robot=",
            code="invalid_robot",
        )
    return summary.robot


def store(
    catalog: Catalog,
    uploads: Path,
    path: Path,
    *,
    sha256: str,
    robot: str,
    summary: McapSummary,
    events: list[TeachEvent],
) -> LogRecord:
    """Move a checked upload into place and register it; return its catalog record."""
    log_id = str(uuid.uuid4())
    target = uploads / robot_dirname(robot) / f"{log_id}.mcap"
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.move(path, target)
    except OSError as exc:
        target.unlink(missing_ok=True)
        raise _storage_full(exc) from None
    try:
        catalog.register(
            robot=robot,
            path=target,
            status="closed",
            log_id=log_id,
            topics=summary.topics,
            message_counts=summary.message_counts,
            start_ns=summary.start_ns,
            end_ns=summary.end_ns,
            sha256=sha256,
            size_bytes=target.stat().st_size,
        )
        if events:
            catalog.add_teach_events(log_id, events)
    except BaseException:
        target.unlink(missing_ok=True)
        raise
    return catalog.get(log_id)


__all__ = [
    "MCAP_MAGIC",
    "McapSummary",
    "decoded_too_large",
    "read_events",
    "receive",
    "store",
    "summarise",
    "upload_robot",
]
