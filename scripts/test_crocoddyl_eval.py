#!/usr/bin/env python3
"""End-to-end check of the Rust export -> Crocoddyl pipeline (scripts/README.md).

For each gait (bounding, walking, jumping):
  1. `cargo run --example anymal_warm_start -- GAIT FILE` writes Crocoddyl's warm start from
     OUR side (runtime/gaits/data/anymal.standing.json everywhere, our quasi-static controls, converted by
     rbdgen::pinocchio_export);
  2. scripts/crocoddyl_eval.py --trajectory FILE evaluates it on Crocoddyl's problem;
  3. its cost and largest defect must equal those of Crocoddyl's own warm start
     (crocoddyl_eval.py --warm-start) to 1e-9 relative / 1e-9 absolute, and, for bounding,
     the cost Crocoddyl computes for the same guess on the problem of
     ../shared/anchors/crocoddyl/bench_bounding.py (its build_problem(1)).
Also checks that a file with the wrong joint order or node count is refused (exit 1).

Run from the repository root (crocoddyl venv):
    /tmp/crocvenv/bin/python scripts/test_crocoddyl_eval.py [--anchors ../shared/anchors/crocoddyl]
"""
import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
EVAL = REPO / "scripts" / "crocoddyl_eval.py"


def run_eval(*args):
    p = subprocess.run([sys.executable, str(EVAL), *args], capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


def evaluate(*args):
    code, out, err = run_eval(*args)
    if code != 0:
        raise SystemExit(f"crocoddyl_eval {' '.join(args)} failed: {err}")
    return json.loads(out)


def anchor_cost(anchors):
    sys.path.insert(0, str(anchors))
    import bench_bounding  # noqa: E402  (the anchor's own problem builder)

    _robot, x0, pb = bench_bounding.build_problem(1)
    xs = [x0] * (pb.T + 1)
    us = pb.quasiStatic([x0] * pb.T)
    return float(pb.calc(xs, us))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--anchors", default=str(REPO.parent / "shared" / "anchors" / "crocoddyl"))
    a = ap.parse_args()
    fails = []
    with tempfile.TemporaryDirectory() as tmp:
        for gait in ("bounding", "walking", "jumping"):
            f = Path(tmp) / f"{gait}.json"
            subprocess.run(["cargo", "run", "-q", "--example", "anymal_warm_start", "--", gait, str(f)],
                           cwd=REPO, check=True, stdout=subprocess.DEVNULL)
            ours = evaluate("--gait", gait, "--trajectory", str(f))
            theirs = evaluate("--gait", gait, "--warm-start")
            rel = abs(ours["cost"] - theirs["cost"]) / abs(theirs["cost"])
            dd = abs(ours["max_defect"] - theirs["max_defect"])
            ok = rel < 1e-9 and dd < 1e-9 and ours["initial_state_gap"] < 1e-12
            print(f"{'ok  ' if ok else 'FAIL'} {gait:9s} cost ours {ours['cost']!r} Crocoddyl "
                  f"{theirs['cost']!r} (rel {rel:.1e}); max defect {ours['max_defect']:.6e} vs "
                  f"{theirs['max_defect']:.6e}; initial gap {ours['initial_state_gap']:.1e}")
            if not ok:
                fails.append(gait)
            if gait == "bounding":
                want = anchor_cost(a.anchors)
                rel = abs(ours["cost"] - want) / want
                ok = rel < 1e-9
                print(f"{'ok  ' if ok else 'FAIL'} bounding  vs bench_bounding.py's problem: {want!r} "
                      f"(rel {rel:.1e})")
                if not ok:
                    fails.append("anchor")
                e = json.loads(f.read_text())
                bad = dict(e, u=e["u"][:-1])
                (Path(tmp) / "short.json").write_text(json.dumps(bad))
                names = dict(e["names"], u=list(reversed(e["names"]["u"])))
                (Path(tmp) / "order.json").write_text(json.dumps(dict(e, names=names)))
                for name, needle in (("short.json", "needs"), ("order.json", "joint order")):
                    code, _out, err = run_eval("--gait", "bounding", "--trajectory", str(Path(tmp) / name))
                    ok = code == 1 and needle in err
                    print(f"{'ok  ' if ok else 'FAIL'} {name} refused: {err.strip()[:100]}")
                    if not ok:
                        fails.append(name)
    if fails:
        raise SystemExit(f"failed: {', '.join(fails)}")


if __name__ == "__main__":
    main()
