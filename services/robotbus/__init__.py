"""The robot bus: how the executor and a robot (real or simulated) talk over Zenoh.

The contract that ``ingest``, ``sim`` and ``executor`` build on; it imports no other service
package (``tests/test_layering.py``).

- :mod:`~services.robotbus.keys`: the topics and their rmw_zenoh keys, and the simulated
  robot's services.
- :mod:`~services.robotbus.messages`: CDR of the state (``WrenchStamped``, ``PoseStamped``),
  the teach events and the executor's ``cprim_msgs/msg/ImpedanceCommand``.
- :mod:`~services.robotbus.session`: opening a Zenoh session on explicit endpoints, and a
  publisher that attaches what rmw_zenoh attaches.
- :mod:`~services.robotbus.attachment`: rmw_zenoh's per-sample attachment (sequence
  number, source timestamp, GID), encoded by the publisher, decoded by the ingest.
- :mod:`~services.robotbus.security`: the credentials a session presents to a secured
  router (user/password, TLS, mutual TLS); :mod:`~services.robotbus.cli_options` their
  flags; :mod:`~services.robotbus.provision` writes a fleet's users, passwords,
  certificates and router config, whose per-robot access control :mod:`~services.robotbus.acl`
  generates from ``deploy/zenohd/router.json5``.

The contract, robot side: publish ``ft_sensor/wrench`` and ``tcp_pose`` (base frame, header
stamps on the robot's clock) at the sensor rate; subscribe to ``impedance/command`` and apply
``F = K (x* - x) - D xdot`` with the latest command at the controller's own rate; stop
following and hold the tool where it is (a protective stop) on a HOLD command, or when no
command came for its timeout.
"""
