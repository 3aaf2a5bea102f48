"""The services around the learning pipeline, and the ``cprim`` command."""
