"""The recorder's and the importer's errors.

All are :class:`~services.errors.ServiceError` (the tree of every service is drawn in
``services/errors.py``); the ingest also raises the shared ``ConfigError`` and passes on
the registry's ``CatalogError``::

    ServiceError
    '-- IngestError               the recorder cannot do its work (a file, the session)
        |-- BadKeyError             a key that names no robot's topic and type (``kind``)
        |-- RecoveryError           a file left by a crash cannot be recovered
        '-- UnsupportedTypeError    a message type the cheap CDR check cannot walk
"""

from __future__ import annotations

from cprim.services.errors import ServiceError


class IngestError(ServiceError):
    """The recorder cannot do its work (a file, the Zenoh session)."""


class BadKeyError(IngestError):
    """A Zenoh key expression that does not name a robot's topic and type.

    ``kind`` says which way it is bad (``bad_key``, ``bad_type_name``, ``bad_namespace``,
    ``untyped_topic``); the recorder counts samples by it.
    """

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind


class RecoveryError(IngestError):
    """A file left unfinished by a crash cannot be recovered."""


class UnsupportedTypeError(IngestError):
    """A message type with a field the CDR walker does not know (e.g. ``wstring``).

    The message is the field's type; the recorder then stores that type's payloads with
    only the encapsulation header checked (``services/ingest/routes.py``).
    """


__all__ = ["BadKeyError", "IngestError", "RecoveryError", "UnsupportedTypeError"]
