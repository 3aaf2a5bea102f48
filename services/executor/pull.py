"""Pull a primitive version from the API, with ETags and the disk cache (:mod:`.cache`).

It asks through the typed client (:meth:`services.client.primitives.Primitives.fetch`);
the failures are put in the executor's words by :mod:`.api_errors`. :func:`pull` resolves
a reference (:mod:`.refs`):

- a numbered version (``funnel/3``) already in the cache is used without a request: it
  never changes;
- otherwise the API is asked, with ``If-None-Match: <cached ETag>`` when there is a cached
  copy: 304 keeps the copy (``revalidated``), 200 is validated as a
  :class:`~schemas.primitive.PrimitiveRecord` and stored (``pulled``; an alias's answer is
  also stored under its version number);
- the API unreachable (connection refused, timeout, 5xx): the cached copy with a warning
  (``offline``), or, without one, :class:`~services.executor.errors.ApiUnreachableError`
  (``cannot reach the API at http://...: connection refused, and no cached copy of
  funnel@latest in DIR``);
- 404 (unknown primitive, version or alias), 401/403 (the token), other 4xx:
  :class:`~services.executor.errors.ApiRefusedError` in one line; never falls back to the cache;
- a cached copy that fails validation: :class:`~services.executor.errors.InvalidRecordError` naming
  the file and the field (nothing has moved yet).

What runs is :attr:`PulledPrimitive.record`, a version-1 record
(:func:`~services.executor.records.runnable_record`: a version-2 record without rotation
runs as its translational record; one with rotation is refused, in one line);
:attr:`PulledPrimitive.served` is the record as served. With ``accept_6d=True`` (a caller
that runs the 6-D law: ``cprim execute`` on a robot over Zenoh) a version-2 record with a
rotational part is not refused: :attr:`PulledPrimitive.six_d` is it, ``record`` its
translational part, and :attr:`PulledPrimitive.runnable` what to run.

:func:`load_local` reads a record file instead (``cprim execute --record FILE``).
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from cprim.schemas import PrimitiveRecord
from cprim.schemas.primitive_v2 import AnyRecord, PrimitiveRecordV2
from cprim.services.client import Client
from cprim.services.client.errors import (
    ApiError,
    InvalidResponseError,
    ServerError,
    UnreachableError,
)
from cprim.services.client.primitives import NotModified
from cprim.services.executor.api_errors import DEFAULT_TIMEOUT_S, refused, unreachable
from cprim.services.executor.cache import CacheEntry, PrimitiveCache, default_cache_dir
from cprim.services.executor.errors import ApiUnreachableError, InvalidRecordError
from cprim.services.executor.records import read_record, runnable_record, validate_record
from cprim.services.executor.refs import PrimitiveRef, parse_ref

#: Where a pulled record came from.
Source = Literal["pulled", "revalidated", "cached", "offline", "file"]
Warn = Callable[[str], None]


def warn_on_stderr(message: str) -> None:
    """Print ``cprim: warning: <message>`` on stderr, in one line."""
    print(f"cprim: warning: {' '.join(message.split())}", file=sys.stderr)


@dataclass(frozen=True)
class PulledPrimitive:
    """A record ready to run, and where it came from.

    Attributes
    ----------
    record
        What the 3-D backends run: the validated record as version 1
        (:func:`~services.executor.records.runnable_record`).
    source
        ``pulled`` (200 from the API), ``revalidated`` (304: the cached copy is current),
        ``cached`` (a numbered version from the cache, no request), ``offline`` (the API
        unreachable: the cached copy), ``file`` (a local record file).
    path
        The cache entry's file, or the local record file.
    ref
        The reference asked for (``None`` for a local file).
    name, version, etag
        The version's identity (``None`` for a local file: nothing to report against).
    served
        The record as the API (or the file) has it, version 1 or 2 (``record`` when not
        given).
    six_d
        The version-2 record with a rotational part, when pulled with ``accept_6d``
        (``record`` is then its translational part, not to be run in its place).
    """

    record: PrimitiveRecord
    source: Source
    path: Path
    ref: PrimitiveRef | None = None
    name: str | None = None
    version: int | None = None
    etag: str | None = None
    served: AnyRecord | None = None
    six_d: PrimitiveRecordV2 | None = None

    @property
    def runnable(self) -> PrimitiveRecord | PrimitiveRecordV2:
        """What to run: :attr:`six_d` if there is one, else :attr:`record`."""
        return self.six_d if self.six_d is not None else self.record

    @property
    def from_cache(self) -> bool:
        """Whether the record came from the cache rather than from the API's body."""
        return self.source in ("revalidated", "cached", "offline")

    def describe(self) -> str:
        """E.g. ``funnel version 3 (funnel@latest, revalidated)``."""
        if self.version is None:
            return f"record {self.path} (local file)"
        return f"{self.name} version {self.version} ({self.ref}, {self.source})"


def _six_d(record: AnyRecord, accept_6d: bool) -> PrimitiveRecordV2 | None:
    if accept_6d and isinstance(record, PrimitiveRecordV2) and record.rotation is not None:
        return record
    return None


def _from_entry(
    ref: PrimitiveRef, entry: CacheEntry, source: Source, accept_6d: bool = False
) -> PulledPrimitive:
    six_d = _six_d(entry.record, accept_6d)
    where = f"{entry.name} version {entry.version} ({ref})"
    record = six_d.translational_record() if six_d else runnable_record(entry.record, where)
    return PulledPrimitive(
        record, source, entry.path, ref, entry.name, entry.version, entry.etag, entry.record, six_d
    )


def pull(
    ref: str | PrimitiveRef,
    api_url: str,
    *,
    token: str | None = None,
    cache_dir: str | Path | None = None,
    timeout_s: float = DEFAULT_TIMEOUT_S,
    warn: Warn = warn_on_stderr,
    accept_6d: bool = False,
) -> PulledPrimitive:
    """The record ``ref`` names, from the cache or the API (see the module docstring).

    Parameters
    ----------
    ref
        ``NAME``, ``NAME@ALIAS`` or ``NAME/VERSION`` (or a parsed reference).
    api_url
        The API's base URL.
    token
        Bearer token with the scope ``primitives:read``.
    cache_dir
        The cache directory (default :func:`~services.executor.cache.default_cache_dir`).
    timeout_s
        Timeout of the request, seconds.
    warn
        Called with the warning when the cached copy is used because the API is unreachable.
    accept_6d
        Do not refuse a version-2 record with a rotational part (module docstring).

    Raises
    ------
    InvalidArgumentError, InvalidRecordError, ApiUnreachableError, ApiRefusedError
        A bad reference; a cached copy or an answer that is not a valid record; the API
        unreachable without a cached copy; the API refused (404, token, 4xx).
    """
    ref = parse_ref(ref) if isinstance(ref, str) else ref
    cache = PrimitiveCache(cache_dir if cache_dir is not None else default_cache_dir())
    cached = cache.load(ref)
    if cached is not None and ref.immutable:
        return _from_entry(ref, cached, "cached", accept_6d)
    etag = cached.etag if cached is not None else None
    with Client(api_url, token, timeout_s=timeout_s) as client:
        try:
            answer = client.primitives.fetch(
                ref.name, alias=ref.alias, version=ref.version, etag=etag
            )
        except (UnreachableError, ServerError) as exc:
            error = unreachable(exc, client.url)
            if cached is None:
                raise ApiUnreachableError(
                    f"{error}, and no cached copy of {ref} in {cache.root}"
                ) from None
            warn(
                f"{error}: running the cached copy of {ref} (version {cached.version}, pulled "
                f"{cached.fetched_at}) from {cached.path}"
            )
            return _from_entry(ref, cached, "offline", accept_6d)
        except InvalidResponseError as exc:
            raise InvalidRecordError(
                f"the API's answer for {ref} ({api_url}) {exc.detail}"
            ) from None
        except ApiError as exc:
            raise refused(exc, f"pull {ref}", url=client.url, has_token=bool(token)) from None
    if isinstance(answer, NotModified):
        assert cached is not None  # a 304 answers the cached copy's ETag
        if answer.number is not None and answer.number != cached.version:  # alias moved
            cached = cache.store(
                ref, name=cached.name, version=answer.number, etag=cached.etag, record=cached.record
            )
        return _from_entry(ref, cached, "revalidated", accept_6d)
    name, number = answer.name, answer.number
    record = validate_record(json.loads(answer.body), f"the API's answer for {ref} ({api_url})")
    entry = cache.store(ref, name=name, version=number, etag=answer.etag, record=record)
    if not ref.immutable:
        cache.store(
            ref.numbered(number), name=name, version=number, etag=answer.etag, record=record
        )
    return _from_entry(ref, entry, "pulled", accept_6d)


def load_local(path: str | Path, *, accept_6d: bool = False) -> PulledPrimitive:
    """A local record file, validated (:func:`~services.executor.records.read_record`).

    ``accept_6d`` as :func:`pull`.
    """
    served = read_record(path)
    six_d = _six_d(served, accept_6d)
    record = six_d.translational_record() if six_d else runnable_record(served, str(path))
    return PulledPrimitive(record, "file", Path(path), served=served, six_d=six_d)


__all__ = ["PulledPrimitive", "Source", "load_local", "pull", "warn_on_stderr"]
