"""The demo's own error: a service of the stack did not start, answer or finish.

It is a :class:`~services.errors.ServiceError` (the tree of every service is drawn in
``services/errors.py``)::

    ServiceError
    '-- DemoError                 a service of the demo failed in time (one line)
"""

from __future__ import annotations

from cprim.services.errors import ServiceError


class DemoError(ServiceError):
    """A service of the demo did not start, answer or finish in time (one line)."""


__all__ = ["DemoError"]
