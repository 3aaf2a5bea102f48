"""``cprim demo``: the whole product on one machine, and what a person reads of it.

- :mod:`~services.demo.run`: the demo (``run_demo``, ``LESSONS``): teach over Zenoh, learn
  through the API, execute, report;
- :mod:`~services.demo.stack`: the services it starts as ``cprim`` child processes on
  loopback (API, worker, ingest, simulated robots), and the demo's calls of the typed
  client (:mod:`services.client`);
- :mod:`~services.demo.processes`: the launcher of those children and their reserved ports;
- :mod:`~services.demo.report`: its summary table, execution figure and ``report.md``
  (a record's terminal summary is :mod:`services.client.summary`).

Kept free of imports, so that ``cprim --help`` stays fast. The demo composes every service
(and the executor with the cell, :mod:`services.cell_run`); no service imports it.
"""
