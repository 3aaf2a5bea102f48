"""The worker's own error: learning hit a resource limit.

It is a :class:`~services.errors.ServiceError` (the tree of every service is drawn in
``services/errors.py``); the worker also passes on the registry's errors::

    ServiceError
    '-- LearningLimitError        memory limit, or the learning process died (``code``)
"""

from __future__ import annotations

from cprim.services.errors import ServiceError


class LearningLimitError(ServiceError):
    """Learning hit a resource limit (memory) or its process died; ``code`` says which.

    Deterministic for a given job and limit: the job fails once, it is not retried.
    """

    def __init__(self, message: str, code: str) -> None:
        super().__init__(message)
        self.code = code


__all__ = ["LearningLimitError"]
