"""Tests of scara_ocp/model/workspace.py: the sampled reach of the irb910sc (no rail: an
annulus about its shoulder) against its closed-form radii and heights, the map's cells,
and the one-cell closing of the map, on masks drawn by hand."""

import math

import numpy as np
import pytest

import scara_ocp
from scara_ocp.model.workspace import _close, reach

L1, L2 = 0.4, 0.25                       # m, the irb910sc's arms
ELBOW = math.radians(150.0)              # its elbow (axis2) range is ±150°
INNER = math.sqrt(L1**2 + L2**2 + 2 * L1 * L2 * math.cos(ELBOW))   # folded: 0.222 m
SAMPLES, CELLS = 4000, 60                # a coarse map: 2.2 cm cells


@pytest.fixture(scope="module")
def irb():
    robot = scara_ocp.load_robot("irb910sc")
    return robot, reach(robot, samples=SAMPLES, cells=CELLS)


def test_radii_and_heights_are_the_closed_forms(irb):
    _, workspace = irb
    smallest, largest = workspace.radius_range()
    # The folded arm is a corner of the joint box, sampled exactly (rounding only). The
    # stretched arm (elbow 0) is not: the nearest of 4000 uniform elbow samples over 300°
    # is ~0.1° off, which shortens the reach by L1 L2 (0.1°)² / (2 · 0.65) ≈ 2e-7 m; 1e-4
    # allows for a tenfold sparser draw.
    assert smallest == pytest.approx(INNER, abs=1e-12)
    assert L1 + L2 - 1e-4 <= largest <= L1 + L2 + 1e-12
    # z = 0.2 − axis3 over the 0..0.18 m stroke: both ends are corners.
    assert workspace.low[2] == pytest.approx(0.02, abs=1e-12)
    assert workspace.high[2] == pytest.approx(0.2, abs=1e-12)
    # Everything within the annulus: no point beyond the stretched arm's reach.
    assert np.all(np.hypot(workspace.points[:, 0], workspace.points[:, 1]) <= L1 + L2 + 1e-12)


def test_the_map_covers_the_box_in_square_cells(irb):
    _, workspace = irb
    size = max(workspace.high[:2] - workspace.low[:2]) / CELLS
    assert workspace.cell == pytest.approx(size, rel=1e-12)
    assert workspace.reachable.shape == (workspace.y.size, workspace.x.size)
    assert max(workspace.x.size, workspace.y.size) == CELLS
    assert workspace.x[0] == pytest.approx(workspace.low[0] + size / 2, rel=1e-12)
    assert workspace.points.shape == (SAMPLES + 2**4, 3)     # the samples and 16 corners


@pytest.mark.parametrize("x, y, inside", [
    (0.45, 0.0, True), (0.0, 0.45, True), (-0.3, -0.3, True),   # within the annulus
    (0.0, 0.0, False), (0.1, 0.05, False),                       # inside the inner radius
    (2.0, 0.0, False), (0.0, 2.0, False),                        # beyond the far edges
    (-2.0, 0.0, False), (0.0, -2.0, False),                      # ... and the near ones
], ids=["front", "side", "behind", "shoulder", "inner-hole", "beyond-x", "beyond-y",
        "before-x", "before-y"])
def test_contains(irb, x, y, inside):
    # A point 2 cells (4.4 cm) from either radius is surely in or out of a 2.2 cm map.
    _, workspace = irb
    radius = math.hypot(x, y)
    assert inside == (INNER + 0.044 < radius < L1 + L2 - 0.044)   # the cases are clear
    # The case beyond the far edge once gave the last cell's answer (x at 0.64 m).
    assert workspace.contains(x, y) is inside


def test_the_same_seed_gives_the_same_map(irb):
    robot, workspace = irb
    again = reach(robot, samples=SAMPLES, cells=CELLS)
    np.testing.assert_array_equal(again.reachable, workspace.reachable)
    other = reach(robot, samples=SAMPLES, cells=CELLS, seed=1)
    assert not np.array_equal(other.points, workspace.points)


def test_closing_fills_one_cell_gaps_and_keeps_the_edges():
    mask = np.zeros((13, 13), dtype=bool)
    mask[2:7, 2:7] = True
    mask[4, 4] = False                     # a one-cell gap inside: filled
    mask[6, 4] = False                     # a notch in the edge: filled
    mask[10, 10] = True                    # a lone sample, three cells off: kept, not grown
    expected = np.zeros((13, 13), dtype=bool)
    expected[2:7, 2:7] = True
    expected[10, 10] = True
    np.testing.assert_array_equal(_close(mask), expected)
    # A hole wider than the 3 × 3 square stays open.
    ring = np.zeros((11, 11), dtype=bool)
    ring[2:9, 2:9] = True
    ring[4:7, 4:7] = False
    np.testing.assert_array_equal(_close(ring), ring)


def test_closing_treats_the_outside_of_the_map_as_unreachable():
    # A block in the corner: the unsampled cells beside it on the map's border stay
    # unreachable (they were filled when the erosion padded with "reachable").
    mask = np.zeros((6, 6), dtype=bool)
    mask[0:3, 0:3] = True
    np.testing.assert_array_equal(_close(mask), mask)
    # A one-cell notch in the map's border row is not filled: only the outside lies
    # beyond it, and the outside is not reachable.
    edge = np.zeros((5, 7), dtype=bool)
    edge[0:3, :] = True
    edge[0, 3] = False
    np.testing.assert_array_equal(_close(edge), edge)
