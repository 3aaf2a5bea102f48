"""The robot-side impedance executor: control core, backends, pulling, reporting, the command.

- Control core (no simulator, no network): ``options`` (executor choices, stop reasons),
  ``control`` (the impedance law, the set-point, the stop rules; ``update`` in-process,
  ``advance`` for remote control), ``travel`` (the travel rule: learned bound, guided
  progress past it, hard cap), ``backend`` (the backend protocols and the in-process loop),
  ``records``, ``results`` (a run's result and the one success rule).
- Backends: ``zenoh_backend`` with ``robot_state`` (a robot over the robot bus); the MuJoCo
  cell implements the ``backend`` protocols on its side (``services.sim.backend``) and
  :mod:`services.cell_run` puts the two together. Nothing here imports MuJoCo or
  ``services.sim`` (``tests/test_layering.py``).
- The registry's side, through the typed client :mod:`services.client`: ``refs``, ``cache``,
  ``pull`` (versions with ETags and a disk cache), ``reports`` (execution reports and their
  outbox), ``api_errors`` (their failures in one line).
- ``run`` (the Python API), ``settings``, ``command`` and ``cli`` (``cprim execute``).
"""
