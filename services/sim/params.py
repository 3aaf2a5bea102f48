"""Parameters of the robot cell, the simulated teacher, the simulated F/T sensor and robot.

Every model is a frozen pydantic model: constructing one with a non-physical value (a
negative mass or friction, a zero time step) raises ``pydantic.ValidationError`` naming the
field. :func:`make_params` turns that into a one-line :class:`~services.errors.
InvalidParameterError` that also names the value, for the command line.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Annotated, Any, TypeVar

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from services.errors import InvalidParameterError

FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]
Vector3 = tuple[FiniteFloat, FiniteFloat, FiniteFloat]

Model = TypeVar("Model", bound=BaseModel)


class CellParams(BaseModel):
    """The simulated robot cell: a sphere on three slide joints (DESIGN "Simulation").

    Attributes
    ----------
    mu
        Coulomb friction coefficient of every tool-scene contact (elliptic cone).
    timestep_s
        Physics time step, seconds (1-2 ms keeps the default soft contact well resolved).
    tool_mass_kg
        Mass of the tool (gravity is compensated, ``gravcomp="1"``).
    tool_radius_m
        Radius of the spherical tool, metres.
    frame_id
        Name of the cell's base frame: demonstrations are recorded in it and primitive
        records must be expressed in it.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    mu: FiniteFloat = Field(0.25, ge=0.0, le=2.0)
    timestep_s: FiniteFloat = Field(0.001, gt=0.0, le=0.01)
    tool_mass_kg: FiniteFloat = Field(0.5, gt=0.0, le=100.0)
    tool_radius_m: FiniteFloat = Field(0.005, gt=0.0, le=0.02)
    frame_id: str = Field("base", min_length=1)


class TeacherParams(BaseModel):
    """How the simulated teacher pushes the tool (DESIGN "Simulation", paper Sec. IV).

    The teacher applies ``F = push - c v`` on the slide joints: a push of ``push_n`` along
    the desired direction, deviated by a slowly varying angle (peak ``deviation_deg``) and a
    constant per-demonstration bias (``bias_deg``, random azimuth), minus the damping of the
    hand ``c = push_n / speed_m_s`` (so ``speed_m_s`` is the free-space speed; sliding on a
    45-degree wall with ``mu = 0.25`` runs at about half of it).

    Attributes
    ----------
    push_n
        Magnitude of the push, newtons (5-10 N in the paper's demonstrations).
    speed_m_s
        Speed the push reaches in free space, m/s.
    deviation_deg
        Peak of the slowly varying deviation of the push direction, degrees.
    bias_deg
        Constant deviation of each demonstration, degrees.
    goal_radius_m
        The demonstration ends when the tool is this close to the scene's goal, metres.
    stall_speed_m_s, stall_time_s
        The demonstration ends when the tool is slower than ``stall_speed_m_s`` this long.
    max_duration_s
        Longest demonstration, seconds; ``None`` uses the scene's own duration.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    push_n: FiniteFloat = Field(7.0, gt=0.0, le=100.0)
    speed_m_s: FiniteFloat = Field(0.05, gt=0.0, le=0.2)
    deviation_deg: FiniteFloat = Field(3.0, ge=0.0, le=30.0)
    bias_deg: FiniteFloat = Field(1.0, ge=0.0, le=30.0)
    goal_radius_m: FiniteFloat = Field(0.003, gt=0.0, le=0.1)
    stall_speed_m_s: FiniteFloat = Field(0.002, ge=0.0)
    stall_time_s: FiniteFloat = Field(0.5, gt=0.0)
    max_duration_s: FiniteFloat | None = Field(None, gt=0.0, le=600.0)


class SensorParams(BaseModel):
    """The simulated F/T sensor and tool-pose stream.

    The force reading is the contact constraint force on the tool (``qfrc_constraint`` of
    the three slide joints; the force of the environment on the tool, base frame) averaged
    over each sample period, plus ``force_bias_n`` and white noise; the pose is the tool
    centre at the sample instant plus white noise.

    Attributes
    ----------
    rate_hz
        Sample rate of both streams; ``1 / rate_hz`` must be a whole number of time steps.
    force_noise_n
        Standard deviation of the white noise on each force axis, newtons.
    force_bias_n
        Constant bias of the force reading, newtons, base frame.
    position_noise_m
        Standard deviation of the white noise on each position axis, metres.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    rate_hz: FiniteFloat = Field(100.0, gt=0.0, le=1000.0)
    force_noise_n: FiniteFloat = Field(0.1, ge=0.0, le=100.0)
    force_bias_n: Vector3 = (0.0, 0.0, 0.0)
    position_noise_m: FiniteFloat = Field(5e-5, ge=0.0, le=0.01)


class RobotParams(BaseModel):
    """How the simulated robot runs (the options of ``cprim sim robot``).

    Attributes
    ----------
    teach
        Demonstrations the scripted teacher gives at the start (0: none).
    label
        Label of the teach events (the scene's name if ``None``).
    seed
        Seeds the teacher's pushes and the sensor noise.
    exit_after_teach
        Stop after the last demonstration (and its pause) instead of staying a robot.
    real_time_factor
        Robot seconds per wall second (> 1 runs faster than real time).
    command_timeout_ms
        Robot-time milliseconds without a command after which the robot stops following.
    teach_wait_s, teach_pause_s
        Longest wait for a subscriber of the teach events before teaching, and the pause
        before, between and after demonstrations; robot seconds.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    teach: int = Field(0, ge=0, le=1000)
    label: str | None = Field(None, min_length=1)
    seed: int = Field(0, ge=0)
    exit_after_teach: bool = False
    real_time_factor: FiniteFloat = Field(1.0, gt=0.0, le=1000.0)
    command_timeout_ms: FiniteFloat = Field(100.0, gt=0.0, le=60_000.0)
    teach_wait_s: FiniteFloat = Field(10.0, ge=0.0, le=3600.0)
    teach_pause_s: FiniteFloat = Field(0.5, ge=0.0, le=60.0)


def make_params(model: type[Model], values: Mapping[str, Any], what: str) -> Model:
    """Build ``model`` from ``values``; a bad value becomes a one-line error naming it.

    Parameters
    ----------
    model
        The pydantic model class.
    values
        Field values; entries that are ``None`` are left at their defaults.
    what
        How to call the parameters in the message, e.g. ``"cell parameter"``.

    Raises
    ------
    InvalidParameterError
        ``"invalid <what> tool_mass_kg=-1.0: Input should be greater than 0"``.
    """
    given = {name: value for name, value in values.items() if value is not None}
    try:
        return model.model_validate(given)
    except ValidationError as exc:
        error = exc.errors()[0]
        name = ".".join(str(part) for part in error["loc"]) or "?"
        value = given.get(str(error["loc"][0]), error.get("input")) if error["loc"] else "?"
        raise InvalidParameterError(f"invalid {what} {name}={value}: {error['msg']}") from None
