"""Keep-out zones: where neither the tool point nor the arm may go.

Two shapes, in the world frame: a vertical :class:`Cylinder` (a column, a feeder) and an
axis-aligned :class:`Box` (a fixture, a wall). Each gives the signed distance of points
to it, m (negative inside), in numbers (the verification) or as a CasADi expression (the
OCP's rows).

A zone contains a point where its signed distance is below 0 (:data:`INSIDE_BELOW_M`): its
surface is outside, as the verification counts a clearance of 0 as clear. That is the
one rule of a stop in a zone (the tasks' check) and of a body part in one; the exported C
planner applies it with the same comparison to the same arithmetic (the CasADi
expressions below with ``smoothing=0``, generated to C), so that a stop on a zone's
surface, or a rounding error inside or outside it, gets the same answer there and here.

The robot's body is the tool point and its links. Link ``i`` (moved by joint ``i``) follows
the DH geometry: the polyline ``O_i → E_i → O_{i+1}`` from the origin of its joint frame
up (or down) the joint's axis by the offset ``b``, then along the common normal by the
length ``a`` to the next frame's origin (:meth:`Robot.link_vertices`, the one source of
this geometry for the OCP's rows, the verification and the figures). The column along
the axis is part of the link's body (the joint housing is there), with the same radius:
each segment is a capsule of the link's radius (``[joints.link] radius`` in the robot
file, default :data:`scara_ocp.model.description.DEFAULT_LINK_RADIUS_M`). A chain read
from a URDF is split the same way along each joint's axis.

A link's clearance is the smallest signed distance of its two segments less its radius:
exact, because a zone is convex, so its signed distance is convex along a segment and a
golden-section search finds the minimum (:func:`segment_minimum`, :data:`GOLDEN_STEPS`;
the verification and the checks of the stops, and the exported C planner's checks the
same way). The OCP's rows, which must be smooth, measure :data:`POINTS_PER_LINK` points
along each segment instead (:func:`clearance_expressions`): between two of them (up to
an eighth of the segment apart) a zone narrower than their spacing can reach a link that
the rows see clear, and the verification then finds it. Nothing here plans or judges.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

POINTS_PER_LINK = 9
"""Points along each link segment of the OCP's rows, both ends included."""
GOLDEN_STEPS = 40
"""Golden-section steps of :func:`segment_minimum`, one distance each: the bracket shrinks to
0.618^40 ≈ 4e-9 of the segment, so the minimum found is within a few nanometres on any
arm (the distance changes by at most the bracket's length within it)."""
INVERSE_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0
"""1/φ, the golden section's shrink factor per step."""
SMOOTHING_M = 1e-6
"""m, the ε of sqrt(x² + ε²) that keeps the OCP's distance rows differentiable at 0."""
INSIDE_BELOW_M = 0.0
"""m: a point is inside a zone where its signed distance is below this (``d < 0``), on
its surface (``d == 0``) outside; the C planner's checks compare ``< 0.0`` too."""


def _positive(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or value <= 0:
        raise ValueError(f"{name}: expected a positive length (m), got {value!r}")
    return float(value)


def _vector(value: Any, size: int, name: str) -> tuple[float, ...]:
    array = np.asarray(value, dtype=float) if not isinstance(value, str) else np.array([])
    if array.shape != (size,) or not np.all(np.isfinite(array)):
        raise ValueError(f"{name}: expected {size} finite coordinates (m), got {value!r}")
    return tuple(float(v) for v in array)


@dataclass(frozen=True)
class Cylinder:
    """A vertical cylinder: ``center`` (2,) x, y m, ``radius`` m > 0, ``z`` (2,) its bottom
    and top, m, bottom < top."""

    center: tuple[float, float]
    radius: float
    z: tuple[float, float]

    def __post_init__(self):
        object.__setattr__(self, "center", _vector(self.center, 2, "center"))
        object.__setattr__(self, "radius", _positive(self.radius, "radius"))
        object.__setattr__(self, "z", _vector(self.z, 2, "z"))
        if self.z[0] >= self.z[1]:
            raise ValueError(f"z: expected bottom < top, got {list(self.z)}")

    def describe(self) -> str:
        return (f"cylinder at {list(self.center)} m, radius {self.radius:g} m, "
                f"z {list(self.z)} m")

    def signed_distance(self, points: Any) -> np.ndarray:
        """(K,) m from (K, 3) points, negative inside."""
        points = np.atleast_2d(np.asarray(points, dtype=float))
        # sqrt(dx² + dy²), not hypot: the arithmetic of distance_expression, bit for bit.
        dx, dy = points[:, 0] - self.center[0], points[:, 1] - self.center[1]
        radial = np.sqrt(dx * dx + dy * dy) - self.radius
        vertical = np.maximum(self.z[0] - points[:, 2], points[:, 2] - self.z[1])
        return _box_like(np.stack([radial, vertical], axis=1))

    def contains(self, point: Any) -> bool:
        """Whether the (3,) ``point``, m, is inside (:data:`INSIDE_BELOW_M`)."""
        return bool(self.signed_distance(point)[0] < INSIDE_BELOW_M)

    def distance_expression(self, point: Any, smoothing: float = SMOOTHING_M) -> Any:
        """The distance of a symbolic (3,) point, m, negative inside: with ``smoothing``
        ε > 0 (the OCP's rows) smooth outside the zone's top and bottom faces' rims and
        within about ε of :meth:`signed_distance`; with 0 its exact arithmetic."""
        dx, dy = point[0] - self.center[0], point[1] - self.center[1]
        squares = dx * dx + dy * dy
        radial = ca.sqrt(squares + smoothing**2 if smoothing else squares) - self.radius
        vertical = ca.fmax(self.z[0] - point[2], point[2] - self.z[1])
        return _box_like_expression([radial, vertical], smoothing)


@dataclass(frozen=True)
class Box:
    """An axis-aligned box between ``min`` (3,) and ``max`` (3,) corners, m, min < max."""

    min: tuple[float, float, float]
    max: tuple[float, float, float]

    def __post_init__(self):
        object.__setattr__(self, "min", _vector(self.min, 3, "min"))
        object.__setattr__(self, "max", _vector(self.max, 3, "max"))
        if any(a >= b for a, b in zip(self.min, self.max)):
            raise ValueError(f"min, max: expected min < max in x, y and z, got "
                             f"{list(self.min)} and {list(self.max)}")

    def describe(self) -> str:
        return f"box from {list(self.min)} to {list(self.max)} m"

    def signed_distance(self, points: Any) -> np.ndarray:
        """(K,) m from (K, 3) points, negative inside."""
        points = np.atleast_2d(np.asarray(points, dtype=float))
        low, high = np.array(self.min), np.array(self.max)
        return _box_like(np.maximum(low - points, points - high))

    def contains(self, point: Any) -> bool:
        """Whether the (3,) ``point``, m, is inside (:data:`INSIDE_BELOW_M`)."""
        return bool(self.signed_distance(point)[0] < INSIDE_BELOW_M)

    def distance_expression(self, point: Any, smoothing: float = SMOOTHING_M) -> Any:
        """The distance of a symbolic (3,) point, m, negative inside: smooth outside its
        edges with ``smoothing`` ε > 0 (the OCP's rows), exact with 0."""
        return _box_like_expression([ca.fmax(self.min[i] - point[i], point[i] - self.max[i])
                                     for i in range(3)], smoothing)


Zone = Cylinder | Box


def _box_like(gaps: np.ndarray) -> np.ndarray:
    """Signed distance from per-axis gaps (K, m): the length of the positive part outside,
    the largest (negative) gap inside."""
    outside = np.linalg.norm(np.maximum(gaps, 0.0), axis=1)
    return outside + np.minimum(gaps.max(axis=1), 0.0)


def _box_like_expression(gaps: list, smoothing: float) -> Any:
    squares = sum(ca.fmax(g, 0.0)**2 for g in gaps)
    outside = ca.sqrt(squares + smoothing**2) - smoothing if smoothing else ca.sqrt(squares)
    largest = gaps[0]
    for g in gaps[1:]:
        largest = ca.fmax(largest, g)
    return outside + ca.fmin(largest, 0.0)


def zone_from_table(table: dict) -> Zone:
    """A zone from its study-file table (``shape = "cylinder"`` or ``"box"``).

    Raises
    ------
    ValueError
        Naming the field (``"shape: ..."``, ``"radius: ..."``).
    """
    shape = table.get("shape")
    keys = {"cylinder": {"shape", "center", "radius", "z"}, "box": {"shape", "min", "max"}}
    if shape not in keys:
        raise ValueError(f'shape: expected "cylinder" or "box", got {shape!r}')
    for key in table:
        if key not in keys[shape]:
            raise ValueError(f"{key}: unknown field of a {shape} (expected one of "
                             f"{', '.join(sorted(keys[shape]))})")
    for key in sorted(keys[shape] - {"shape"}):
        if key not in table:
            raise ValueError(f"{key}: missing required field")
    if shape == "cylinder":
        return Cylinder(table["center"], table["radius"], table["z"])
    return Box(table["min"], table["max"])


def zones_as_dict(zones: tuple) -> dict[str, Any]:
    """``{"keep_out": [...]}``, the zones as plain values for a summary (the tables
    :func:`zone_from_table` reads), or nothing without zones (as before them)."""
    if not zones:
        return {}
    return {"keep_out": [{"shape": type(z).__name__.lower(),
                          **{k: list(v) if isinstance(v, tuple) else v
                             for k, v in vars(z).items()}} for z in zones]}


def _fractions() -> np.ndarray:
    """(2 POINTS_PER_LINK,) where a link's points lie: POINTS_PER_LINK along each of its two
    segments, 0–1 along the first (the column), 1–2 along the second."""
    along = np.linspace(0.0, 1.0, POINTS_PER_LINK)
    return np.concatenate([along, 1.0 + along])


def _point_on_link(start: Any, elbow: Any, end: Any, fraction: float) -> Any:
    """The point at ``fraction`` (0–2, :func:`_fractions`) along the polyline start → elbow
    → end; numbers or CasADi expressions alike."""
    if fraction <= 1.0:
        return start + fraction * (elbow - start)
    return elbow + (fraction - 1.0) * (end - elbow)


def segment_minimum(zone: Zone, start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """(M,) the smallest signed distance of ``zone`` along M segments ``start`` → ``end``
    ((M, 3) m each), m, negative where a segment enters it.

    Exact: a convex zone's signed distance is convex along a line, so :data:`GOLDEN_STEPS`
    steps of a golden-section search on the fraction along the segment bracket its
    minimum, and the ends are compared too. The exported C planner's ``segment_minimum``
    takes the same steps.
    """
    start, end = (np.atleast_2d(np.asarray(v, dtype=float)) for v in (start, end))
    along = end - start

    def at(fraction):
        return zone.signed_distance(start + fraction[:, None] * along)

    low, high = np.zeros(len(start)), np.ones(len(start))
    left, right = high - INVERSE_GOLDEN, low + INVERSE_GOLDEN
    at_left, at_right = at(left), at(right)
    for _ in range(GOLDEN_STEPS):
        # The minimum is in [low, right] (right ← left, a new left), else in [left, high]
        # (left ← right, a new right): one new distance per step.
        lower = at_left < at_right
        high, low = np.where(lower, right, high), np.where(lower, low, left)
        new = np.where(lower, high - INVERSE_GOLDEN * (high - low),
                       low + INVERSE_GOLDEN * (high - low))
        value = at(new)
        left, right = np.where(lower, new, right), np.where(lower, left, new)
        at_left, at_right = (np.where(lower, value, at_right),
                             np.where(lower, at_left, value))
    return np.minimum.reduce([at_left, at_right, at(np.zeros(len(start))),
                              at(np.ones(len(start)))])


def clearances(zones: tuple, vertices: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """(K, Z, L + 1) clearance, m: per sample, zone and body part (the L links, the
    smallest distance of their two segments (:func:`segment_minimum`) less their radii
    (L,), m, then the tool point, the last vertex), negative where it is inside the zone;
    ``vertices`` (K, 2L + 1, 3) m from :meth:`Robot.link_vertices`."""
    vertices = np.asarray(vertices, dtype=float)
    count, links = vertices.shape[0], (vertices.shape[1] - 1) // 2
    starts, elbows, ends = (vertices[:, k:-1 if k < 2 else None:2, :].reshape(-1, 3)
                            for k in range(3))
    tool = vertices[:, -1, :]
    out = np.empty((count, len(zones), links + 1))
    for z, zone in enumerate(zones):
        column = segment_minimum(zone, starts, elbows).reshape(count, links)
        arm = segment_minimum(zone, elbows, ends).reshape(count, links)
        out[:, z, :links] = np.minimum(column, arm) - np.asarray(radii)[None, :]
        out[:, z, links] = zone.signed_distance(tool)
    return out


def body_part(index: int, joint_names: Any) -> str:
    """The name of body part ``index`` of :func:`clearances`' last axis: ``"link <joint>"``
    (the link moved by that joint) or ``"tool"``."""
    return "tool" if index == len(joint_names) else f"link {joint_names[index]}"


def clearance_expressions(zones: tuple, vertices: Any, radii: Any, links: int,
                          segments: Any = None, smoothing: float = SMOOTHING_M) -> Any:
    """The OCP's clearance rows at one node, m: per zone, each of the link points
    (:data:`POINTS_PER_LINK` per segment) less its link's radius, and the tool point;
    ``vertices`` the (3, 2L + 1) symbolic output of ``link_vertices``; ``smoothing`` as in
    the zones' ``distance_expression``.

    ``segments`` (L pairs of bool, :func:`scara_ocp.model.kinematics.link_segments`), if
    given, says which of each link's column and arm have a length: the points of one
    without are left out (each repeats a kept point of the same link, the end of the
    other segment; a link with neither keeps its vertex), so the rows are the same
    constraints, fewer.
    """
    columns = [vertices[:, k] for k in range(2 * links + 1)]
    segments = ((True, True),) * links if segments is None else segments
    fractions = _fractions()
    rows = []
    for zone in zones:
        for i in range(links):
            start, elbow, end = columns[2 * i:2 * i + 3]
            # By position, not value: 1.0 ends the column and starts the arm, so a link
            # without a column keeps its arm's first point (its own radius there).
            kept = [f for k, f in enumerate(fractions)
                    if segments[i][0 if k < POINTS_PER_LINK else 1]] or [0.0]
            for fraction in kept:
                point = _point_on_link(start, elbow, end, float(fraction))
                rows.append(zone.distance_expression(point, smoothing) - float(radii[i]))
        rows.append(zone.distance_expression(columns[-1], smoothing))
    return ca.vertcat(*rows)


__all__ = ["Box", "Cylinder", "GOLDEN_STEPS", "INSIDE_BELOW_M", "INVERSE_GOLDEN",
           "POINTS_PER_LINK", "Zone", "body_part", "clearance_expressions", "clearances",
           "segment_minimum", "zone_from_table"]
