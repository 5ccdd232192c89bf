#!/usr/bin/env python3
"""Crocoddyl's side of the ANYmal comparison: evaluate a trajectory on Crocoddyl's own gait
problem, or solve that problem with FDDP / DDP.

The problems are built exactly as ../shared/anchors/crocoddyl/bench_bounding.py builds its
bounding problem: crocoddyl.utils.quadruped.SimpleQuadrupedalGaitProblem on
example_robot_data.load("anymal"), x0 = the SRDF's "standing" state with zero velocity, the
gait parameters of Crocoddyl's examples/quadrupedal_gaits_fwddyn.py (each gait built alone,
from x0, on a fresh gait object). docs/crocoddyl-gaits.md describes them term by term.

  evaluate   python scripts/crocoddyl_eval.py --gait bounding --trajectory EXPORT.json
             EXPORT.json = `rbdgen ddp ... --export-pinocchio EXPORT.json` (or
             `cargo run --example anymal_warm_start -- bounding EXPORT.json`): q, v per node
             (T+1), u per node (T; [] at impulse nodes), names in Pinocchio's order.
             Prints JSON: the total cost (problem.calc), the cost per term (summed over
             nodes, dt-scaled as Crocoddyl sums them), the largest defect
             max_k ||state.diff(f(x_k, u_k), x_{k+1})||_inf (how FDDP measures gaps) and its
             node, and the initial-state gap ||state.diff(xs[0], x0)||_inf.
  warm start python scripts/crocoddyl_eval.py --gait bounding --warm-start
             the same for Crocoddyl's own warm start (x0 everywhere, problem.quasiStatic).
  solve      python scripts/crocoddyl_eval.py --gait bounding --solve [--runs 3] [--json OUT]
             FDDP and DDP from the warm start (defaults: maxiter 100 as the example, th_stop
             1e-9): iterations, cost, time; calc+calcDiff per knot at the FDDP optimum. The
             JSON has bench_bounding.py's keys (solve_FDDP.time_per_iter_ms_median, ...),
             so `rbdgen bench-ddp --anchor OUT` reads it.

Runs in /tmp/crocvenv (crocoddyl 3.2.1 + pin 4.0.0 + example-robot-data 5.0.0); one thread.
"""
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import example_robot_data  # noqa: E402
import numpy as np  # noqa: E402
import pinocchio  # noqa: E402

import crocoddyl  # noqa: E402
from crocoddyl.utils.quadruped import SimpleQuadrupedalGaitProblem  # noqa: E402

FEET = ("LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT")
# Crocoddyl's examples/quadrupedal_gaits_fwddyn.py
GAITS = {
    "walking": dict(stepLength=0.25, stepHeight=0.15, timeStep=1e-2, stepKnots=25, supportKnots=2),
    "bounding": dict(stepLength=0.15, stepHeight=0.1, timeStep=1e-2, stepKnots=25, supportKnots=5),
    "jumping": dict(jumpHeight=0.15, jumpLength=[0.0, 0.3, 0.0], timeStep=1e-2, groundKnots=10,
                    flyingKnots=20),
}


class Failure(Exception):
    """A trajectory file that does not fit the problem."""


def build(gait):
    robot = example_robot_data.load("anymal")
    model = robot.model
    q0 = model.referenceConfigurations["standing"].copy()
    x0 = np.concatenate([q0, np.zeros(model.nv)])
    g = SimpleQuadrupedalGaitProblem(model, *FEET)
    p = GAITS[gait]
    if gait == "bounding":
        pb = g.createBoundingProblem(x0, p["stepLength"], p["stepHeight"], p["timeStep"],
                                     p["stepKnots"], p["supportKnots"])
    elif gait == "walking":
        pb = g.createWalkingProblem(x0, p["stepLength"], p["stepHeight"], p["timeStep"],
                                    p["stepKnots"], p["supportKnots"])
    else:
        # createJumpingProblem writes into jumpLength: hand it a fresh list
        pb = g.createJumpingProblem(x0, p["jumpHeight"], list(p["jumpLength"]), p["timeStep"],
                                    p["groundKnots"], p["flyingKnots"])
    pb.nthreads = 1
    return model, x0, pb


def is_impulse(m):
    return isinstance(m, crocoddyl.ActionModelImpulseFwdDynamics)


def warm_start(pb, x0):
    return [x0.copy() for _ in range(pb.T + 1)], list(pb.quasiStatic([x0] * pb.T))


def load_export(path, model, pb):
    with open(path) as f:
        e = json.load(f)
    want_q = ["root_joint." + s for s in ("x", "y", "z", "qx", "qy", "qz", "qw")]
    want_q += [model.names[j] for j in range(2, model.njoints)]
    want_u = [model.names[j] for j in range(2, model.njoints)]
    names = e.get("names", {})
    if names.get("q") != want_q:
        raise Failure(f"names.q {names.get('q')} is not Pinocchio's free-flyer q {want_q}")
    if names.get("u") != want_u:
        raise Failure(f"names.u {names.get('u')} is not Pinocchio's joint order {want_u}")
    T = pb.T
    if len(e["q"]) != T + 1 or len(e["v"]) != T + 1 or len(e["u"]) != T:
        raise Failure(f"{len(e['q'])} q, {len(e['v'])} v, {len(e['u'])} u; the {T}-node problem "
                      f"needs {T + 1}, {T + 1}, {T}")
    xs, us = [], []
    for k, (q, v) in enumerate(zip(e["q"], e["v"])):
        if len(q) != model.nq or len(v) != model.nv:
            raise Failure(f"node {k}: q has {len(q)} entries (nq = {model.nq}), v {len(v)} "
                          f"(nv = {model.nv})")
        xs.append(np.concatenate([q, v]).astype(float))
    for k, (m, u) in enumerate(zip(pb.runningModels, e["u"])):
        if len(u) != m.nu:
            kind = "impulse" if is_impulse(m) else "running"
            raise Failure(f"node {k} ({kind}) has {len(u)} controls; Crocoddyl's has nu = {m.nu}")
        us.append(np.array(u, dtype=float))
    return xs, us


def evaluate(pb, xs, us):
    """Total cost, cost per term, largest defect (and node), initial-state gap."""
    total = pb.calc(xs, us)
    terms = {}

    def add(name, value):
        terms[name] = terms.get(name, 0.0) + value

    for m, d in zip(pb.runningModels, pb.runningDatas):
        if is_impulse(m):
            for name, c in m.costs.costs.todict().items():
                add(name, c.weight * d.costs.costs[name].cost)
        else:
            for name, c in m.differential.costs.costs.todict().items():
                add(name, m.dt * c.weight * d.differential.costs.costs[name].cost)
    tm, td = pb.terminalModel, pb.terminalData
    for name, c in tm.differential.costs.costs.todict().items():
        add(name, c.weight * td.differential.costs.costs[name].cost)
    state = pb.runningModels[0].state
    worst, node = 0.0, None
    for k, (m, d) in enumerate(zip(pb.runningModels, pb.runningDatas)):
        gap = float(np.abs(state.diff(d.xnext, xs[k + 1])).max())
        if not math.isfinite(gap):
            worst, node = gap, k
            break
        if gap > worst:
            worst, node = gap, k
    gap0 = float(np.abs(state.diff(xs[0], pb.x0)).max())
    return dict(cost=float(total), max_defect=worst, max_defect_node=node,
                initial_state_gap=gap0, cost_by_term=dict(sorted(terms.items())))


class Counter(crocoddyl.CallbackAbstract):
    def __init__(self):
        crocoddyl.CallbackAbstract.__init__(self)
        self.n = 0

    def __call__(self, solver):
        self.n += 1


def solve(pb, x0, runs, maxiter, calc_reps):
    out = {}
    best = None
    for name, cls in (("FDDP", crocoddyl.SolverFDDP), ("DDP", crocoddyl.SolverDDP)):
        rs = []
        for _ in range(runs):
            xs0, us0 = warm_start(pb, x0)
            s = cls(pb)
            c = Counter()
            s.setCallbacks([c])
            t = time.perf_counter()
            ok = s.solve(xs0, us0, maxiter, False)
            dt = time.perf_counter() - t
            rs.append(dict(converged=bool(ok), iters=c.n, time_s=dt, cost=float(s.cost)))
            if name == "FDDP":
                best = ([np.array(x) for x in s.xs], [np.array(u) for u in s.us])
        tpi = [r["time_s"] / max(r["iters"], 1) for r in rs]
        out[f"solve_{name}"] = dict(
            n=len(rs), converged=sum(r["converged"] for r in rs),
            iters_median=statistics.median(r["iters"] for r in rs),
            time_ms_median=1e3 * statistics.median(r["time_s"] for r in rs),
            time_per_iter_ms_median=1e3 * statistics.median(tpi),
            cost_median=statistics.median(r["cost"] for r in rs),
            cost_min=min(r["cost"] for r in rs), cost_max=max(r["cost"] for r in rs))
    xs, us = best
    both = []
    for _ in range(calc_reps):
        t = time.perf_counter()
        pb.calc(xs, us)
        pb.calcDiff(xs, us)
        both.append(time.perf_counter() - t)
    out["calc_calcDiff"] = dict(reps=calc_reps, knots=pb.T + 1,
                                both_us_per_knot_median=1e6 * statistics.median(both) / (pb.T + 1))
    out["optimum_FDDP"] = evaluate(pb, xs, us)
    return out


def finite_json(obj):
    def walk(o, path):
        if isinstance(o, float) and not math.isfinite(o):
            raise Failure(f"'{path}' is {o}, not a finite number")
        if isinstance(o, dict):
            for k, v in o.items():
                walk(v, f"{path}.{k}" if path else k)
        elif isinstance(o, list):
            for i, v in enumerate(o):
                walk(v, f"{path}[{i}]")
    walk(obj, "")
    return json.dumps(obj, indent=1)


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--gait", choices=sorted(GAITS), default="bounding")
    what = ap.add_mutually_exclusive_group(required=True)
    what.add_argument("--trajectory", help="an --export-pinocchio file to evaluate")
    what.add_argument("--warm-start", action="store_true", help="evaluate Crocoddyl's warm start")
    what.add_argument("--solve", action="store_true", help="FDDP and DDP from the warm start")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--maxiter", type=int, default=100)
    ap.add_argument("--calc-reps", type=int, default=50)
    ap.add_argument("--json", help="also write the result here")
    a = ap.parse_args(argv)
    model, x0, pb = build(a.gait)
    kinds = [type(m).__name__ for m in pb.runningModels]
    out = dict(gait=a.gait, params=GAITS[a.gait], T=pb.T,
               n_impulse=kinds.count("ActionModelImpulseFwdDynamics"),
               crocoddyl=getattr(crocoddyl, "__version__", "?"), pinocchio=pinocchio.__version__)
    try:
        if a.trajectory:
            out["trajectory"] = a.trajectory
            out.update(evaluate(pb, *load_export(a.trajectory, model, pb)))
        elif a.warm_start:
            out["trajectory"] = "warm start (x0, quasiStatic)"
            out.update(evaluate(pb, *warm_start(pb, x0)))
        else:
            if a.runs < 1:
                raise Failure("--runs must be at least 1")
            out.update(solve(pb, x0, a.runs, a.maxiter, max(a.calc_reps, 1)))
        text = finite_json(out)
    except (Failure, KeyError, TypeError, ValueError, OSError) as e:
        print(f"crocoddyl_eval: {e}", file=sys.stderr)
        return 1
    if a.json:  # first: a closed stdout never loses the file
        with open(a.json, "w") as f:
            f.write(text + "\n")
    try:
        print(text)
        sys.stdout.flush()
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
