"""Phases of a recording: which span is the primitive, and what is cut.

A recording often holds more than the motion to learn: the hand brings the tool to the
surface through free space (lead-in) and takes it away after (lead-out); a press onto a
springy surface ends with a release in which the surface gives back the energy it stored;
a person may stroke back and forth. :func:`split_phases` cuts the windows into runs with
one contact state, one sign of work, and a consistent motion (no window more than 90
degrees from the run's summed direction). A contact run doing positive work is a
**release** when the energy it gives back is at most what the environment absorbed before
it (a passive spring cannot give back more); otherwise it counts against the force
(:func:`pipeline.sanity.check_passivity`).

The rule of :func:`choose_primitive`: the primitive is made of the contact phases (free-space
phases when the recording never touches anything: one free-space motion) that agree (less
than 90 degrees) with the longest of them and lie between the releases on either side of
it (a release ends the primitive: the hand let go). Phases that move against it are strokes
back; the agreeing ones must be at least ``DOMINANCE`` times as long in windows (in free
space, where a person's lift-off reverses the motion as a stroke back would: longer), or
the recording is ambiguous and an :class:`~pipeline.errors.AmbiguousPhasesError` names
the spans. Kept is the span from the first to the last agreeing phase, without the
releases and the phases against the motion inside it, and with the free-space phases just
before it that agree with it (the hand bringing the tool onto the workpiece along the
motion); before it is a lead-in, after it a lead-out.

Free-space phases *inside* that span, after the first agreeing contact phase, are cut as
**eased**: a person's push varies and pauses, and where it drops below ``contact_force_n``
between two contacts the tool has not left the surface; it creeps along it. Its motion is
then the surface's, not the desired direction pressed into it, so taking those windows as
free-space evidence (the desired direction within alpha of the motion) would exclude the
direction the contacts on both sides admit: in the bench's E1 (human teacher, pairs of
funnel demonstrations) one such window in a slide put every point of Phi 18-24 degrees
from the axis. A lead-in is not eased: before the first contact the tool is in the air.

A recording that began with a free-space approach and ends by moving back the way it came
ends with a **withdrawal** (the hand taking the tool out: a peg pulled back out of its
hole, a tool lifted off a funnel), not a stroke back: the trailing phases that move within
``2 alpha`` of the reversed approach (each is a person's motion, within alpha of what was
meant) are set aside before the rule above is applied, whether or not they touch (a peg
rubs the hole's walls on its way out), and cut as a ``lead_out``. A stroke back moves
along the surface the approach came down onto, across the approach, and is not taken for
one; a recording without a free-space approach has nothing to retrace.

Times in messages are seconds from the demonstration's first sample, as ``FILE@START:END``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from cprim.pipeline.errors import AmbiguousPhasesError
from cprim.pipeline.sanity import positive_work, work_j
from cprim.pipeline.windows import BoolArray, Windows
from cprim.schemas.arrays import FloatArray

#: The agreeing phases must hold at least this many times the windows of those against.
DOMINANCE = 2.0
#: A free-space lead-in moving within this of the main motion is part of the primitive:
#: 90 degrees less the paper's alpha (20), so that its windows' caps of radius alpha can
#: hold a direction the contact also admits, and an approach across the motion is cut.
LEAD_IN_MAX_DEG = 70.0
_LEAD_IN_COS = math.cos(math.radians(LEAD_IN_MAX_DEG))
#: Why a span was cut, as the evidence records it, and how a message says it.
REASONS = {
    "lead_in": "lead-in, before the primitive",
    "lead_out": "lead-out, after the primitive",
    "release": "release: the surface gives back stored energy",
    "reverse": "stroke against the main motion",
    "eased": "push eased below contact_force_n between contacts (the tool stays on the surface)",
}


@dataclass(frozen=True)
class Phase:
    """A run of windows ``start:stop`` with one contact state, work sign and motion.

    Attributes
    ----------
    start, stop
        Window indices, ``stop`` exclusive.
    kind
        ``free``, ``contact`` or ``release``.
    direction
        Shape (3,): unit sum of the windows' motion directions, base frame.
    """

    start: int
    stop: int
    kind: str
    direction: FloatArray

    def __len__(self) -> int:
        return self.stop - self.start


@dataclass(frozen=True)
class PhaseChoice:
    """The windows that are the primitive, and the spans cut.

    Attributes
    ----------
    keep
        Shape (W,), bool: the windows to learn from.
    cut
        ``(start_ns, end_ns, reason)`` of each span cut, in time order; reasons are the
        keys of :data:`REASONS`.
    """

    keep: BoolArray
    cut: list[tuple[int, int, str]]


def split_phases(windows: Windows, window_s: float, residual_n: float) -> list[Phase]:
    """Cut one demonstration's windows into phases (see the module docstring).

    Parameters
    ----------
    windows
        The windows of one demonstration, at least one.
    window_s
        The window length they were cut with, seconds.
    """
    contact = ~windows.free_space
    positive = positive_work(windows, residual_n)
    runs: list[tuple[int, int]] = []
    start, total = 0, windows.direction[0].copy()
    for i in range(1, len(windows)):
        same_state = contact[i] == contact[start] and positive[i] == positive[start]
        if same_state and float(windows.direction[i] @ total) >= 0.0:
            total += windows.direction[i]
            continue
        runs.append((start, i))
        start, total = i, windows.direction[i].copy()
    runs.append((start, len(windows)))
    work = work_j(windows, window_s)
    absorbed_j = -np.concatenate([[0.0], np.cumsum(work)])
    phases: list[Phase] = []
    for run_begin, end in runs:
        begin = run_begin
        kind = "contact" if contact[begin] else "free"
        if positive[begin] and float(work[begin:end].sum()) <= absorbed_j[begin]:
            kind = "release"
        elif (
            kind == "contact"
            and phases
            and phases[-1].kind == "release"
            and float(work[begin:end].sum()) > 0.0
        ):
            # The end of a release: still giving energy back, by less than the residual.
            begin, kind = phases.pop().start, "release"
        summed = windows.direction[begin:end].sum(axis=0)
        phases.append(Phase(begin, end, kind, summed / np.linalg.norm(summed)))
    return phases


def released(phases: list[Phase], n_windows: int) -> BoolArray:
    """Shape (W,), bool: the windows of release phases."""
    mask = np.zeros(n_windows, dtype=bool)
    for phase in phases:
        mask[phase.start : phase.stop] = phase.kind == "release"
    return mask


def seconds(start_ns: int, end_ns: int, t0_ns: int) -> str:
    """A span as ``1.20-3.40 s`` from ``t0_ns``."""
    return f"{(start_ns - t0_ns) * 1e-9:.2f}-{(end_ns - t0_ns) * 1e-9:.2f} s"


def _span_ns(windows: Windows, start: int, stop: int, window_s: float) -> tuple[int, int]:  # noqa: ARG001
    return int(windows.start_ns[start]), int(windows.end_ns[stop - 1])


def _ambiguous(
    windows: Windows,
    groups: tuple[list[Phase], list[Phase]],
    where: str,
    t0_ns: int,
    window_s: float,
) -> AmbiguousPhasesError:
    parts = []
    for phases in groups:
        spans = [_span_ns(windows, p.start, p.stop, window_s) for p in phases]
        along = ", ".join(f"{x:+.2f}" for x in phases[0].direction)
        text = ", ".join(seconds(a, b, t0_ns) for a, b in spans)
        parts.append(f"{text} ({sum(map(len, phases))} windows) along ({along})")
    first = _span_ns(windows, groups[0][0].start, groups[0][0].stop, window_s)
    example = f"{(first[0] - t0_ns) * 1e-9:.2f}:{(first[1] - t0_ns) * 1e-9:.2f}"
    return AmbiguousPhasesError(
        f"{where}: it holds motions in opposite directions of similar length, {parts[0]} and "
        f"{parts[1]}: cannot tell which is the primitive; cut one out, e.g. "
        f"cprim learn {where}@{example}"
    )


def _undecided(main: Phase, agree: list[Phase], against: list[Phase]) -> bool:
    """Whether the phases against the main motion leave the primitive undecided."""
    agreeing, opposing = sum(map(len, agree)), sum(map(len, against))
    if main.kind == "contact":
        return agreeing < DOMINANCE * opposing
    return opposing > 0 and agreeing <= opposing


def _agreeing_lead_in(before: list[Phase], main: Phase, start: int) -> int:
    """First window of the primitive: ``start``, or earlier by an agreeing free lead-in.

    The hand bringing the tool onto the workpiece along the motion is the primitive's
    free-space part (the paper's desired direction moves the tool "either by free-space
    motion or by sliding"): the free-space phases just before the first agreeing contact
    phase stay while they move within ``LEAD_IN_MAX_DEG`` of the main motion, back to a
    release or a reverse.
    """
    for phase in reversed(before):
        if phase.kind != "free" or float(phase.direction @ main.direction) < _LEAD_IN_COS:
            break
        start = phase.start
    return start


def _reason(phase: Phase, main: Phase, kept: tuple[int, int], contact_from: int) -> str:
    """Why ``phase`` is cut (a key of :data:`REASONS`), or "" when it is the primitive."""
    if phase.kind == "release":
        return "release"
    if phase.stop <= kept[0]:
        return "lead_in"
    if phase.start >= kept[1]:
        return "lead_out"
    if float(phase.direction @ main.direction) <= 0.0:
        return "reverse"
    if phase.kind == "free" and main.kind == "contact" and phase.start >= contact_from:
        return "eased"
    return ""


def withdrawal_start(phases: list[Phase], max_retrace_deg: float) -> int:
    """Index of the first phase of the trailing withdrawal, ``len(phases)`` without one.

    The approach is the leading free-space phase, if the recording has one and something
    after it; the withdrawal, the longest run of trailing phases each moving within
    ``max_retrace_deg`` of the reversed approach (module docstring), and not the whole
    rest of the recording.
    """
    if len(phases) < 3 or phases[0].kind != "free":
        return len(phases)
    back = -phases[0].direction
    limit = math.cos(math.radians(max_retrace_deg))
    start = len(phases)
    while start > 2 and float(phases[start - 1].direction @ back) >= limit:
        start -= 1
    return start


def choose_primitive(
    windows: Windows,
    phases: list[Phase],
    where: str,
    t0_ns: int,
    window_s: float,
    *,
    max_retrace_deg: float = 40.0,
) -> PhaseChoice:
    """The windows that are the primitive, by the rule of the module docstring.

    Parameters
    ----------
    windows
        The windows of one demonstration.
    phases
        Its phases (:func:`split_phases`).
    where
        The demonstration's name for messages (its file).
    t0_ns
        Time of its first sample, for messages.
    window_s
        The window length, seconds.
    max_retrace_deg
        How far a withdrawal may move from the reversed approach (:func:`withdrawal_start`),
        degrees: twice the paper's alpha.

    Raises
    ------
    AmbiguousPhasesError
        When the phases against the main motion hold more than ``1 / DOMINANCE`` of the
        agreeing phases' windows.
    """
    tail = withdrawal_start(phases, max_retrace_deg)
    withdrawal, phases = phases[tail:], phases[:tail]
    candidates = [p for p in phases if p.kind == "contact"] or [
        p for p in phases if p.kind == "free"
    ]
    if not candidates:  # only releases: nothing to choose, keep everything but a withdrawal
        kept = np.ones(len(windows), dtype=bool)
        if withdrawal:
            kept[withdrawal[0].start :] = False
            return PhaseChoice(
                kept,
                [(*_span_ns(windows, withdrawal[0].start, len(windows), window_s), "withdrawal")],
            )
        return PhaseChoice(kept, [])
    main = max(candidates, key=len)
    # A release ends the primitive: the hand let go. Look no further than the releases
    # on either side of the main phase.
    at = phases.index(main)
    low = max((i for i in range(at) if phases[i].kind == "release"), default=-1)
    high = min((i for i in range(at, len(phases)) if phases[i].kind == "release"), default=None)
    between = [p for p in phases[low + 1 : high] if p in candidates]
    agree = [p for p in between if float(p.direction @ main.direction) > 0.0]
    against = [p for p in candidates if float(p.direction @ main.direction) <= 0.0]
    # Without contact, a person's lift-off after a free-space motion reverses it as a stroke
    # back would: only a reverse at least as long as the motion leaves it undecided.
    if _undecided(main, agree, against):
        raise _ambiguous(windows, (agree, against), where, t0_ns, window_s)
    first = _agreeing_lead_in(phases[low + 1 : phases.index(agree[0])], main, agree[0].start)
    last = agree[-1].stop
    keep = np.zeros(len(windows), dtype=bool)
    reasons: list[str] = []
    for phase in phases:
        reason = _reason(phase, main, (first, last), agree[0].stop)
        keep[phase.start : phase.stop] = not reason
        reasons.extend([reason] * len(phase))
    for phase in withdrawal:
        reasons.extend(["lead_out"] * len(phase))
    cut: list[tuple[int, int, str]] = []
    for i, reason in enumerate(reasons):
        if not reason:
            continue
        if cut and cut[-1][2] == reason and reasons[i - 1] == reason:
            cut[-1] = (cut[-1][0], _span_ns(windows, i, i + 1, window_s)[1], reason)
        else:
            cut.append((*_span_ns(windows, i, i + 1, window_s), reason))
    return PhaseChoice(keep, cut)


def cut_warning(choice: PhaseChoice, windows: Windows, where: str, t0_ns: int) -> str:
    """One line naming the span learned from and the spans cut.

    Parameters
    ----------
    choice
        The choice, with at least one span cut.
    windows
        The kept windows (``Windows.subset``): their span is the span learned from.
    where, t0_ns
        The demonstration's name and first sample time, for the message.
    """
    used = seconds(windows.start_ns_total, windows.end_ns_total, t0_ns)
    spans = ", ".join(f"{seconds(a, b, t0_ns)} ({REASONS[r]})" for a, b, r in choice.cut)
    return f"{where}: learned from {used}; cut {spans}"


def outlier_spans(
    windows: Windows, outlier: BoolArray, where: str, t0_ns: int, window_s: float
) -> str:
    """``FILE 0.00-1.20 s, 3.00-3.40 s``: the runs of windows where ``outlier`` is true."""
    spans: list[tuple[int, int]] = []
    for i in np.flatnonzero(outlier):
        start, end = _span_ns(windows, int(i), int(i) + 1, window_s)
        if spans and i > 0 and outlier[i - 1]:
            spans[-1] = (spans[-1][0], end)
        else:
            spans.append((start, end))
    return f"{where} " + ", ".join(seconds(a, b, t0_ns) for a, b in spans)
