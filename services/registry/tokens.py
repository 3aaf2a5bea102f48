"""API bearer tokens with scopes, stored as SHA-256 hashes.

A token is ``cprim_`` + 32 random bytes (URL-safe base64), shown once when made. The table
holds ``sha256(token)`` only; a token is looked up by its hash (an equality lookup on a
unique index: the hash, not the secret, is what the database compares) and the stored hash
is then compared to the computed one with :func:`hmac.compare_digest`.

Scopes: ``primitives:read`` (robots: pull primitives, report executions),
``primitives:write`` (teachers and pipelines: submit jobs, read jobs and logs),
``logs:read``, ``logs:write`` (upload logs), ``admin`` (aliases, tokens; implies every
scope). :func:`granted` expands what a token's scopes imply.
"""

from __future__ import annotations

import hashlib
import hmac
import secrets
import uuid
from collections.abc import Iterable
from dataclasses import dataclass
from datetime import datetime
from typing import Any, cast

from sqlalchemy import Table, select, update
from sqlalchemy.exc import IntegrityError

from cprim.services.errors import ConfigError
from cprim.services.registry.database import Database, aware
from cprim.services.registry.errors import RegistryNotFoundError
from cprim.services.registry.models import utc_now
from cprim.services.registry.primitives import TokenRow

_T = cast("Table", TokenRow.__table__)
#: Every scope a token may hold.
SCOPES = ("primitives:read", "primitives:write", "logs:read", "logs:write", "admin")
#: What each scope implies besides itself.
IMPLIED: dict[str, frozenset[str]] = {
    "primitives:read": frozenset(),
    "primitives:write": frozenset({"primitives:read", "logs:read"}),
    "logs:read": frozenset(),
    "logs:write": frozenset({"logs:read"}),
    "admin": frozenset(SCOPES),
}
#: Prefix of generated tokens (makes a leaked token easy to recognise and scan for).
TOKEN_PREFIX = "cprim_"  # noqa: S105 - a prefix, not a secret
#: Shortest token accepted from an operator (``CPRIM_ADMIN_TOKEN``), characters.
MIN_TOKEN_LENGTH = 16
#: Fewest different characters in an operator's token (refuses ``aaaa...``, ``1234...``).
MIN_TOKEN_DISTINCT = 8
#: The label of the token made from ``CPRIM_ADMIN_TOKEN`` (reserved: ``POST /tokens``
#: cannot use it), so that a new value can replace the old one.
BOOTSTRAP_LABEL = "CPRIM_ADMIN_TOKEN"


@dataclass(frozen=True)
class TokenInfo:
    """A stored token, without its secret: ``id`` is public, for listing and revoking."""

    id: str
    scopes: tuple[str, ...]
    label: str
    created_at: datetime
    revoked_at: datetime | None = None
    robot: str | None = None


def token_hash(token: str) -> str:
    """The SHA-256 (hex) that is stored for ``token``."""
    return hashlib.sha256(token.encode("utf-8")).hexdigest()


def check_scopes(scopes: Iterable[str]) -> tuple[str, ...]:
    """``scopes`` sorted and de-duplicated. Raises :class:`ConfigError` naming an unknown one."""
    chosen = sorted(set(scopes))
    if not chosen:
        raise ConfigError(f"a token needs at least one scope, of: {', '.join(SCOPES)}")
    unknown = [scope for scope in chosen if scope not in SCOPES]
    if unknown:
        raise ConfigError(f"unknown scope {unknown[0]!r}; scopes are {', '.join(SCOPES)}")
    return tuple(chosen)


def granted(scopes: Iterable[str]) -> frozenset[str]:
    """Every scope that ``scopes`` grant, implications included."""
    result: set[str] = set()
    for scope in scopes:
        result |= {scope, *IMPLIED.get(scope, frozenset())}
    return frozenset(result)


def _info(row: Any) -> TokenInfo:
    return TokenInfo(
        id=row.id,
        scopes=tuple(row.scopes),
        label=row.label,
        created_at=aware(row.created_at) or utc_now(),
        revoked_at=aware(row.revoked_at),
        robot=row.robot,
    )


def _insert(
    database: Database, token: str, scopes: tuple[str, ...], label: str, robot: str | None
) -> TokenInfo:
    info = TokenInfo(
        id=uuid.uuid4().hex[:12], scopes=scopes, label=label, created_at=utc_now(), robot=robot
    )
    with database.write() as connection:
        connection.execute(
            _T.insert().values(
                id=info.id,
                token_sha256=token_hash(token),
                scopes=list(scopes),
                label=label,
                created_at=info.created_at,
                revoked_at=None,
                robot=robot,
            )
        )
    return info


def create_token(
    database: Database, scopes: Iterable[str], label: str = "", robot: str | None = None
) -> tuple[str, TokenInfo]:
    """Make a new token; return it (the only time it is seen) and its stored record.

    ``robot`` binds the token to one robot (a name of :mod:`schemas.robot`): its execution
    reports are that robot's only.
    """
    chosen = check_scopes(scopes)
    token = TOKEN_PREFIX + secrets.token_urlsafe(32)
    return token, _insert(database, token, chosen, label, robot)


def token_weakness(token: str) -> str | None:
    """Why an operator-chosen token is too weak (without showing it), or ``None``."""
    if not token.strip():
        return "is empty: unset it, or give a random value of at least 16 characters"
    if len(token) < MIN_TOKEN_LENGTH:
        return f"is {len(token)} characters long: give at least {MIN_TOKEN_LENGTH}"
    if len(set(token)) < MIN_TOKEN_DISTINCT:
        return (
            f"has only {len(set(token))} different characters: give a random value "
            f"(at least {MIN_TOKEN_DISTINCT} different)"
        )
    if any(character.isspace() for character in token):
        return "holds white space: give it without"
    return None


@dataclass(frozen=True)
class Bootstrap:
    """What :func:`bootstrap_token` did: ``created``, ``kept``, or ``revoked`` (refused).

    ``replaced`` are the ids of earlier bootstrap tokens it revoked (a new value).
    """

    outcome: str
    token: TokenInfo
    replaced: tuple[str, ...] = ()


def bootstrap_token(database: Database, token: str) -> Bootstrap:
    """Make ``token`` (``CPRIM_ADMIN_TOKEN``) the one bootstrap admin token, idempotently.

    - stored and live: kept as it is;
    - stored and revoked: stays revoked (outcome ``revoked``; the server says so);
    - new: stored as an ``admin`` token labelled :data:`BOOTSTRAP_LABEL`, and every other
      live bootstrap token (an earlier value) is revoked in the same transaction.

    Raises
    ------
    ConfigError
        If the token is weak (:func:`token_weakness`).
    """
    weakness = token_weakness(token)
    if weakness is not None:
        raise ConfigError(f"CPRIM_ADMIN_TOKEN {weakness}")
    try:
        return _bootstrap(database, token_hash(token))
    except IntegrityError:  # another server stored the same value a moment ago
        return _bootstrap(database, token_hash(token))


def _bootstrap(database: Database, digest: str) -> Bootstrap:
    with database.write() as connection:
        row = connection.execute(select(_T).where(_T.c.token_sha256 == digest)).first()
        if row is not None:
            return Bootstrap("revoked" if row.revoked_at is not None else "kept", _info(row))
        now = utc_now()
        earlier = connection.execute(
            select(_T.c.id).where(_T.c.label == BOOTSTRAP_LABEL, _T.c.revoked_at.is_(None))
        ).all()
        replaced = tuple(str(r.id) for r in earlier)
        if replaced:
            connection.execute(update(_T).where(_T.c.id.in_(replaced)).values(revoked_at=now))
        info = TokenInfo(
            id=uuid.uuid4().hex[:12], scopes=("admin",), label=BOOTSTRAP_LABEL, created_at=now
        )
        connection.execute(
            _T.insert().values(
                id=info.id,
                token_sha256=digest,
                scopes=["admin"],
                label=BOOTSTRAP_LABEL,
                created_at=now,
                revoked_at=None,
            )
        )
    return Bootstrap("created", info, replaced)


def lookup_token(database: Database, token: str) -> TokenInfo | None:
    """The live (not revoked) token ``token``, or ``None``."""
    digest = token_hash(token)
    with database.read() as connection:
        row = connection.execute(select(_T).where(_T.c.token_sha256 == digest)).first()
    if row is None or not hmac.compare_digest(row.token_sha256, digest):
        return None
    if row.revoked_at is not None:
        return None
    return _info(row)


def list_tokens(database: Database) -> list[TokenInfo]:
    """Every token record, oldest first (no secrets: there are none stored)."""
    with database.read() as connection:
        rows = connection.execute(select(_T).order_by(_T.c.created_at)).all()
    return [_info(row) for row in rows]


def revoke_token(database: Database, token_id: str) -> TokenInfo:
    """Revoke the token with public id ``token_id``; return its record."""
    with database.write() as connection:
        result = connection.execute(
            update(_T).where(_T.c.id == token_id).values(revoked_at=utc_now())
        )
        if result.rowcount == 0:
            raise RegistryNotFoundError(f"no token {token_id!r}", field="token_id")
        row = connection.execute(select(_T).where(_T.c.id == token_id)).one()
    return _info(row)


__all__ = [
    "BOOTSTRAP_LABEL",
    "IMPLIED",
    "SCOPES",
    "Bootstrap",
    "TokenInfo",
    "bootstrap_token",
    "check_scopes",
    "create_token",
    "granted",
    "list_tokens",
    "lookup_token",
    "revoke_token",
    "token_hash",
    "token_weakness",
]
