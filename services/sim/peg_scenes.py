"""The scenes of the cell with orientation: a rigid peg, its workpiece and its starts.

Every workpiece is a union of box plates (:class:`~services.sim.plates.Plate`; boxes
collide analytically with the capsule and the box pegs, a mesh would collide as its convex
hull and fill the hole), base frame, z up, metres. The peg's frame (the *tool frame* of the
demonstrations) has its z axis along the peg, pointing from the tip to the sensor; its
origin is the F/T sensor, :attr:`PegShape.length_m` above the **tip** (the reference
point, ``(0, 0, -length_m)`` in the tool frame).

=================  =================================================================
``peg-chamfer``    a round peg (capsule, radius 5 mm) into a round hole: a 16-sided
                   polygon of apothem 5.15 mm (radial clearance 0.15 mm), 30 mm deep,
                   with a 45-degree chamfer 4 mm wide; starts 2.5 mm off the axis on
                   the chamfer and tilted 8 degrees
``peg-square``     a square peg (box, half-width 8 mm) into a square hole of half-width
                   8.25 mm (clearance 0.25 mm a side), 30 mm deep, 45-degree chamfer
                   4 mm wide; starts turned 10 degrees in yaw, its corners on the chamfer
``plate-tilted``   the square peg's flat end onto a plate tilted 10 degrees about x
                   (rising towards +y), the peg starting upright on its edge
=================  =================================================================

The hole's walls stop at its mouth and the chamfer's plates start there (no overlap
inwards, which would close the hole). With the clearance ``c`` and the depth ``D``, a
seated peg (its tip on the bottom) can tilt at most about ``2 c / (D - r)``: 0.66 degrees in
the round hole.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from cprim.schemas.arrays import FloatArray
from cprim.services.errors import UnknownSceneError
from cprim.services.sim.plates import Plate, ring

#: Peg length, tip to sensor, and mass.
PEG_LENGTH_M = 0.06
PEG_MASS_KG = 0.2
ROUND_RADIUS_M = 0.005
SQUARE_HALF_M = 0.008
CLEARANCE_M = 0.00015
SQUARE_CLEARANCE_M = 0.00025
HOLE_DEPTH_M = 0.03
CHAMFER_M = 0.004
ROUND_SIDES = 16
#: Start errors of the teacher's demonstrations.
START_OFFSET_M = 0.0025
START_TILT_DEG = 8.0
START_YAW_DEG = 10.0
PLATE_TILT_DEG = 10.0
#: The peg starts this far above its first contact (it is lowered onto the workpiece).
START_GAP_M = 0.0002
UP = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class PegShape:
    """The peg: a capsule (``round``) or a box (``square``), tip at its frame's origin.

    Attributes
    ----------
    kind
        ``"round"`` or ``"square"``.
    size_m
        Radius of the capsule, or half-width of the box, metres.
    length_m
        Tip to sensor (the top of the peg), metres.
    mass_kg
        Mass (gravity is compensated).
    """

    kind: str
    size_m: float
    length_m: float = PEG_LENGTH_M
    mass_kg: float = PEG_MASS_KG

    def mjcf(self) -> str:
        """The ``<geom>`` of the peg in its body frame (the tip at the origin)."""
        if self.kind == "round":
            top = self.length_m - self.size_m
            return (
                f'<geom name="peg" type="capsule" fromto="0 0 0 0 0 {top:.9g}" '
                f'size="{self.size_m:.9g}" mass="{self.mass_kg:.9g}" rgba="0.9 0.4 0.1 1"/>'
            )
        half = 0.5 * self.length_m
        return (
            f'<geom name="peg" type="box" pos="0 0 {half:.9g}" size="{self.size_m:.9g} '
            f'{self.size_m:.9g} {half:.9g}" mass="{self.mass_kg:.9g}" rgba="0.9 0.4 0.1 1"/>'
        )

    @property
    def tip_in_tool_m(self) -> FloatArray:
        """The tip (the reference point) in the tool frame (origin at the sensor), metres."""
        return np.array([0.0, 0.0, -self.length_m])


#: A start: the tip's position (metres, base frame, before lowering) and the orientation.
PegStart = tuple[FloatArray, FloatArray]


@dataclass(frozen=True)
class PegScene:
    """A scene of the cell with orientation (module docstring).

    Attributes
    ----------
    name, description
        Registry name and a line for people.
    plates
        The workpiece, base frame.
    peg
        The peg.
    goal_tip_m
        Shape (3,): where the tip rests when seated, or ``None`` (no position goal).
    goal_axis
        Shape (3,): the peg's axis (tool z) at the goal, unit, base frame.
    push_direction
        Shape (3,): unit direction the teacher pushes in.
    duration_s
        Longest demonstration, seconds.
    spread
        The i-th default start of the teacher (tip above the workpiece, orientation xyzw).
    sample
        A random start from a generator.
    yaw_period_deg
        The peg's symmetry about its axis (90 for the square peg), or ``None`` (round).
    """

    name: str
    description: str
    plates: tuple[Plate, ...]
    peg: PegShape
    goal_tip_m: FloatArray | None
    goal_axis: FloatArray
    push_direction: FloatArray
    duration_s: float
    spread: Callable[[int], PegStart]
    sample: Callable[[np.random.Generator], PegStart]
    yaw_period_deg: float | None = None

    def tilt_deg(self, orientation_xyzw: FloatArray) -> float:
        """Angle between the peg's axis and the goal axis, degrees."""
        axis = Rotation.from_quat(orientation_xyzw).apply(UP)
        cosine = float(np.clip(axis @ self.goal_axis, -1.0, 1.0))
        return math.degrees(math.acos(cosine))

    def yaw_error_deg(self, orientation_xyzw: FloatArray) -> float:
        """The square peg's yaw from the nearest aligned yaw, degrees (0 for a round peg)."""
        if self.yaw_period_deg is None:
            return 0.0
        x_axis = Rotation.from_quat(orientation_xyzw).apply([1.0, 0.0, 0.0])
        yaw = math.degrees(math.atan2(float(x_axis[1]), float(x_axis[0])))
        period = self.yaw_period_deg
        return abs((yaw + 0.5 * period) % period - 0.5 * period)

    def goal_distance_m(self, tip_m: FloatArray) -> float:
        """Distance of the tip to its seated position, metres (``nan`` without one)."""
        if self.goal_tip_m is None:
            return math.nan
        return float(np.linalg.norm(tip_m - self.goal_tip_m))

    def mjcf(self) -> str:
        """The workpiece's ``<geom>`` elements."""
        return "\n    ".join(plate.mjcf(f"plate{i}") for i, plate in enumerate(self.plates))


def _walls(sides: int, apothem_m: float, depth_m: float) -> list[Plate]:
    """Vertical walls of a polygonal hole around the z axis, from z = 0 to ``depth_m``."""
    half_t = 1.02 * apothem_m * math.tan(math.pi / sides)
    plates = []
    for k in range(sides):
        azimuth = 2.0 * math.pi * k / sides
        radial = np.array([math.cos(azimuth), math.sin(azimuth), 0.0])
        lateral = np.array([-math.sin(azimuth), math.cos(azimuth), 0.0])
        centre = apothem_m * radial + 0.5 * depth_m * UP
        # normal = up x lateral = -radial: towards the axis.
        plates.append(Plate(centre, UP.copy(), lateral, 0.5 * depth_m, half_t))
    return plates


def hole_plates(sides: int, apothem_m: float) -> list[Plate]:
    """A hole of ``sides`` walls: bottom at z = 0, walls, a 45-degree chamfer, a top face."""
    mouth = apothem_m + CHAMFER_M
    top = HOLE_DEPTH_M + CHAMFER_M
    bottom = Plate(np.zeros(3), np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]), 0.02, 0.02)
    chamfer = ring(
        sides=sides,
        slope_rad=math.radians(45.0),
        inner_radius_m=apothem_m,
        outer_radius_m=mouth,
        inner_height_m=HOLE_DEPTH_M,
        overlap_m=0.0,
    )
    face = ring(
        sides=sides,
        slope_rad=0.0,
        inner_radius_m=mouth,
        outer_radius_m=0.04,
        inner_height_m=top,
        overlap_m=0.0,
    )
    return [bottom, *_walls(sides, apothem_m, HOLE_DEPTH_M), *chamfer, *face]


def _quat(rotvec: FloatArray) -> FloatArray:
    quat: FloatArray = Rotation.from_rotvec(rotvec).as_quat()
    return quat


def _azimuth(angle_rad: float) -> FloatArray:
    return np.array([math.cos(angle_rad), math.sin(angle_rad), 0.0])


def _peg_chamfer() -> PegScene:
    peg = PegShape("round", ROUND_RADIUS_M)
    above = HOLE_DEPTH_M + CHAMFER_M + 0.01

    def start(azimuth: float, tilt_azimuth: float, offset: float, tilt_deg: float) -> PegStart:
        tip = offset * _azimuth(azimuth) + above * UP
        return tip, _quat(math.radians(tilt_deg) * _azimuth(tilt_azimuth))

    def spread(index: int) -> PegStart:
        # Offsets on perpendicular sides, each tilted about its offset's direction: the
        # tilt axes alternate between x and y.
        azimuth = 0.5 * math.pi * index
        return start(azimuth, azimuth, START_OFFSET_M, START_TILT_DEG)

    def sample(rng: np.random.Generator) -> PegStart:
        return start(
            rng.uniform(0, 2 * math.pi),
            rng.uniform(0, 2 * math.pi),
            rng.uniform(0.0, START_OFFSET_M),
            rng.uniform(0.0, START_TILT_DEG),
        )

    return PegScene(
        name="peg-chamfer",
        description="round peg into a chamfered hole (0.15 mm clearance), offset and tilted",
        plates=tuple(hole_plates(ROUND_SIDES, ROUND_RADIUS_M + CLEARANCE_M)),
        peg=peg,
        goal_tip_m=np.array([0.0, 0.0, ROUND_RADIUS_M]),
        goal_axis=UP.copy(),
        push_direction=-UP,
        duration_s=6.0,
        spread=spread,
        sample=sample,
    )


def _peg_square() -> PegScene:
    peg = PegShape("square", SQUARE_HALF_M)
    above = HOLE_DEPTH_M + CHAMFER_M + 0.01

    def start(yaw_deg: float, offset_m: FloatArray) -> PegStart:
        return offset_m + above * UP, _quat(math.radians(yaw_deg) * UP)

    def spread(index: int) -> PegStart:
        sign = 1.0 if index % 2 == 0 else -1.0
        offset = 0.0002 * _azimuth(0.5 * math.pi * index)
        return start(sign * START_YAW_DEG, offset)

    def sample(rng: np.random.Generator) -> PegStart:
        offset = rng.uniform(0.0, 0.001) * _azimuth(rng.uniform(0, 2 * math.pi))
        return start(rng.uniform(-START_YAW_DEG, START_YAW_DEG), offset)

    return PegScene(
        name="peg-square",
        description="square peg into a chamfered square hole, turned in yaw",
        plates=tuple(hole_plates(4, SQUARE_HALF_M + SQUARE_CLEARANCE_M)),
        peg=peg,
        goal_tip_m=np.zeros(3),
        goal_axis=UP.copy(),
        push_direction=-UP,
        duration_s=6.0,
        spread=spread,
        sample=sample,
        yaw_period_deg=90.0,
    )


def _plate_tilted() -> PegScene:
    peg = PegShape("square", SQUARE_HALF_M)
    tilt = math.radians(PLATE_TILT_DEG)
    normal = np.array([0.0, -math.sin(tilt), math.cos(tilt)])
    slope = np.array([0.0, math.cos(tilt), math.sin(tilt)])
    plate = Plate(np.zeros(3), np.array([1.0, 0.0, 0.0]), slope, 0.05, 0.05)
    above = 0.03

    def spread(index: int) -> PegStart:
        shift = 0.01 * (index % 3 - 1)
        yaw = 5.0 * (index % 2)
        return np.array([shift, 0.0, above]), _quat(math.radians(yaw) * UP)

    def sample(rng: np.random.Generator) -> PegStart:
        shift = rng.uniform(-0.02, 0.02, 2)
        yaw = math.radians(rng.uniform(-45.0, 45.0))
        return np.array([shift[0], shift[1], above]), _quat(yaw * UP)

    return PegScene(
        name="plate-tilted",
        description="square peg's flat end aligned onto a plate tilted 10 degrees about x",
        plates=(plate,),
        peg=peg,
        goal_tip_m=None,
        goal_axis=normal,
        push_direction=-UP,
        duration_s=4.0,
        spread=spread,
        sample=sample,
        yaw_period_deg=None,
    )


#: The scenes with orientation by name.
PEG_SCENES: dict[str, Callable[[], PegScene]] = {
    "peg-chamfer": _peg_chamfer,
    "peg-square": _peg_square,
    "plate-tilted": _plate_tilted,
}


def build_peg_scene(name: str) -> PegScene:
    """The scene with orientation of that name.

    Raises
    ------
    UnknownSceneError
        If there is none.
    """
    try:
        builder = PEG_SCENES[name]
    except KeyError:
        raise UnknownSceneError(
            f"unknown peg scene {name!r}: known are {', '.join(PEG_SCENES)}"
        ) from None
    return builder()
