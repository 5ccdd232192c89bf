"""Replays an `rbdgen ddp --export-pinocchio` trajectory in Pinocchio.

    python scripts/replay_pinocchio.py EXPORT.json [TRAJECTORY.json]

Builds the robot from models/NAME.urdf with a free-flyer root (the export's
convention; a fixed-root export, whose `q` holds the joints alone, without
one), checks every configuration is valid (unit quaternion), steps through
the states computing each contact point's height above the export's
`ground` from the export's `contacts` (name, URDF link = a Pinocchio frame,
point in that link's frame), marking the contacts `active` at each state,
and checks that the exported velocities integrate to the next
configuration: pin.difference(q_k, q_k+1) / h is v_k (the base velocity is
the local twist) up to O(h), with h from the export's `time` (or, for an
export without one, from the run's trajectory.json given as the second
argument).
"""

import json
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin


def load_model(export):
    urdf = Path(__file__).resolve().parent.parent / "models" / f"{export['robot']}.urdf"
    floating = any(n.startswith("root_joint.") for n in export["names"]["q"])
    if floating:
        return pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
    return pin.buildModelFromUrdf(str(urdf))


def contact_frames(model, export):
    """(name, frame id, point) per contact of the export."""
    out = []
    for c in export.get("contacts", []):
        link = c["link"]
        if not model.existFrame(link, pin.FrameType.BODY):
            sys.exit(f"contact {c['name']}: link '{link}' is no body frame of the Pinocchio model")
        out.append((c["name"], model.getFrameId(link, pin.FrameType.BODY), np.array(c["point"])))
    return out


def node_times(export):
    if "time" in export:
        return export["time"]
    if len(sys.argv) > 2:
        return json.loads(Path(sys.argv[2]).read_text())["time"]
    return None


def main():
    export = json.loads(Path(sys.argv[1]).read_text())
    model = load_model(export)
    data = model.createData()
    q = np.array(export["q"])
    v = np.array(export["v"])
    assert q.shape == (len(q), model.nq) and v.shape == (len(q), model.nv), (q.shape, model.nq)
    contacts = contact_frames(model, export)
    ground = float(export.get("ground", 0.0))
    active = export.get("active", [[] for _ in q])
    print(f"{export['robot']}: {len(q)} states, nq = {model.nq}, nv = {model.nv}, "
          f"{len(contacts)} contacts, ground z = {ground:+.4f} m")
    worst_stance = 0.0
    for k in range(len(q)):
        assert pin.isNormalized(model, q[k], 1e-9), f"state {k}: quaternion not unit"
        pin.framesForwardKinematics(model, data, q[k])
        heights = {}
        for name, frame, point in contacts:
            heights[name] = float(data.oMf[frame].act(point)[2]) - ground
            if name in active[k]:
                worst_stance = max(worst_stance, abs(heights[name]))
        if k % max(1, len(q) // 10) == 0:
            feet = " ".join(
                f"{n}{'*' if n in active[k] else ''} {h:+.4f}" for n, h in heights.items()
            )
            print(f"state {k:4d}: q[2] {q[k][2]:.3f}; contacts above ground (m, * active): {feet}")
    if contacts:
        print(f"active contacts: largest |height above ground| {worst_stance:.1e} m")
    times = node_times(export)
    if times is not None:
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
