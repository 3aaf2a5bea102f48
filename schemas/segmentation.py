"""Cutting a recording into demonstrations: teach events, segments and the parameters.

A recording holds one or more demonstrations. When the teacher marked them (teach events
``start`` / ``stop`` / ``discard``) the marks decide; otherwise the recording is cut where
the tool moves, and where it makes or breaks contact, with hysteresis on both.
"""

from __future__ import annotations

from enum import StrEnum

from pydantic import BaseModel, ConfigDict, Field, model_validator


class TeachEventKind(StrEnum):
    """What a teach event says (``cprim_msgs/msg/TeachEvent.event``)."""

    START = "start"
    """A demonstration starts."""
    STOP = "stop"
    """The demonstration since the last start ends and is kept."""
    DISCARD = "discard"
    """The demonstration since the last start is dropped."""


class TeachEvent(BaseModel):
    """One teach event of a recording.

    Attributes
    ----------
    t_ns
        Header stamp, nanoseconds (the clock of the pose and wrench streams).
    event
        ``start``, ``stop`` or ``discard``.
    label
        Free text from the teacher (e.g. the motion's name); may be empty.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    t_ns: int
    event: TeachEventKind
    label: str = ""


class SegmentReason(StrEnum):
    """How a segment was found, and for automatic segments what ended it."""

    TEACH_EVENTS = "teach_events"
    """Between a teach ``start`` and its ``stop``."""
    UNTERMINATED = "unterminated"
    """A teach ``start`` whose ``stop`` never came: runs to the end of the recording."""
    PAUSE = "pause"
    """Automatic: ended when the tool stood still longer than ``pause_s``."""
    CONTACT_CHANGE = "contact_change"
    """Automatic: ended when the tool made or broke contact."""
    END_OF_RECORDING = "end_of_recording"
    """Automatic: the recording ended while the tool moved."""


class Segment(BaseModel):
    """One demonstration's time span within a recording.

    Attributes
    ----------
    start_ns, end_ns
        The span, nanoseconds, ``start_ns < end_ns``.
    label
        The teacher's label (teach events), or ``"contact"`` / ``"free"`` (automatic: whether
        the tool touched something during the segment).
    reason
        How the segment was found (see :class:`SegmentReason`).
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    start_ns: int
    end_ns: int
    label: str = ""
    reason: SegmentReason

    @model_validator(mode="after")
    def _check_span(self) -> Segment:
        if self.end_ns <= self.start_ns:
            raise ValueError(f"segment ends ({self.end_ns} ns) before it starts ({self.start_ns})")
        return self

    @property
    def duration_s(self) -> float:
        """Length, seconds."""
        return (self.end_ns - self.start_ns) * 1e-9


class SegmentationParams(BaseModel):
    """Parameters of automatic segmentation (not used when teach events are present).

    The tool *moves* once its speed exceeds ``speed_on_m_s`` and keeps moving until it has
    stayed below ``speed_off_m_s`` for longer than ``pause_s``; it is *in contact* once the
    force exceeds ``contact_on_n`` and until it drops below ``contact_off_n``, ignoring
    changes shorter than ``contact_debounce_s``. A segment is a stretch of motion with one
    contact state; segments shorter than ``min_duration_s`` are dropped.

    Defaults and why:

    ``speed_off_m_s`` = 5 mm/s is ``LearningParams.min_displacement_m`` (1 mm) per window
    (0.2 s): slower than that, the learner drops the window anyway. ``speed_on_m_s`` = 10 mm/s
    is twice that, a quarter to a half of a teacher's sliding speed (2-5 cm/s) and well above
    the speed that tracker noise fakes (0.05-0.1 mm per sample differenced over
    ``smoothing_s`` = 0.1 s: about 1-1.5 mm/s).

    ``contact_on_n`` = 2.5 N and ``contact_off_n`` = 1.5 N bracket the learner's
    ``contact_force_n`` = 2 N: the lower one stays above the residual of a compensated wrist
    sensor (0.5-1 N), the upper one below the lightest sliding contact (2-8 N on the peg
    recordings, 18-24 N on the contour ones). ``contact_debounce_s`` = 0.1 s: half a window;
    a touch that short does not change a window's mean force much.

    ``pause_s`` = 0.5 s: a teacher's hesitations within one motion are shorter; a deliberate
    stop between motions is longer. It is 2.5 learning windows, so a pause that does not end
    a segment costs at most two dropped windows.

    ``min_duration_s`` = 0.6 s: three learning windows, the fewest whose constraints can
    out-vote one bad window.

    ``smoothing_s`` = 0.1 s: speed is the displacement over this span (centred) and force
    the mean over it; half a learning window, and three samples of a 30 Hz tracker.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    speed_on_m_s: float = Field(0.010, gt=0.0, le=10.0, description="starts a motion")
    speed_off_m_s: float = Field(0.005, gt=0.0, le=10.0, description="below it: still")
    pause_s: float = Field(0.5, ge=0.0, le=60.0, description="still longer ends a motion")
    contact_on_n: float = Field(2.5, gt=0.0, le=1000.0, description="makes contact")
    contact_off_n: float = Field(1.5, ge=0.0, le=1000.0, description="breaks contact")
    contact_debounce_s: float = Field(0.1, ge=0.0, le=10.0, description="shorter: ignored")
    min_duration_s: float = Field(0.6, ge=0.0, le=600.0, description="shorter: dropped")
    smoothing_s: float = Field(0.1, gt=0.0, le=5.0, description="speed and force span")
    step_s: float = Field(0.01, gt=0.0, le=1.0, description="clock of the state machine")
    keep_free: bool = Field(True, description="also return segments without contact")

    @model_validator(mode="after")
    def _check_hysteresis(self) -> SegmentationParams:
        if self.speed_off_m_s > self.speed_on_m_s:
            raise ValueError(
                f"speed_off_m_s ({self.speed_off_m_s}) must not exceed speed_on_m_s "
                f"({self.speed_on_m_s})"
            )
        if self.contact_off_n > self.contact_on_n:
            raise ValueError(
                f"contact_off_n ({self.contact_off_n}) must not exceed contact_on_n "
                f"({self.contact_on_n})"
            )
        return self
