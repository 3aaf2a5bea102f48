"""The registry: the catalog of recorded logs (SQLAlchemy; SQLite or PostgreSQL).

``Catalog`` is the API (:mod:`services.registry.catalog`); the tables are in
:mod:`services.registry.models`.
"""

from cprim.services.registry.catalog import Catalog, LogRecord, TeachEvent

__all__ = ["Catalog", "LogRecord", "TeachEvent"]
