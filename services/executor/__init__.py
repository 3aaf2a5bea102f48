"""The robot-side impedance executor: control core, backends, pulling, reporting, the command.

- Control core (no simulator, no network): ``options`` (executor choices, stop reasons),
  ``control`` (the impedance law, the set-point, the stop rules; ``update`` in-process,
  ``advance`` for remote control), ``travel`` (the travel rule: learned bound, guided
  progress past it, hard cap), ``backend`` (the in-process loop), ``records``.
- Backends: ``mujoco_backend`` and ``reproduce`` (the simulated cell), ``zenoh_backend`` with
  ``robot_state`` (a robot over the robot bus).
- The registry's side, through the typed client :mod:`services.client`: ``refs``, ``cache``,
  ``pull`` (versions with ETags and a disk cache), ``reports`` (execution reports and their
  outbox), ``api_errors`` (their failures in one line); ``api_client`` is the demo's raw
  HTTP client.
- ``run`` (the Python API), ``settings``, ``command`` and ``cli`` (``cprim execute``).
"""
