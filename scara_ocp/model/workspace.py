"""Where a robot's tool point can go: sampled reach, its bounding box, and a map of it.

The tool point's workspace is the image of the joint-limit box under the forward
kinematics, with the tool yaw left free. :func:`reach` samples it (a fixed random seed,
so every run draws the same figure) and bins it into a top-view map that the figures
draw, ``scara-ocp robot`` summarises and :func:`scara_ocp.planning.standard_cycle.standard_cycle` searches.
It is an approximation at the map's resolution, not an exact boundary; it does not say
whether a whole motion fits (the planners do), only which points the tool can reach.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SAMPLES = 40_000    # joint configurations: about 0.5 s of FK, a 1 cm map of a 1 m arm
CELLS = 120         # map cells along the longer horizontal side


@dataclass(frozen=True)
class Reach:
    """A sampled workspace.

    Attributes
    ----------
    points : (S, 3) ndarray
        Sampled tool points, world frame, m.
    low, high : (3,) ndarray
        The bounding box of the samples, m.
    x, y : (nx,), (ny,) ndarray
        Centres of the map's cells, m.
    reachable : (ny, nx) ndarray of bool
        Cells that hold a sample (closed over one cell, so that sampling gaps inside the
        workspace do not show as holes).
    """

    points: np.ndarray
    low: np.ndarray
    high: np.ndarray
    x: np.ndarray
    y: np.ndarray
    reachable: np.ndarray

    def contains(self, x: float, y: float) -> bool:
        """Whether the map's cell under (x, y) (m) is reachable; False off the map."""
        half = self.cell / 2
        i = int(np.searchsorted(self.x - half, x, side="right")) - 1
        j = int(np.searchsorted(self.y - half, y, side="right")) - 1
        # Beyond the last cell's far edge, searchsorted still gives the last cell.
        on_map = (0 <= i < self.x.size and 0 <= j < self.y.size
                  and x < self.x[-1] + half and y < self.y[-1] + half)
        return bool(on_map and self.reachable[j, i])

    @property
    def cell(self) -> float:
        """The map's cell size, m."""
        return float(self.x[1] - self.x[0]) if self.x.size > 1 else 0.0

    def radius_range(self, centre=(0.0, 0.0)) -> tuple[float, float]:
        """Smallest and largest horizontal distance (m) of a sample from ``centre``."""
        r = np.hypot(self.points[:, 0] - centre[0], self.points[:, 1] - centre[1])
        return float(r.min()), float(r.max())


def reach(robot, samples: int = SAMPLES, cells: int = CELLS, seed: int = 0) -> Reach:
    """Sample the tool point's workspace of ``robot`` within its position limits.

    Parameters
    ----------
    robot : Robot
    samples : int
        Joint configurations drawn uniformly in the position-limit box.
    cells : int
        Map cells along the longer horizontal side of the bounding box.
    seed : int
        Random seed: the same robot always gives the same map.
    """
    limits = np.asarray(robot.limits.position, dtype=float)
    rng = np.random.default_rng(seed)
    q = limits[:, 0] + (limits[:, 1] - limits[:, 0]) * rng.random((samples, robot.n_joints))
    # The corners of the box as well: the extremes of a SCARA often lie there.
    corners = np.array(np.meshgrid(*limits)).reshape(robot.n_joints, -1).T
    points = np.asarray(robot.fk(np.vstack([q, corners]))[0], dtype=float)
    low, high = points.min(axis=0), points.max(axis=0)
    size = max(high[0] - low[0], high[1] - low[1]) / cells
    nx = max(1, int(np.ceil((high[0] - low[0]) / size)))
    ny = max(1, int(np.ceil((high[1] - low[1]) / size)))
    i = np.clip(((points[:, 0] - low[0]) / size).astype(int), 0, nx - 1)
    j = np.clip(((points[:, 1] - low[1]) / size).astype(int), 0, ny - 1)
    hit = np.zeros((ny, nx), dtype=bool)
    hit[j, i] = True
    return Reach(points, low, high, low[0] + size * (np.arange(nx) + 0.5),
                 low[1] + size * (np.arange(ny) + 0.5), _close(hit))


def _close(mask: np.ndarray) -> np.ndarray:
    """Binary closing with a 3 × 3 square: fill one-cell sampling gaps, keep the edges.

    Outside the map counts as unreachable: the erosion pads with it, so a cell on the
    map's border that no sample hit is not kept just because the map ends there.
    """
    def dilate(m, outside):
        padded = np.pad(m, 1, constant_values=outside)
        return np.logical_or.reduce([padded[1 + a:padded.shape[0] - 1 + a,
                                            1 + b:padded.shape[1] - 1 + b]
                                     for a in (-1, 0, 1) for b in (-1, 0, 1)])
    grown = dilate(mask, False)
    return ~dilate(~grown, True) | mask


__all__ = ["CELLS", "Reach", "SAMPLES", "reach"]
