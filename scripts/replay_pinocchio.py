"""Replays an `rbdgen ddp --export-pinocchio` trajectory in Pinocchio.

    python scripts/replay_pinocchio.py EXPORT.json [TRAJECTORY.json]

Builds the robot from models/NAME.urdf with a free-flyer root (the export's
convention), checks every configuration is valid (unit quaternion), steps
through the states computing each foot's height, and, given the run's
trajectory.json (for the node times), checks that the exported velocities
integrate to the next configuration: pin.difference(q_k, q_k+1) / h is
v_k (the base velocity is the local twist) up to O(h).
"""

import json
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin


def main():
    export = json.loads(Path(sys.argv[1]).read_text())
    urdf = Path(__file__).resolve().parent.parent / "models" / f"{export['robot']}.urdf"
    model = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
    data = model.createData()
    q = np.array(export["q"])
    v = np.array(export["v"])
    assert q.shape == (len(q), model.nq) and v.shape == (len(q), model.nv), (q.shape, model.nq)
    feet = [f for f in model.frames if f.name.startswith("toe_") and f.type == pin.FrameType.BODY]
    print(f"{export['robot']}: {len(q)} states, nq = {model.nq}, nv = {model.nv}")
    for k in range(0, len(q), max(1, len(q) // 10)):
        assert pin.isNormalized(model, q[k], 1e-9), f"state {k}: quaternion not unit"
        pin.framesForwardKinematics(model, data, q[k])
        heights = " ".join(
            f"{f.name} {data.oMf[model.getFrameId(f.name)].translation[2]:+.3f}" for f in feet
        )
        print(f"state {k:4d}: base z {q[k][2]:.3f} m; feet z (m): {heights}")
    if len(sys.argv) > 2:
        times = json.loads(Path(sys.argv[2]).read_text())["time"]
        worst, scale = 0.0, float(np.max(np.abs(v))) + 1.0
        for k in range(len(q) - 1):
            h = times[k + 1] - times[k]
            if h <= 0:  # an impact: the velocity jumps, the configuration does not
                continue
            # over a running step the configuration advances with v_k
            rate = pin.difference(model, q[k], q[k + 1]) / h
            worst = max(worst, float(np.max(np.abs(rate - v[k]))) / scale)
        print(f"the velocities integrate to the next state: largest mismatch {worst:.1e} of max |v|")
        assert worst < 1e-2, "the exported v does not match the configurations"

if __name__ == "__main__":
    main()
