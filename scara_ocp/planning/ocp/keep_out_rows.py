"""Keep-out zones in an OCP: clearance rows at every node, for either transcription.

At each node the tool point and the points along each link
(:func:`scara_ocp.planning.keep_out.clearance_expressions`) keep a clearance of at
least :data:`KEEP_OUT_MARGIN_M` from every zone of the task. The rows are appended to a
transcription's NLP after it is built, so the transcriptions stay as they are, and the
NLP is then solved symbolically (a cached or compiled solver knows no zones). Between
the nodes nothing is imposed: the margin is what covers the motion in between, and the
verification measures the clearance on the 1 kHz resampling.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ...model.kinematics import link_segments
from ...model.robot import Robot
from ..keep_out import clearance_expressions

KEEP_OUT_MARGIN_M = 0.005
"""m, the clearance the OCP keeps at its nodes from every keep-out zone."""


def add_keep_out_rows(transcription, robot: Robot, zones: tuple,
                      margin: float = KEEP_OUT_MARGIN_M) -> None:
    """Append the clearance rows of ``zones`` at every node to ``transcription`` (in place):
    its ``nlp["g"]``, ``lbg`` (``margin``, m), ``ubg`` (inf) and ``constraint_groups``
    (``"keep-out"`` per node)."""
    if not zones:
        return
    nlp = transcription.symbolic() if hasattr(transcription, "symbolic") else transcription.nlp
    w = nlp["x"]
    vertices = robot.functions["link_vertices"]
    radii = robot.description.link_radius
    segments = link_segments(robot.description)
    rows, groups, start = [], [], int(transcription.lbg.size)
    for k in range(transcription.intervals + 1):
        row = clearance_expressions(zones, vertices(transcription.positions_at(w, k)), radii,
                                    robot.n_joints, segments)
        groups.append(("keep-out", k, slice(start, start + row.shape[0])))
        start += row.shape[0]
        rows.append(row)
    count = start - int(transcription.lbg.size)
    transcription.nlp = {**nlp, "g": ca.vertcat(nlp["g"], *rows)}
    transcription.lbg = np.concatenate([transcription.lbg, np.full(count, float(margin))])
    transcription.ubg = np.concatenate([transcription.ubg, np.full(count, np.inf)])
    transcription.equality = list(transcription.equality) + [False] * count
    transcription.constraint_groups = list(transcription.constraint_groups) + groups


__all__ = ["KEEP_OUT_MARGIN_M", "add_keep_out_rows"]
