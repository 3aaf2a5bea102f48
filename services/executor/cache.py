"""The executor's disk cache of pulled primitive versions (and where its outbox lives).

Layout of the cache directory (``--cache-dir``, ``CPRIM_CACHE_DIR``, by default
``~/.cache/cprim/primitives``):

- ``<name>/<n>.json``: version ``n`` of primitive ``<name>`` (a numbered version never
  changes, so a cached one is used without asking the API);
- ``<name>/@<alias>.json``: the version the alias named when it was last pulled (it is
  revalidated with ``If-None-Match`` every time the API can be reached);
- ``_outbox/``, ``_rejected/``: execution reports not yet delivered, and those the API
  refused (:mod:`services.executor.reports`). Primitive names start with a letter or a
  digit, so these never clash with one.

Each entry is one JSON object ``{"ref", "name", "version", "etag", "fetched_at",
"record"}``, written atomically (a temporary file in the same directory, flushed and
renamed over the old one). An entry is validated every time it is read: one that is not
JSON, lacks a key, holds a record of a major version this executor does not know, or one
that fails its version's schema (:func:`~schemas.primitive_v2.parse_record`; e.g. a
hand-edited axis no longer orthogonal to the direction) is refused with one line naming the
file and the field, before anything moves. Entries hold version-1 and version-2 records
alike, as the API served them.
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from pydantic import ValidationError
from pydantic_core import ErrorDetails

from cprim.schemas.primitive_v2 import (
    AnyRecord,
    UnknownRecordVersionError,
    parse_record,
    record_major_version,
)
from cprim.services.executor.errors import InvalidRecordError
from cprim.services.executor.refs import PrimitiveRef

#: Subdirectories of the cache directory for reports.
OUTBOX_DIR = "_outbox"
REJECTED_DIR = "_rejected"


def default_cache_dir() -> Path:
    """``~/.cache/cprim/primitives``."""
    return Path.home() / ".cache" / "cprim" / "primitives"


def write_json_atomic(path: Path, data: Any) -> None:
    """Write ``data`` as JSON to ``path`` atomically (temporary file, fsync, rename)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(handle, "w", encoding="utf-8") as stream:
            json.dump(data, stream, indent=1)
            stream.flush()
            os.fsync(stream.fileno())
        Path(temporary).replace(path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


@dataclass(frozen=True)
class CacheEntry:
    """A cached version.

    Attributes
    ----------
    path
        The entry's file.
    name, version, etag
        The version's identity as the API named it (``Cprim-Primitive``, ``Cprim-Version``,
        ``ETag``).
    fetched_at
        When it was pulled (ISO 8601, UTC).
    record
        The validated primitive record (version 1 or 2).
    """

    path: Path
    name: str
    version: int
    etag: str
    fetched_at: str
    record: AnyRecord


def _field(error: ErrorDetails) -> str:
    return ".".join(["record", *(str(part) for part in error["loc"])])


class PrimitiveCache:
    """The cache directory (see the module docstring).

    Parameters
    ----------
    root
        The cache directory; created when the first entry is stored.
    """

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root).expanduser()

    def path(self, ref: PrimitiveRef) -> Path:
        """The file of ``ref``'s entry."""
        leaf = f"{ref.version}.json" if ref.version is not None else f"@{ref.alias}.json"
        return self.root / ref.name / leaf

    def load(self, ref: PrimitiveRef) -> CacheEntry | None:
        """The entry of ``ref``, or ``None`` if there is none.

        Raises
        ------
        InvalidRecordError
            If the entry exists but is not a valid one (the message names the file and the
            field).
        """
        path = self.path(ref)
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            return None
        except (OSError, UnicodeDecodeError) as exc:
            raise InvalidRecordError(f"cached {ref} in {path}: cannot read it ({exc})") from None
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InvalidRecordError(
                f"cached {ref} in {path}: not JSON ({exc}); delete it to pull again"
            ) from None
        keys = ("name", "version", "etag", "record")
        missing = [key for key in keys if not isinstance(data, dict) or key not in data]
        if missing:
            raise InvalidRecordError(
                f"cached {ref} in {path}: not a cache entry (missing {', '.join(missing)}); "
                "delete it to pull again"
            )
        if not isinstance(data["record"], dict):
            raise InvalidRecordError(
                f"cached {ref} in {path}: its record is not a JSON object; delete it to pull again"
            )
        try:
            record_major_version(data["record"])
        except UnknownRecordVersionError as exc:
            raise InvalidRecordError(
                f"cached {ref} in {path}: {exc}; delete it to pull again"
            ) from None
        try:
            record = parse_record(data["record"])
        except ValidationError as exc:
            error = exc.errors()[0]
            message = str(error["msg"]).removeprefix("Value error, ")
            raise InvalidRecordError(
                f"cached {ref} in {path}: not a valid primitive record: {_field(error)}: "
                f"{message}; delete it to pull again"
            ) from None
        version = data["version"]
        if not isinstance(version, int) or (ref.version is not None and version != ref.version):
            raise InvalidRecordError(
                f"cached {ref} in {path}: version {version!r} is not {ref.version or 'a number'}"
            )
        return CacheEntry(
            path, str(data["name"]), version, str(data["etag"]), str(data.get("fetched_at")), record
        )

    def store(
        self, ref: PrimitiveRef, *, name: str, version: int, etag: str, record: AnyRecord
    ) -> CacheEntry:
        """Write the entry of ``ref`` (atomically) and return it."""
        fetched_at = datetime.now(UTC).isoformat(timespec="seconds")
        path = self.path(ref)
        write_json_atomic(
            path,
            {
                "ref": str(ref),
                "name": name,
                "version": version,
                "etag": etag,
                "fetched_at": fetched_at,
                "record": record.model_dump(mode="json"),
            },
        )
        return CacheEntry(path, name, version, etag, fetched_at, record)

    @property
    def outbox(self) -> Path:
        """Reports waiting to be delivered."""
        return self.root / OUTBOX_DIR

    @property
    def rejected(self) -> Path:
        """Reports the API refused, with the reason."""
        return self.root / REJECTED_DIR


__all__ = [
    "OUTBOX_DIR",
    "REJECTED_DIR",
    "CacheEntry",
    "PrimitiveCache",
    "default_cache_dir",
    "write_json_atomic",
]
