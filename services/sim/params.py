"""Parameters of the robot cell, the simulated teacher, the simulated F/T sensor and robot.

Every model is a frozen pydantic model: constructing one with a non-physical value (a
negative mass or friction, a zero time step) raises ``pydantic.ValidationError`` naming the
field. :func:`make_params` turns that into a one-line :class:`~services.errors.
InvalidArgumentError` that also names the value, for the command line.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Annotated, Any, Self, TypeVar

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from cprim.pipeline.synthetic.person import STYLES, TeachingDraw, TeachingStyle
from cprim.services.errors import InvalidArgumentError

FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]
Vector3 = tuple[FiniteFloat, FiniteFloat, FiniteFloat]

Model = TypeVar("Model", bound=BaseModel)


class CellParams(BaseModel):
    """The simulated robot cell: a sphere on three slide joints.

    Why these joints and defaults: docs/architecture.md#the-simulated-cell.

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
    """How the simulated teacher pushes the tool (docs/architecture.md#the-simulated-cell).

    The teacher applies ``F = push - c v`` on the slide joints: a push of ``push_n`` along
    the desired direction, deviated by a slowly varying angle (peak ``deviation_deg``) and a
    constant per-demonstration bias (``bias_deg``, random azimuth), their sum capped at
    ``max_error_deg``, minus the damping of the hand ``c = push / speed_m_s`` (so
    ``speed_m_s`` is the free-space speed; sliding on a 45-degree wall with ``mu = 0.25``
    runs at about half of it). A person's teacher (:meth:`from_draw`) also varies the push
    over ``[push_n, push_max_n]``, pauses, trembles, approaches the start through free space
    and retreats after the end (:mod:`pipeline.synthetic.hand`); the defaults are the
    earlier precise teacher, without any of these.

    Attributes
    ----------
    push_n
        Magnitude of the push, newtons (5-10 N in the paper's demonstrations); the low end
        of the range with ``push_max_n``.
    speed_m_s
        Speed the push reaches in free space, m/s.
    deviation_deg
        Peak of the slowly varying deviation of the push direction, degrees.
    bias_deg
        Constant deviation of each demonstration, degrees.
    goal_radius_m
        The demonstration ends when the tool is this close to the scene's goal, metres.
    stall_speed_m_s, stall_time_s
        The demonstration ends when the tool is slower than ``stall_speed_m_s`` this long
        while the hand pushes (pauses do not count).
    max_duration_s
        Longest approach and stroke, seconds; ``None`` uses the scene's own duration.
    max_error_deg
        Cap of the deviation plus the bias, degrees.
    push_max_n
        If set, the push's magnitude wanders over ``[push_n, push_max_n]`` (periods 1-3 s).
    pauses_per_s, pause_s
        Rate of the pauses (Poisson, over the pushing time) and the range of their lengths;
        in a pause the push is 0-20 % of its magnitude.
    tremor_n, tremor_hz
        Amplitude (N) and frequency (Hz) of the tremor along the push.
    approach_m
        The tool starts this far back from the start, against the push, metres.
    retreat_m
        After the end the hand pulls the tool back, against its push, this far, metres.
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
    max_error_deg: FiniteFloat = Field(90.0, gt=0.0, le=90.0)
    push_max_n: FiniteFloat | None = Field(None, gt=0.0, le=100.0)
    pauses_per_s: FiniteFloat = Field(0.0, ge=0.0, le=10.0)
    pause_s: tuple[FiniteFloat, FiniteFloat] = (0.3, 1.0)
    tremor_n: FiniteFloat = Field(0.0, ge=0.0, le=10.0)
    tremor_hz: FiniteFloat = Field(10.0, gt=0.0, le=40.0)
    approach_m: FiniteFloat = Field(0.0, ge=0.0, le=0.2)
    retreat_m: FiniteFloat = Field(0.0, ge=0.0, le=0.2)

    @model_validator(mode="after")
    def _ranges(self) -> Self:
        if self.push_max_n is not None and self.push_max_n < self.push_n:
            raise ValueError(f"push_max_n {self.push_max_n} is below push_n {self.push_n}")
        if not 0.0 < self.pause_s[0] <= self.pause_s[1]:
            raise ValueError(f"pause_s {list(self.pause_s)} is not a range 0 < low <= high")
        return self

    @classmethod
    def from_draw(cls, draw: TeachingDraw, **overrides: Any) -> TeacherParams:
        """The teacher of one demonstration drawn from a person's style.

        Parameters
        ----------
        draw
            The demonstration's values (:meth:`pipeline.synthetic.person.TeachingStyle.draw`).
        **overrides
            Fields set instead of the draw's or the defaults (``goal_radius_m``,
            ``max_duration_s``, ...).

        Raises
        ------
        pydantic.ValidationError
            Naming the field, if a value is out of range or not a field.
        """
        return cls.model_validate(draw.hand_fields() | overrides)


class SensorParams(BaseModel):
    """The simulated F/T sensor and tool-pose stream.

    The force reading is the contact constraint force on the tool (``qfrc_constraint`` of
    the three slide joints; the force of the environment on the tool, base frame) averaged
    over each sample period, plus ``force_bias_n``, a gravity-compensation residual
    ``gravity_residual_n`` along gravity (base ``-z``), a random-walk drift (standard
    deviation ``force_drift_n`` per axis after 10 s, from 0 at each demonstration's start)
    and white noise; the pose is the tool centre at the sample instant plus white noise.
    The defaults are a clean sensor (no bias, residual or drift); :meth:`from_draw` gives a
    real wrist sensor's.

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
    force_drift_n
        Standard deviation per axis of the drift after 10 s, newtons.
    gravity_residual_n
        Signed residual of the gravity compensation along base ``-z``, newtons.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    rate_hz: FiniteFloat = Field(100.0, gt=0.0, le=1000.0)
    force_noise_n: FiniteFloat = Field(0.1, ge=0.0, le=100.0)
    force_bias_n: Vector3 = (0.0, 0.0, 0.0)
    position_noise_m: FiniteFloat = Field(5e-5, ge=0.0, le=0.01)
    force_drift_n: FiniteFloat = Field(0.0, ge=0.0, le=10.0)
    gravity_residual_n: FiniteFloat = Field(0.0, ge=-10.0, le=10.0)

    @classmethod
    def from_draw(cls, draw: TeachingDraw, **overrides: Any) -> SensorParams:
        """The sensor of one demonstration drawn from a person's style.

        Parameters
        ----------
        draw
            The demonstration's values (:meth:`pipeline.synthetic.person.TeachingStyle.draw`).
        **overrides
            Fields set instead of the draw's or the defaults (``rate_hz``, ...).

        Raises
        ------
        pydantic.ValidationError
            Naming the field, if a value is out of range or not a field.
        """
        return cls.model_validate(draw.sensor_fields() | overrides)


@dataclass(frozen=True)
class StyledTeacher:
    """A teacher drawn afresh for each demonstration from a person's style.

    Attributes
    ----------
    style
        The ranges (:data:`pipeline.synthetic.person.HUMAN`, ...).
    teacher_overrides, sensor_overrides
        Fields of :class:`TeacherParams` and :class:`SensorParams` set instead of the
        draw's (an explicit ``--push-n``, ``--duration-s``, ``--rate-hz``, ...).
    """

    style: TeachingStyle
    teacher_overrides: Mapping[str, Any] = field(default_factory=dict)
    sensor_overrides: Mapping[str, Any] = field(default_factory=dict)

    def draw(self, rng: np.random.Generator) -> tuple[TeacherParams, SensorParams]:
        """One demonstration's teacher and sensor; the draw is the first use of ``rng``.

        Raises
        ------
        InvalidArgumentError
            If an override does not fit the draw (``"invalid teacher parameter ..."``).
        """
        draw = self.style.draw(rng)
        teacher = make_params(
            TeacherParams, draw.hand_fields() | dict(self.teacher_overrides), "teacher parameter"
        )
        sensor = make_params(
            SensorParams, draw.sensor_fields() | dict(self.sensor_overrides), "sensor parameter"
        )
        return teacher, sensor


#: The time limit of a styled teacher's approach and stroke unless one is given, seconds: a
#: person may slide at 1 cm/s on a 45-degree wall (half of it) with pauses, after a 4 cm
#: approach.
STYLED_MAX_DURATION_S = 60.0


def choose_teacher(
    name: str, teacher_values: Mapping[str, Any], sensor_values: Mapping[str, Any]
) -> tuple[TeacherParams | StyledTeacher, SensorParams | None]:
    """The teacher ``--teacher NAME`` means, with the command's explicit values.

    ``precise``: the fixed defaults of :class:`TeacherParams` and :class:`SensorParams` (the
    earlier teacher), with the values given. ``human`` (any style of
    :data:`pipeline.synthetic.person.STYLES` but ``precise``): a :class:`StyledTeacher`
    whose draws the values given override (an explicit ``push_n`` makes the push
    constant), with a time limit of :data:`STYLED_MAX_DURATION_S` unless one is given; its
    sensor is drawn too (``None`` is returned for it).

    Raises
    ------
    InvalidArgumentError
        For an unknown name or a bad value, in one line.
    """
    teacher = make_params(TeacherParams, teacher_values, "teacher parameter")
    sensor = make_params(SensorParams, sensor_values, "sensor parameter")
    if name == "precise":
        return teacher, sensor
    if name not in STYLES:
        raise InvalidArgumentError(
            f"invalid --teacher {name!r}: known teachers are {', '.join(STYLES)}"
        )
    teacher_overrides = {key: v for key, v in teacher_values.items() if v is not None}
    teacher_overrides.setdefault("max_duration_s", STYLED_MAX_DURATION_S)
    if "push_n" in teacher_overrides:
        teacher_overrides["push_max_n"] = None  # left at its default: a constant push
    sensor_overrides = {key: v for key, v in sensor_values.items() if v is not None}
    return StyledTeacher(STYLES[name], teacher_overrides, sensor_overrides), None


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
    InvalidArgumentError
        ``"invalid <what> tool_mass_kg=-1.0: Input should be greater than 0"``.
    """
    given = {name: value for name, value in values.items() if value is not None}
    try:
        return model.model_validate(given)
    except ValidationError as exc:
        error = exc.errors()[0]
        name = ".".join(str(part) for part in error["loc"]) or "?"
        value = given.get(str(error["loc"][0]), error.get("input")) if error["loc"] else "?"
        raise InvalidArgumentError(f"invalid {what} {name}={value}: {error['msg']}") from None
