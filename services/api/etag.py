"""ETags and conditional GETs, and the in-memory cache of version bodies.

Every primitive GET sends an ``ETag`` and answers a matching ``If-None-Match`` with 304 and
no body. A version's ETag is the hash of its body, stored with the version; other resources
(lists, summaries, figures) get the hash of the bytes about to be sent.

Versions are immutable, so :class:`BodyCache` keeps each serialised body and its ETag by
version id for the life of the process (bounded, least recently used out); the hot path
``GET /primitives/{name}@latest`` costs one indexed query (the alias) and a dict lookup.
"""

from __future__ import annotations

import hashlib
import threading
from collections import OrderedDict
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from fastapi import Request, Response

#: Bodies kept by :class:`BodyCache` (a record is a few kB).
DEFAULT_CACHE_ENTRIES = 4096


def etag_of(data: bytes) -> str:
    """A strong ETag for ``data``: the quoted first 32 hex digits of its SHA-256."""
    return '"' + hashlib.sha256(data).hexdigest()[:32] + '"'


def _opaque(tag: str) -> str:
    tag = tag.strip()
    return tag[2:] if tag.startswith("W/") else tag


def matches(if_none_match: str | None, etag: str) -> bool:
    """Whether an ``If-None-Match`` header matches ``etag`` (weak comparison, RFC 9110)."""
    if not if_none_match:
        return False
    if if_none_match.strip() == "*":
        return True
    wanted = _opaque(etag)
    return any(_opaque(tag) == wanted for tag in if_none_match.split(","))


def encode_headers(headers: Mapping[str, str]) -> list[tuple[bytes, bytes]]:
    """Header lines as ASGI wants them: lower-case latin-1 names and values."""
    return [
        (name.lower().encode("latin-1"), value.encode("latin-1")) for name, value in headers.items()
    ]


def conditional(
    request: Request,
    body: bytes,
    media_type: str,
    *,
    etag: str | None = None,
    headers: Mapping[str, str] | None = None,
) -> Response:
    """``body`` with its ETag, or 304 if the client has it already."""
    tag = etag or etag_of(body)
    all_headers = {"ETag": tag, **(headers or {})}
    if matches(request.headers.get("if-none-match"), tag):
        return Response(status_code=304, headers=all_headers)
    return Response(content=body, media_type=media_type, headers=all_headers)


@dataclass(frozen=True)
class CachedBody:
    """A version's body as sent, its ETag, and its other response headers, encoded once.

    ``raw_headers`` maps a ``Cache-Control`` value to the header lines (lower-case names,
    latin-1 bytes, ``ETag`` included) sent with it.
    """

    body: bytes
    etag: str
    raw_headers: dict[str, list[tuple[bytes, bytes]]]


class BodyCache:
    """Version id -> :class:`CachedBody`, least recently used out; thread-safe."""

    def __init__(self, max_entries: int = DEFAULT_CACHE_ENTRIES) -> None:
        self._entries: OrderedDict[int, CachedBody] = OrderedDict()
        self._lock = threading.Lock()
        self._max_entries = max_entries
        self.hits = 0
        self.misses = 0

    def get(self, version_id: int, load: Callable[[], CachedBody]) -> CachedBody:
        """The body of ``version_id``, made by ``load`` on a miss."""
        with self._lock:
            cached = self._entries.get(version_id)
            if cached is not None:
                self._entries.move_to_end(version_id)
                self.hits += 1
                return cached
            self.misses += 1
        cached = load()
        with self._lock:
            self._entries[version_id] = cached
            while len(self._entries) > self._max_entries:
                self._entries.popitem(last=False)
        return cached

    def __len__(self) -> int:
        with self._lock:
            return len(self._entries)


__all__ = ["BodyCache", "CachedBody", "conditional", "encode_headers", "etag_of", "matches"]
