"""ROS 2 ``.msg`` definitions of the project's own message types (read as package data)."""

from importlib.resources import files

#: ROS 2 type name of the teach-event stream.
TEACH_EVENT = "cprim_msgs/msg/TeachEvent"
#: ROS 2 type name of the executor's impedance commands to a robot.
IMPEDANCE_COMMAND = "cprim_msgs/msg/ImpedanceCommand"


def definition(name: str) -> str:
    """Return the text of ``schemas/msg/<name>.msg``."""
    return files(__name__).joinpath(f"{name}.msg").read_text(encoding="utf-8")
