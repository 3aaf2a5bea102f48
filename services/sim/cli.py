"""``cprim sim ...``: the robot cell's commands (heavy imports stay inside the commands)."""

from __future__ import annotations

import typer

sim_app = typer.Typer(help="The simulated robot cell (MuJoCo).", no_args_is_help=True)


def register(app: typer.Typer) -> None:
    """Add the ``sim`` command group to ``app``."""
    app.add_typer(sim_app, name="sim")
