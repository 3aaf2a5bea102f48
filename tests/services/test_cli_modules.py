"""Who the command-line modules import (issue 13: the demo on the typed client).

Read with ``ast`` as ``tests/test_layering.py`` reads them (lazy imports included), on the
whole graph: a chain through a third module counts.

- The typed client (``services.client``) is a library: it imports neither the ``cprim``
  root (``services.cli``) nor the demo.
- The demo speaks to the API through that client only: no ``httpx`` of its own.
- ``services.executor.api_client``, the demo's raw HTTP client, is gone.
"""

from test_layering import ROOT, chain_to, edges_of, import_graph, module_files


def _graph():
    files = module_files(ROOT)
    return files, import_graph(files)


def _in(prefix):
    return lambda name: name == prefix or name.startswith(prefix + ".")


def test_the_client_imports_neither_the_root_command_nor_the_demo():
    files, graph = _graph()
    for source in (name for name in files if _in("services.client")(name)):
        for forbidden in ("services.cli", "services.demo"):
            assert chain_to(graph, source, _in(forbidden)) is None, (source, forbidden)


def test_the_demo_speaks_to_the_api_through_the_client_only():
    files, _ = _graph()
    demo = [name for name in files if _in("services.demo")(name)]
    assert "services.demo.stack" in demo
    for source in demo:
        targets = {edge.target for edge in edges_of(source, files)}
        assert "httpx" not in targets, source
        assert "services.executor.api_client" not in targets, source
    stack = {edge.target for edge in edges_of("services.demo.stack", files)}
    assert "services.client.client" in stack
    assert "services.executor.api_client" not in files
