"""Physical sanity of the force: a passive environment does no positive work on the tool.

The force a demonstration must carry is the force of the environment on the tool,
gravity-compensated, in the base frame the pose's ``frame_id`` names. A passive environment
(rigid or springy surfaces with Coulomb friction) does no positive work on the tool while
it slides: the normal force is perpendicular to the motion and friction opposes it, so
``F . v <= 0``. The exception is a spring giving back the energy it stored (the release of
a press); :mod:`pipeline.phases` finds such phases, and they are not held against the force.

A recording in which most contact windows have clearly positive work has its force negated
(many datasets store the force the robot applies) or in the wrong frame (the wrench left
in the sensor frame): :func:`check_passivity` refuses it. A direction learned more than 90
degrees from the demonstrated motion is the same mistake seen at the end of the chain:
:func:`check_direction` refuses it when most demonstrations disagree with it.

Threshold. A window does clearly positive work when the part of its mean force ``F_m``
along its unit motion ``v_a`` exceeds what noise and the sensor's residual can put there:
``F_m . v_a > sin(POSITIVE_WORK_DEG) |F_m| + residual_n``. Two budgets:

- directions, an angle (in quadrature): the motion's direction from position noise 5e-5 m
  per axis at both ends of a window that moves 4 mm (2 cm/s, the slow end of a teacher's
  sliding speeds, docs/architecture.md#the-simulated-cell, over 0.2 s),
  ``sqrt(2) 5e-5 / 4e-3`` = 1.0 degree, and the force's from
  0.1 N of noise per sample averaged over 20 samples at the 2 N contact threshold, 0.6
  degree: 1.2 degrees, rounded up to 2;
- the residual, a force: a tared wrist sensor's bias, drift and gravity-compensation
  residual add a force of their own whatever the contact force is (0.3, 0.2 and up to
  0.5 N in :data:`pipeline.synthetic.person.HUMAN`, 0.62 N together); the learning allows
  :attr:`schemas.LearningParams.force_residual_n` (a quarter of ``contact_force_n``, 0.5 N).

Coulomb friction with mu = 0.25 gives ``F_m . v_a = -mu N``: well below it. A negated force
gives ``+mu N``: refused once the friction exceeds the residual (``N > 4 N`` at mu = 0.25);
surfaces with little friction (the real contour recordings, mu about 0.05) cannot show a
flipped sign this way.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from cprim.pipeline.errors import DirectionAgainstMotionError, ImplausibleForceError
from cprim.pipeline.windows import BoolArray, Windows
from cprim.schemas.arrays import FloatArray

#: Lean of the force towards the motion, from the perpendicular, that noise can give, degrees.
POSITIVE_WORK_DEG = 2.0
#: More than this share of contact windows doing positive work: the force is refused.
REFUSE_SHARE = 0.5
#: More than this share (but not above REFUSE_SHARE): the record carries a warning. The
#: real recordings reach 14 % at most (peg b_4); a force left in the sensor frame 46-62 %.
WARN_SHARE = 0.25
#: How the force must be given, quoted by every message of this module.
CONVENTION = (
    "the force must be the force of the environment on the tool, gravity-compensated, "
    "in the frame of the pose"
)


def positive_work(windows: Windows, residual_n: float) -> BoolArray:
    """Contact windows whose force does clearly positive work on the tool.

    Parameters
    ----------
    windows
        The windows of one demonstration.
    residual_n
        What the force may be off by after compensation, newtons
        (:attr:`schemas.LearningParams.force_residual_n`).

    Returns
    -------
    numpy.ndarray
        Shape (W,), bool: not free space and
        ``F_m . v_a > sin(POSITIVE_WORK_DEG) |F_m| + residual_n``.
    """
    force_norm_n = np.linalg.norm(windows.force_n, axis=1)
    along_n = np.einsum("ij,ij->i", windows.force_n, windows.direction)
    noise_n = np.sin(np.radians(POSITIVE_WORK_DEG)) * force_norm_n + residual_n
    leans = along_n > noise_n
    return np.asarray(~windows.free_space & leans)


def work_j(windows: Windows, window_s: float) -> FloatArray:
    """Work of the force on the tool in each window, joules.

    Parameters
    ----------
    windows
        The windows of one demonstration.
    window_s
        The window length they were cut with, seconds.

    Returns
    -------
    numpy.ndarray
        Shape (W,): ``F_m . v_a`` times the window's net displacement.
    """
    along_n = np.einsum("ij,ij->i", windows.force_n, windows.direction)
    return np.asarray(along_n * windows.speed_m_s * window_s)


@dataclass(frozen=True)
class Passivity:
    """How a demonstration's contact windows stand against passivity.

    Attributes
    ----------
    n_contact
        Contact windows.
    n_positive
        Contact windows doing clearly positive work that no release explains.
    """

    n_contact: int
    n_positive: int

    @property
    def share(self) -> float:
        """``n_positive / n_contact``; 0 without contact."""
        return self.n_positive / self.n_contact if self.n_contact else 0.0

    @property
    def finding(self) -> str:
        """``the force does positive work on the tool in 87 % of contact windows (13 of 15)``."""
        return (
            f"the force does positive work on the tool in {self.share * 100:.0f} % of contact "
            f"windows ({self.n_positive} of {self.n_contact})"
        )


def check_passivity(
    windows: Windows, released: BoolArray, where: str, residual_n: float
) -> Passivity:
    """Refuse a demonstration whose force does positive work in most contact windows.

    Parameters
    ----------
    windows
        The windows of one demonstration.
    released
        Shape (W,), bool: windows of release phases (a spring giving back stored energy),
        not held against the force.
    where
        The demonstration's name for the message (its file).

    Returns
    -------
    Passivity
        The counts, when at most ``REFUSE_SHARE`` of the contact windows break passivity.

    Raises
    ------
    ImplausibleForceError
        When more than ``REFUSE_SHARE`` of the contact windows break it.
    """
    contact = ~windows.free_space
    passivity = Passivity(
        n_contact=int(contact.sum()),
        n_positive=int((positive_work(windows, residual_n) & ~released).sum()),
    )
    if passivity.share > REFUSE_SHARE:
        raise ImplausibleForceError(
            f"{where}: {passivity.finding}: it looks negated or in the wrong frame; {CONVENTION}"
        )
    return passivity


def passivity_warning(passivity: Passivity, where: str) -> str | None:
    """A warning when more than ``WARN_SHARE`` of contact windows break passivity."""
    if passivity.share <= WARN_SHARE:
        return None
    return f"{where}: {passivity.finding}: check its sign and frame; {CONVENTION}"


def check_direction(
    direction: FloatArray, mean_directions: FloatArray, sources: Sequence[str]
) -> list[str]:
    """Refuse a direction more than 90 degrees from most demonstrations' mean motion.

    A primitive's direction is what the executor pushes along: a direction against the
    demonstrated motion would drive the tool back where the teacher came from. When the
    force is right this does not happen (the direction lies within alpha of the motion's
    side of the force's plane); it does when the force is negated or in another frame.

    Parameters
    ----------
    direction
        Shape (3,): the learned unit direction, base frame.
    mean_directions
        Shape (N, 3): each demonstration's unit mean motion, base frame.
    sources
        The N demonstrations' names.

    Returns
    -------
    list of str
        One warning per demonstration more than 90 degrees from the direction, when they
        are a minority.

    Raises
    ------
    DirectionAgainstMotionError
        When more than half of the demonstrations are.
    """
    cosine = np.clip(mean_directions @ direction, -1.0, 1.0)
    against = [int(i) for i in np.flatnonzero(cosine < 0.0)]
    angles = np.degrees(np.arccos(cosine))
    named = [f"{sources[i]} ({angles[i]:.0f} deg)" for i in against]
    if 2 * len(against) > len(sources):
        shown = ", ".join(f"{x:+.2f}" for x in direction)
        raise DirectionAgainstMotionError(
            f"the learned direction ({shown}) is more than 90 deg from the mean motion of "
            f"{len(against)} of {len(sources)} demonstrations: {', '.join(named)}; the "
            f"primitive would push against the demonstrated motion; {CONVENTION}"
        )
    return [
        f"the learned direction is {angles[i]:.0f} deg from the mean motion of {sources[i]}: "
        "it pushes against that demonstration; check it or remove it"
        for i in against
    ]
