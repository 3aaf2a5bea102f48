"""The REST API (FastAPI): primitives, versions, aliases, logs, jobs, executions, tokens.

:func:`services.api.app.create_app` builds it; ``cprim serve`` runs it (:mod:`.cli`).
"""
