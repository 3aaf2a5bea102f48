"""The learning worker: claims jobs, runs the pipeline, writes primitive versions.

:class:`services.worker.run.Worker` is the loop; ``cprim worker`` runs it (:mod:`.cli`).
"""
