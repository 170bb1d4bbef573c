#!/usr/bin/env python3
"""OMPL peer for kinoplan's fixed-wing planners.

Reads a scenario exported by `cargo xtask peers` (JSON: workspace bounds,
spheres already inflated by the safety radius, start, initial yaw, goal,
turning radius, climb limit) and plans it with OMPL's RRTConnect and RRT* in
the Owen (3D Dubins airplane) state space: curvature-bounded in the horizontal
plane with turning radius R_min, pitch bounded by the climb limit.

Differences from kinoplan, stated so the numbers are read right:
* OMPL checks validity *at sampled states* along each motion (resolution
  below), with the obstacle test written in Python (a callback per state);
  kinoplan's checks are exact segment distances in Rust.
* The Owen space needs a goal heading: the bearing from start to goal is used.
  kinoplan's destination has no heading constraint.
* "First solution" means the planner stops at its first exact solution
  (RRT* included: its objective's cost threshold is set to infinity).

Prints one JSON object: {"planners": [{"planner", "runs", "solved",
"times_s", "lengths_m", "callback_s", "calls"}]}: callback_s is the time of the
validity callback's own Python work over the same calls, timed alone.
"""
import json
import math
import os
import sys
import time


def main():
    spec = json.load(open(sys.argv[1]))
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError as e:  # pragma: no cover - reported by the caller
        print(json.dumps({"error": f"ompl is not importable: {e}"}))
        sys.stdout.flush()
        os._exit(3)
    ou.setLogLevel(ou.LogLevel.LOG_NONE)

    lo, hi = spec["min"], spec["max"]
    r = spec["safety_radius"]
    spheres = [tuple(s) for s in spec["spheres"]]

    space = ob.OwenStateSpace(spec["turning_radius"], spec["max_pitch_rad"])
    bounds = ob.RealVectorBounds(3)
    for i in range(3):
        bounds.setLow(i, lo[i])
        bounds.setHigh(i, hi[i])
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)

    def check(x, y, z):
        if min(x - lo[0], hi[0] - x, y - lo[1], hi[1] - y, z - lo[2], hi[2] - z) < r:
            return False
        for (a, b, c, rad) in spheres:
            dx, dy, dz = x - a, y - b, z - c
            if dx * dx + dy * dy + dz * dz < rad * rad:
                return False
        return True

    # Calls are counted in the timed runs; a second, untimed run with the
    # same seed records the states, and the callback's own Python work is
    # then timed alone over them (the same calls), so that OMPL's time can
    # be stated with and without its Python callback.
    calls = [0]
    record = [None]

    def valid(s):
        calls[0] += 1
        if record[0] is not None:
            record[0].append([s[0], s[1], s[2]])
        return check(s[0], s[1], s[2])

    si.setStateValidityChecker(valid)
    si.setMotionValidator(ob.OwenMotionValidator(si))
    # States along a motion every 0.1 % of the space's extent (~2.5 m here).
    si.setStateValidityCheckingResolution(0.001)
    si.setup()

    def state(p, yaw):
        s = si.allocState()
        s[0], s[1], s[2] = p
        s.setYaw(yaw)
        return s

    start = state(spec["start"], spec["start_yaw"])
    g = spec["goal"]
    bearing = math.atan2(g[1] - spec["start"][1], g[0] - spec["start"][0])
    goal = state(g, bearing)

    out = []
    for name in ["RRTConnect", "RRTstar"]:
        times, lengths, solved = [], [], 0
        callback_s, call_counts = [], []

        def run(seed):
            ou.RNG.setSeed(seed)
            pdef = ob.ProblemDefinition(si)
            pdef.setStartAndGoalStates(start, goal, 1.0)
            # Any solution satisfies the objective: RRT* stops at its first one.
            objective = ob.PathLengthOptimizationObjective(si)
            objective.setCostThreshold(ob.Cost(float("inf")))
            pdef.setOptimizationObjective(objective)
            planner = getattr(og, name)(si)
            planner.setProblemDefinition(pdef)
            planner.setup()
            ptc = ob.plannerOrTerminationCondition(
                ob.timedPlannerTerminationCondition(spec["time_limit"]),
                ob.exactSolnPlannerTerminationCondition(pdef),
            )
            t = time.perf_counter()
            planner.solve(ptc)
            return time.perf_counter() - t, pdef

        for seed in range(1, spec["runs"] + 1):
            calls[0] = 0
            dt, pdef = run(seed)
            if pdef.hasExactSolution():
                solved += 1
                times.append(dt)
                lengths.append(pdef.getSolutionPath().length())
                n = calls[0]
                # The same run again, its states recorded (not timed).
                record[0] = []
                run(seed)
                states, record[0] = record[0], None
                if len(states) != n:
                    # A run cut by the time limit need not repeat exactly.
                    states = (states * (n // max(len(states), 1) + 1))[:n]
                t = time.perf_counter()
                for p in states:
                    check(p[0], p[1], p[2])
                callback_s.append(time.perf_counter() - t)
                call_counts.append(n)
        out.append({"planner": name, "runs": spec["runs"], "solved": solved,
                    "times_s": times, "lengths_m": lengths,
                    "callback_s": callback_s, "calls": call_counts})
    print(json.dumps({"planners": out}))
    sys.stdout.flush()
    # Skip interpreter teardown: the nanobind bindings report spurious leaks.
    os._exit(0)


if __name__ == "__main__":
    main()
