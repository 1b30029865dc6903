"""How far a motion stays from the task's keep-out zones, on its resampling.

The tool point and each link's two segments (its column along the joint axis and its
arm, each segment's exact smallest distance: :func:`scara_ocp.planning.keep_out.clearances`)
are measured against every zone at each sample; ``min_clearance_m`` is the smallest
clearance, negative where the robot enters a zone, with where and when that happens.
It measures, and :func:`flag_zone_crossing` is the one rule for what a negative
clearance means for a method: not ``ok``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..planning.keep_out import INSIDE_BELOW_M, body_part, clearances
from ..planning.result import Status


def clearance_figures(robot: Any, zones: tuple, t: np.ndarray, q: np.ndarray) -> dict[str, Any]:
    """The clearance of samples ``q`` (K, n) at times ``t`` (K,), s, from ``zones``.

    Returns
    -------
    dict
        Empty without zones. Else ``min_clearance_m`` (m, negative inside a zone) and
        ``clearance``: ``zone`` (its index in ``task.keep_out``), ``shape`` (its
        description), ``part`` (``"tool"`` or ``"link <joint>"``, the link moved by that
        joint), ``time_s`` (s) and ``position`` (the tool point there, m).
    """
    if not zones:
        return {}
    values = clearances(zones, robot.link_vertices(q), robot.description.link_radius)
    k, z, part = np.unravel_index(int(np.argmin(values)), values.shape)
    return {"min_clearance_m": float(values[k, z, part]),
            "clearance": {"zone": int(z), "shape": zones[z].describe(),
                          "part": body_part(int(part), robot.joint_names),
                          "time_s": float(t[k]),
                          "position": robot.fk(q[k])[0].tolist()}}


def through_zone_message(figures: dict[str, Any]) -> str:
    """A readable account of where a motion enters a zone (``clearance_figures``' output,
    with a negative ``min_clearance_m``)."""
    where = figures["clearance"]
    return (f"passes through keep_out[{where['zone']}] ({where['shape']}): its "
            f"{where['part']} is {-figures['min_clearance_m'] * 1e3:.3g} mm inside at "
            f"t = {where['time_s']:.4f} s (tool at "
            f"{np.round(where['position'], 4).tolist()} m)")


def flag_zone_crossing(result, figures: dict[str, Any]):
    """``result``, or, when it is ``ok`` and ``figures`` (:func:`clearance_figures` of
    its motion's resampling, or a verification report holding them; without zones
    neither holds any) find it inside a keep-out zone (``min_clearance_m`` below
    :data:`~scara_ocp.planning.keep_out.INSIDE_BELOW_M`, 0), the same motion with status
    ``keep_out`` and where it enters.

    The one rule for every method: a baseline knows no zones; an OCP keeps clear at its
    nodes only, and at points along its links (``keep_out_rows``), so between them a
    link can still pass through a zone.
    """
    if not result.ok or figures.get("min_clearance_m", INSIDE_BELOW_M) >= INSIDE_BELOW_M:
        return result
    return result.with_status(Status.KEEP_OUT,
                              f"{through_zone_message(figures)}; {result.message}")


__all__ = ["clearance_figures", "flag_zone_crossing", "through_zone_message"]
