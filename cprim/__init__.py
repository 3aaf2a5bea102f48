"""compliant-primitives: learn compliant motion primitives, serve them, run them.

The installed name of the project. Its packages are:

- :mod:`cprim.pipeline`: computation only, the learning method of Suomalainen & Kyrki;
- :mod:`cprim.schemas`: the contracts (the primitive record, REST bodies, messages);
- :mod:`cprim.services`: the services (recorder, registry API, worker, executor, cell).

In the source tree they are the top-level folders ``pipeline/``, ``schemas/`` and
``services/``; ``pyproject.toml`` maps them under this name (``package-dir``) and the links
in this folder do the same for a checkout.

The public API, loaded on first use (``import cprim`` itself costs milliseconds)::

    import cprim

    demo = cprim.read_demonstration("press.mcap")         # any supported log format
    record = cprim.learn([demo])                           # the learned primitive
    with cprim.Client("http://127.0.0.1:8000", token=t) as api:   # the registry
        api.primitives.list()
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from cprim.pipeline.errors import PipelineError
    from cprim.pipeline.learn import LearningResult, analyse, learn
    from cprim.pipeline.logs import read_demonstration
    from cprim.services.client import ApiError, Client, ClientError, ClientSettings

    __version__: str

#: Public name -> the module that defines it.
_PUBLIC = {
    "learn": "cprim.pipeline.learn",
    "analyse": "cprim.pipeline.learn",
    "LearningResult": "cprim.pipeline.learn",
    "PipelineError": "cprim.pipeline.errors",
    "read_demonstration": "cprim.pipeline.logs",
    "Client": "cprim.services.client",
    "ClientSettings": "cprim.services.client",
    "ClientError": "cprim.services.client",
    "ApiError": "cprim.services.client",
}

__all__ = [
    "ApiError",
    "Client",
    "ClientError",
    "ClientSettings",
    "LearningResult",
    "PipelineError",
    "__version__",
    "analyse",
    "learn",
    "read_demonstration",
]


def _version() -> str:
    # importlib.metadata costs tens of milliseconds: only when asked (``cprim --version``).
    from importlib.metadata import PackageNotFoundError, version  # noqa: PLC0415

    try:
        return version("compliant-primitives")
    except PackageNotFoundError:  # a checkout that was never installed
        return "0+unknown"


def __getattr__(name: str) -> Any:
    if name == "__version__":
        value: Any = _version()
        globals()[name] = value
        return value
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'cprim' has no attribute {name!r}")
    value = getattr(import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)
