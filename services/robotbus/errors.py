"""The bus contract's own error: a message that does not decode.

It is a :class:`~services.errors.ServiceError` (the tree of every service is drawn in
``services/errors.py``); the bus also raises the shared ``InvalidArgumentError`` (a bad key,
endpoint or GID) and ``ConfigError`` (credentials, access control)::

    ServiceError
    '-- BadMessageError           a message that does not decode or is not finite
"""

from __future__ import annotations

from cprim.services.errors import ServiceError


class BadMessageError(ServiceError):
    """A message on the robot bus that does not decode or carries a non-finite value."""


__all__ = ["BadMessageError"]
