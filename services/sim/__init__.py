"""The MuJoCo robot cell: scenes, a simulated teacher and a simulated F/T sensor.

What a caller (``cprim sim``, ``bench/paper``) uses; nothing here is imported by this
package's ``__init__``, so importing ``services.sim.cli`` stays free of MuJoCo:

- :func:`services.sim.scenes.build_scene` (``name, tool_radius_m``) -> :class:`~services.
  sim.scene.Scene`; :data:`services.sim.scenes.SCENES` lists the names. A scene gives its
  plates, its :class:`~services.sim.scene.Goal` (``goal.distance_m(position)``), the
  teacher's push direction, and starts: ``tool_centre_m(surface_point)``,
  ``random_starts_m(count, rng)``, ``demonstration_starts_m(count)``,
  ``check_tool_centre(centre)``.
- :class:`services.sim.cell.Cell` (``scene, CellParams``): the compiled model with
  ``reset``, ``apply_force``, ``step`` and views ``position_m``, ``velocity_m_s``,
  ``contact_force_n``.
- :func:`services.sim.teacher.demonstrate` (``cell, start_m, rng``, teacher and sensor
  parameters) -> :class:`~services.sim.teacher.DemonstrationRun` holding a
  :class:`schemas.Demonstration`; :func:`services.sim.session.record_demonstrations`
  writes a session of them as ROS 2 MCAP files. A person's demonstration:
  ``draw = HUMAN.draw(rng)`` (:mod:`pipeline.synthetic.person`), then
  ``demonstrate(cell, start_m, rng, teacher=TeacherParams.from_draw(draw, ...),
  sensor=SensorParams.from_draw(draw))``; a :class:`~services.sim.params.StyledTeacher`
  does that for each demonstration of a session or of the robot (``--teacher human``).
- :class:`services.sim.robot.SimRobot` (``robot, scene``, ``RobotParams``, endpoints): the
  cell as a long-running robot on Zenoh (``cprim sim robot``): state on the rmw_zenoh keys
  in real time, the executor's impedance commands, a scripted teacher, and the
  ``<robot>/sim/reset`` and ``<robot>/sim/status`` queryables
  (:mod:`services.sim.robot_services`).
- Parameters: :mod:`services.sim.params` (``CellParams``, ``TeacherParams``,
  ``SensorParams``, ``StyledTeacher``, ``RobotParams``).

- :class:`services.sim.backend.MujocoBackend` (``open_backend(scene)``): the cell as the
  executor's backend (its protocols, implemented without importing the executor).
  Reproduction, the executor on the cell, is :func:`services.cell_run.reproduce`; the sim
  never imports the executor (``tests/test_layering.py``).
"""
