"""How far a motion turns the tool and moves each joint: its travel over samples."""

from __future__ import annotations

from typing import Any

import numpy as np


def travel_figures(robot: Any, q: Any) -> dict[str, Any]:
    """The tool's yaw travel and each joint's travel over samples ``q`` (K, n).

    Returns
    -------
    dict
        ``yaw_travel_rad`` (rad, total variation of the unwrapped yaw),
        ``net_yaw_change_rad`` (rad) and ``joint_travel`` (n,), m or rad.
    """
    q = np.asarray(q, dtype=float)
    yaw = np.unwrap(np.asarray(robot.yaw(q), dtype=float).ravel())
    return {"yaw_travel_rad": float(np.abs(np.diff(yaw)).sum()),
            "net_yaw_change_rad": float(yaw[-1] - yaw[0]),
            "joint_travel": np.abs(np.diff(q, axis=0)).sum(axis=0)}


__all__ = ["travel_figures"]
