"""``cprim ingest`` and ``cprim import`` (heavy imports stay inside the commands)."""

from __future__ import annotations

import typer


def register(app: typer.Typer) -> None:
    """Add the ingest commands to ``app``."""
