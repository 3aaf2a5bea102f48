"""Alembic environment of the registry (``env.py``, ``versions/``); run by :mod:`..migrate`."""
