"""ROS 2 ``.msg`` definitions of the project's own message types (read as package data)."""

from importlib.resources import files

#: ROS 2 type name of the teach-event stream.
TEACH_EVENT = "cprim_msgs/msg/TeachEvent"
#: ROS 2 type name of the executor's impedance commands to a robot.
IMPEDANCE_COMMAND = "cprim_msgs/msg/ImpedanceCommand"
#: ROS 2 type name of version 2 of the commands: a pose set-point and 6x6 gains.
IMPEDANCE_COMMAND_V2 = "cprim_msgs/msg/ImpedanceCommandV2"


def definition(name: str) -> str:
    """Return the text of ``schemas/msg/<name>.msg``."""
    return files(__name__).joinpath(f"{name}.msg").read_text(encoding="utf-8")
