#!/usr/bin/env python3
"""OR-Tools CP-SAT as a peer of proficio's search (`proficio experiment search --peer cp-sat`).

Reads a proficio problem file (FORMAT.md), builds a CP-SAT model of it and writes the best
schedule found as a proficio schedule file, plus a small status file:

    {"status": "optimal" | "feasible" | "infeasible" | "unknown" | "invalid",
     "objective": seconds or null, "bound": seconds or null, "wall_time": seconds,
     "workers": n, "seed": n, "resolution": seconds, "pad_z": z, "learning": rule,
     "ortools": version}

The model: one optional interval per job and skilled agent, exactly one of them present per
job, no overlap on each agent, precedences with their waits, absolute deadlines
`finish <= by`, relative deadlines `finish(to) - start(from) <= within`, and the makespan
minimised. CP-SAT needs integer data, so every time is divided by `--resolution` seconds,
durations and waits rounded up and deadlines rounded down: a schedule of the integer model
then keeps every deadline of the real one at these durations.

Durations are deterministic. A job's duration on an agent is the learning curve's mean
`c + k * exp(-beta * p)`, plus `--pad-z` standard deviations when asked (the practitioner's
padding), clamped to the job's `[min, max]`. The repetition `p` depends on the agent's order,
which the model chooses, so it is fixed by a simple rule (`--learning`):

- `first` (default): `p = practice`, the agent's next repetition. Curves only fall, so this is
  the longest mean any of the agent's jobs of that task can have; shorter real durations never
  delay a job under proficio's timing (every start is a max of finishes), so absolute deadlines
  the model meets stay met.
- `rank`: `p = practice + r`, `r` the job's rank among its task's jobs in the problem's order
  (the repetition it would be if one agent did them all in that order).

Each agent's list in the schedule file is ordered by CP-SAT's start times (ties by end, then by
the problem's job order). Exit status 0 when the files were written (whatever the status), 2 for
input this script cannot read, 1 otherwise.
"""

import argparse
import json
import math
import os
import sys
import time


def fail(message, status=2):
    print(f"cp_sat_peer: error: {message}", file=sys.stderr)
    sys.exit(status)


def up(value, resolution):
    """Seconds to whole units, rounded up (a small tolerance keeps exact multiples exact)."""
    return int(math.ceil(value / resolution - 1e-9))


def down(value, resolution):
    """Seconds to whole units, rounded down."""
    return int(math.floor(value / resolution + 1e-9))


def durations(problem, pad_z, learning):
    """`{(job id, agent id): seconds}` for every job and agent skilled for its task."""
    skills = {}
    for skill in problem.get("skills", []):
        skills.setdefault(skill["task"], []).append(skill)
    rank_of = {}
    seen = {}
    for job in problem["jobs"]:
        rank_of[job["id"]] = seen.get(job["task"], 0)
        seen[job["task"]] = rank_of[job["id"]] + 1
    out = {}
    for job in problem["jobs"]:
        lo = job.get("min", 0.0)
        hi = job.get("max", math.inf)
        hi = math.inf if hi is None else hi
        lo = 0.0 if lo is None else lo
        for skill in skills.get(job["task"], []):
            p = skill.get("practice", 0)
            if learning == "rank":
                p += rank_of[job["id"]]
            mean = skill["c"] + skill["k"] * math.exp(-skill["beta"] * p)
            value = mean + pad_z * skill.get("sd", 0.0)
            out[(job["id"], skill["agent"])] = min(max(value, lo), hi)
    return out


def solve(problem, args):
    from ortools.sat.python import cp_model

    res = args.resolution
    jobs = [job["id"] for job in problem["jobs"]]
    agents = [agent["id"] for agent in problem["agents"]]
    length = {key: up(value, res) for key, value in durations(problem, args.pad_z, args.learning).items()}
    waits = [(p["before"], p["after"], up(p.get("wait", 0.0), res)) for p in problem.get("precedence", [])]
    for job in jobs:
        if not any((job, agent) in length for agent in agents):
            fail(f"job `{job}` has no skilled agent")
    # Every job one after another on its slowest agent, with every wait, is a valid
    # horizon: no optimal schedule needs more.
    horizon = sum(max(v for (j, _), v in length.items() if j == job) for job in jobs)
    horizon += sum(w for _, _, w in waits)
    model = cp_model.CpModel()
    start = {j: model.NewIntVar(0, horizon, f"start[{j}]") for j in jobs}
    end = {j: model.NewIntVar(0, horizon, f"end[{j}]") for j in jobs}
    present = {}
    per_agent = {a: [] for a in agents}
    for j in jobs:
        options = []
        for a in agents:
            if (j, a) not in length:
                continue
            flag = model.NewBoolVar(f"on[{j},{a}]")
            # The job's start and end are shared by its alternatives: only the present
            # alternative's length is enforced.
            interval = model.NewOptionalIntervalVar(start[j], length[(j, a)], end[j], flag, f"run[{j},{a}]")
            per_agent[a].append(interval)
            present[(j, a)] = flag
            options.append(flag)
        model.AddExactlyOne(options)
    for a in agents:
        model.AddNoOverlap(per_agent[a])
    for before, after, wait in waits:
        model.Add(start[after] >= end[before] + wait)
    for d in problem.get("deadlines", []):
        if "job" in d and d.get("job") is not None:
            model.Add(end[d["job"]] <= down(d["by"], res))
        else:
            model.Add(end[d["to"]] - start[d["from"]] <= down(d["within"], res))
    makespan = model.NewIntVar(0, horizon, "makespan")
    model.AddMaxEquality(makespan, [end[j] for j in jobs])
    model.Minimize(makespan)

    solver = cp_model.CpSolver()
    solver.parameters.max_time_in_seconds = args.time_limit
    solver.parameters.num_workers = args.workers
    solver.parameters.random_seed = args.seed
    clock = time.monotonic()
    status = solver.Solve(model)
    wall = time.monotonic() - clock
    names = {
        cp_model.OPTIMAL: "optimal",
        cp_model.FEASIBLE: "feasible",
        cp_model.INFEASIBLE: "infeasible",
        cp_model.MODEL_INVALID: "invalid",
    }
    name = names.get(status, "unknown")
    found = status in (cp_model.OPTIMAL, cp_model.FEASIBLE)
    import ortools

    report = {
        "status": name,
        "objective": solver.ObjectiveValue() * res if found else None,
        "bound": solver.BestObjectiveBound() * res if found or status == cp_model.UNKNOWN else None,
        "wall_time": wall,
        "workers": args.workers,
        "seed": args.seed,
        "resolution": res,
        "pad_z": args.pad_z,
        "learning": args.learning,
        "ortools": ortools.__version__,
    }
    schedule = None
    if found:
        order = {j: i for i, j in enumerate(jobs)}
        lists = {a: [] for a in agents}
        for (j, a), flag in present.items():
            if solver.BooleanValue(flag):
                lists[a].append(j)
        for a in agents:
            lists[a].sort(key=lambda j: (solver.Value(start[j]), solver.Value(end[j]), order[j]))
        schedule = {"version": 1, "agents": {a: lists[a] for a in agents if lists[a]}}
    return report, schedule


def main():
    parser = argparse.ArgumentParser(description="CP-SAT on a proficio problem file.")
    parser.add_argument("problem", help="the problem file (FORMAT.md)")
    parser.add_argument("--schedule", required=True, help="where to write the schedule file")
    parser.add_argument("--status", required=True, help="where to write the status file")
    parser.add_argument("--time-limit", type=float, default=10.0, help="seconds (default 10)")
    parser.add_argument("--workers", type=int, default=1, help="CP-SAT's search workers (default 1)")
    parser.add_argument("--seed", type=int, default=0, help="CP-SAT's random seed (default 0)")
    parser.add_argument("--pad-z", type=float, default=0.0, help="durations padded to mean + z sd (default 0)")
    parser.add_argument("--resolution", type=float, default=1.0, help="seconds per integer unit (default 1)")
    parser.add_argument("--learning", choices=["first", "rank"], default="first", help="the repetition rule")
    args = parser.parse_args()
    if not (args.time_limit > 0 and math.isfinite(args.time_limit)):
        fail("--time-limit must be a positive number of seconds")
    if args.workers < 1:
        fail("--workers must be at least 1")
    if not (args.resolution > 0 and math.isfinite(args.resolution)):
        fail("--resolution must be a positive number of seconds")
    if not (args.pad_z >= 0 and math.isfinite(args.pad_z)):
        fail("--pad-z must be a finite number >= 0")
    try:
        with open(args.problem, encoding="utf-8") as f:
            problem = json.load(f)
    except (OSError, ValueError) as error:
        fail(f"{args.problem}: {error}")
    try:
        report, schedule = solve(problem, args)
    except (KeyError, TypeError) as error:
        fail(f"{args.problem}: not a problem file this script can read ({error!r})")
    if schedule is not None:
        with open(args.schedule, "w", encoding="utf-8") as f:
            json.dump(schedule, f, indent=1)
            f.write("\n")
    else:
        # A schedule left from an earlier run must not pass for this run's.
        try:
            os.remove(args.schedule)
        except FileNotFoundError:
            pass
    with open(args.status, "w", encoding="utf-8") as f:
        json.dump(report, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
