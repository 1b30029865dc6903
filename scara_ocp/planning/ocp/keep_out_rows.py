"""Keep-out zones in an OCP: clearance rows at every node, for either transcription.

At each node the tool point and the points along each link
(:func:`scara_ocp.planning.keep_out.clearance_expressions`) keep a clearance of at
least :data:`KEEP_OUT_MARGIN_M` from every zone of the task. The rows of one node are a
small SX function of its joint positions (:func:`clearance_function`), mapped over the
nodes: the NLP holds one call of the mapped function, not N + 1 copies of its
expression, so that CasADi's generated C of an NLP with zones stays the size of one
node's rows (the exported C planner's zones).
The rows are appended to a transcription's NLP after it is built, so the
transcriptions stay as they are, and the NLP is then solved symbolically (a cached or
compiled solver knows no zones). Between the nodes nothing is imposed: the margin covers
small moves between two nodes, not long ones, so the verification measures the
clearance on the 1 kHz resampling and gives a motion that enters a zone the status
``keep_out`` (:func:`scara_ocp.verification.clearance.flag_zone_crossing`).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ...model.kinematics import link_segments
from ...model.robot import Robot
from ..keep_out import SMOOTHING_M, clearance_expressions

KEEP_OUT_MARGIN_M = 0.005
"""m, the clearance the OCP keeps at its nodes from every keep-out zone."""


def clearance_function(robot: Robot, zones: tuple, name: str = "keep_out_clearances",
                       smoothing: float = SMOOTHING_M) -> ca.Function:
    """The clearance rows of one node: ``q`` (n,) m or rad → ``clearances`` (R,) m.

    Per zone, each link point less the link's radius, then the tool point
    (:func:`~scara_ocp.planning.keep_out.clearance_expressions`, the points of segments
    without a length left out), negative inside the zone. An SX function, so that its
    generated C and its derivatives are those of one node. ``smoothing`` ε, m: the
    NLP's rows are smooth (ε > 0); the exported planner's checks take 0, the exact
    distances of the library's own checks.
    """
    q = ca.SX.sym("q", robot.n_joints)
    rows = clearance_expressions(zones, robot.functions["link_vertices"](q),
                                 robot.description.link_radius, robot.n_joints,
                                 link_segments(robot.description), smoothing)
    return ca.Function(name, [q], [rows], ["q"], ["clearances"], {"cse": True})


def add_keep_out_rows(transcription, robot: Robot, zones: tuple,
                      margin: float = KEEP_OUT_MARGIN_M) -> None:
    """Append the clearance rows of ``zones`` at every node to ``transcription`` (in place):
    its ``nlp["g"]``, ``lbg`` (``margin``, m), ``ubg`` (inf) and ``constraint_groups``
    (``"keep-out"`` per node), node 0's rows first.

    The rows are :func:`clearance_function` mapped over the N + 1 nodes, called once on
    the nodes' joint positions (``transcription.positions_at``).
    """
    if not zones:
        return
    nlp = transcription.symbolic() if hasattr(transcription, "symbolic") else transcription.nlp
    w = nlp["x"]
    nodes = transcription.intervals + 1
    per_node = clearance_function(robot, zones)
    size = int(per_node.size1_out(0))
    positions = ca.horzcat(*[transcription.positions_at(w, k) for k in range(nodes)])
    # (size, nodes), column k node k's rows; vec stacks the columns, node 0's first.
    rows = ca.vec(per_node.map(nodes)(positions))
    start = int(transcription.lbg.size)
    groups = [("keep-out", k, slice(start + k * size, start + (k + 1) * size))
              for k in range(nodes)]
    count = size * nodes
    transcription.nlp = {**nlp, "g": ca.vertcat(nlp["g"], rows)}
    transcription.lbg = np.concatenate([transcription.lbg, np.full(count, float(margin))])
    transcription.ubg = np.concatenate([transcription.ubg, np.full(count, np.inf)])
    transcription.equality = list(transcription.equality) + [False] * count
    transcription.constraint_groups = list(transcription.constraint_groups) + groups


__all__ = ["KEEP_OUT_MARGIN_M", "add_keep_out_rows", "clearance_function"]
