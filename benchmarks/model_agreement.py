"""Largest disagreement between Model 1, Model 2, MuJoCo and Pinocchio, as a table.

    python benchmarks/model_agreement.py

500 random states per case (q within limits, q̇ up to the velocity limits, |q̈| ≤ 50);
relative error per state = max|τ_a − τ_b| / max(max|τ|, 1 N or N·m).
"""

import numpy as np, scara_ocp
from scara_ocp.model.engines import mujoco_inverse_dynamics, pinocchio_inverse_dynamics
RNG_SEED = 0
rng = np.random.default_rng(RNG_SEED)
for name in ("seed", "irb910sc"):
    for payload in (0.0, 2.0):
        r = scara_ocp.load_robot(name, payload_mass=payload); lim = r.limits
        q = rng.uniform(lim.position[:, 0], lim.position[:, 1], (500, 4))
        qd = rng.uniform(-1, 1, (500, 4)) * lim.magnitude("velocity")
        qdd = rng.uniform(-50, 50, (500, 4))
        taus = {"rnea": r.inverse_dynamics(q, qd, qdd), "lagrange": r.inverse_dynamics(q, qd, qdd, "lagrange"),
                "mujoco": mujoco_inverse_dynamics(r, q, qd, qdd), "pinocchio": pinocchio_inverse_dynamics(r, q, qd, qdd)}
        scale = np.maximum(np.abs(taus["rnea"]).max(axis=1), 1.0)
        worst = max(((np.abs(taus[a] - taus[b]).max(axis=1) / scale).max(), a, b) for a in taus for b in taus if a < b)
        print(f"{name} payload {payload} kg: largest relative disagreement {worst[0]:.1e} ({worst[1]} vs {worst[2]}), 500 random states")
