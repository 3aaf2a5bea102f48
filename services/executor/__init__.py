"""The robot-side impedance executor: control core, backend interface, MuJoCo backend.

``control`` and ``backend`` import no simulator; ``mujoco_backend`` and ``reproduce`` run
on the simulated cell (:mod:`services.sim`).
"""
