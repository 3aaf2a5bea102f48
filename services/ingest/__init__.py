"""Fleet log ingestion: a Zenoh -> MCAP recorder, and import of existing logs.

Kept free of imports so that ``cprim --help`` stays fast; the API is in the modules:
``services.ingest.service.Ingest`` (start/stop the recorder), ``services.ingest.settings``
(``IngestSettings``, ``load_settings``), ``services.ingest.keys`` (key expressions). The
ingest builds on the robot bus (:mod:`services.robotbus`: sessions, credentials, rmw_zenoh's
attachment); the bus imports nothing from here.
"""
