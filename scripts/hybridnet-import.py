#!/usr/bin/env python3
"""Converts one HybridNet problem instance into a proficio problem file (FORMAT.md).

HybridNet ("Learning Coordination Policies over Heterogeneous Graphs for Human-Robot Teams via
Recurrent Neural Schedule Propagation", IROS 2022; the public repository
altundasbatu/HybridNet_IROS2022) publishes its test sets as text files, one set of files per
instance: `problem_0001_dur.txt`, `problem_0001_ddl.txt`, ... Give the common prefix:

    scripts/hybridnet-import.py DATA/large_test_set/problem_0001 -o problem.json

The data is not part of this repository (its license is not ours); the script reads the files
from wherever you keep them. Standard library only. Exit status 0 on success, 2 when a file is
missing or not in the format below (the message names the file, the line and the problem).

What the files hold, as HybridNet's own loader reads them (`env/mrc_problem.py`,
`env/human_learning_rate.py`, `env/hybrid_team.py`, `env/scheduling_env.py`): whitespace-separated
integers, one row a line, `#` starting a comment, times in the environment's integer time units
(written here as seconds).

- `PREFIX_dur.txt`: one row per task, one column per worker: the robots first, then the humans.
  Tasks are numbered from 1 in the other files (row 1 is task 1); workers are the columns.
- `PREFIX_human.txt`: one row per task, six columns per human, `c, sd(c), k, sd(k), beta,
  sd(beta)`: the human's learning curve at that task, `int(c + k exp(-beta i))` after `i`
  repetitions (the standard deviations are used only by the environment's noisy mode). It also
  tells how many workers are human: its columns over six.
- `PREFIX_ddl.txt`: rows `task by`: task `task` finishes by `by`, from the start of the schedule
  (an absolute deadline).
- `PREFIX_wait.txt`: rows `i j wait`: task `i` starts at least `wait` after task `j` finishes (a
  precedence with a minimum gap; `j` first).
- `PREFIX_loc.txt`: each task's `x y` on a grid. Not read: HybridNet's environment and its
  Gurobi model both have the location constraint commented out, so locations constrain nothing.
- `PREFIX.txt` (optional; the large test set does not ship it): a header line `tasks robots
  humans map_width min_dur max_dur p_deadline p_wait`. When present, its counts must agree with
  the files.

Which durations the humans have: `_dur.txt` gives every worker a duration for every task, and
the instance generator checked the instance's consistency and built its Gurobi model on that
table; `--human-durations table` (the default) takes it as it is. HybridNet's learning
environment, before each round, writes the humans' columns over with its team model
(`HybridTeam.sample_humans`), `int(c + k)` in the first round (no repetitions yet): other numbers,
with which some deadlines can no longer be met; `--human-durations curve` takes those. Robots keep
their column either way. Each task is one job. The environment also bounds the makespan by a
horizon (the worst worker's total duration), which no schedule of the team comes near and which
is left out.

The proficio problem is deterministic: every skill is a flat curve `c` = the duration, `k = 0`,
`beta = 0`, `sd = 0`. Agents are `robot-1`, `robot-2`, ... and `human-1`, `human-2`, ... in the
data's column order; task `N` (from 1) is the task `task-N` with the one job `task-N`; every
worker has every task (the data gives every worker a duration for every task). `--risk` sets the
problem's risk (default: none written, so proficio's 0.05; with no spread it changes nothing).
"""

import argparse
import json
import math
import os
import sys

# Columns per human in `_human.txt`: c, sd(c), k, sd(k), beta, sd(beta).
HUMAN_COLUMNS = 6


class BadInput(Exception):
    """A file that is missing or not in the format; the message names the place."""


def numbers(count):
    return f"{count} number" if count == 1 else f"{count} numbers"


def read_rows(path, required=True):
    """The rows of whitespace-separated numbers in `path`: a list of `(line, [text, ...])`."""
    if not os.path.exists(path):
        if required:
            raise BadInput(f"{path}: no such file")
        return None
    try:
        with open(path, encoding="utf-8") as handle:
            lines = handle.read().splitlines()
    except (OSError, UnicodeDecodeError) as error:
        raise BadInput(f"{path}: cannot be read ({error})") from error
    rows = []
    for number, line in enumerate(lines, start=1):
        fields = line.split("#", 1)[0].split()
        if fields:
            rows.append((number, fields))
    return rows


def integer(path, line, text, what):
    """A whole number written as an integer (the loader's `dtype=int`)."""
    try:
        return int(text)
    except ValueError:
        raise BadInput(f"{path}:{line}: {what} `{text}` is not a whole number") from None


def truncated(path, line, text, what):
    """A number truncated toward zero, as the curve loader's `astype(int)` does."""
    try:
        value = float(text)
    except ValueError:
        raise BadInput(f"{path}:{line}: {what} `{text}` is not a number") from None
    if not math.isfinite(value):
        raise BadInput(f"{path}:{line}: {what} `{text}` is not finite")
    return int(value)


def read_table(path, columns, what):
    """Rows of exactly `columns` whole numbers (`columns` None: as many as the first row)."""
    rows = read_rows(path)
    table = []
    for line, fields in rows:
        if columns is None:
            columns = len(fields)
        if len(fields) != columns:
            raise BadInput(
                f"{path}:{line}: {numbers(len(fields))} where every row has {columns} ({what})"
            )
        table.append((line, [integer(path, line, f, what) for f in fields]))
    return table


def task_number(path, line, value, tasks):
    if not 1 <= value <= tasks:
        raise BadInput(
            f"{path}:{line}: task {value} is not one of the {tasks} tasks (1 to {tasks})"
        )
    return value


def check_acyclic(path, waits, tasks):
    """HybridNet's generator rejects inconsistent instances; a cycle of waits is one."""
    successors = {t: [] for t in range(1, tasks + 1)}
    indegree = {t: 0 for t in range(1, tasks + 1)}
    for _, after, before, _ in waits:
        successors[before].append(after)
        indegree[after] += 1
    ready = [t for t in successors if indegree[t] == 0]
    seen = 0
    while ready:
        task = ready.pop()
        seen += 1
        for nxt in successors[task]:
            indegree[nxt] -= 1
            if indegree[nxt] == 0:
                ready.append(nxt)
    if seen < tasks:
        stuck = sorted(t for t in indegree if indegree[t] > 0)
        raise BadInput(
            f"{path}: the waits form a cycle through tasks "
            + ", ".join(str(t) for t in stuck[:8])
            + (" ..." if len(stuck) > 8 else "")
        )


def convert(prefix, human_durations, risk):
    dur_path = prefix + "_dur.txt"
    human_path = prefix + "_human.txt"
    ddl_path = prefix + "_ddl.txt"
    wait_path = prefix + "_wait.txt"

    dur = read_table(dur_path, None, "durations per worker")
    if not dur:
        raise BadInput(f"{dur_path}: no rows (one row per task is expected)")
    tasks = len(dur)
    workers = len(dur[0][1])
    for line, row in dur:
        for value in row:
            if value <= 0:
                raise BadInput(f"{dur_path}:{line}: duration {value} is not positive")

    human_rows = read_rows(human_path)
    if len(human_rows) != tasks:
        raise BadInput(f"{human_path}: {len(human_rows)} rows where {dur_path} has {tasks} tasks")
    width = len(human_rows[0][1])
    if width == 0 or width % HUMAN_COLUMNS:
        raise BadInput(
            f"{human_path}:{human_rows[0][0]}: {numbers(width)}, not a multiple of "
            f"{HUMAN_COLUMNS} (c, sd(c), k, sd(k), beta, sd(beta) per human)"
        )
    humans = width // HUMAN_COLUMNS
    robots = workers - humans
    if robots < 0:
        raise BadInput(
            f"{human_path}: curves for {humans} humans but {dur_path} has only {workers} workers"
        )

    header_path = prefix + ".txt"
    header = read_rows(header_path, required=False)
    if header:
        line, fields = header[0]
        if len(fields) < 3:
            raise BadInput(f"{header_path}:{line}: expected `tasks robots humans ...`")
        counts = [integer(header_path, line, f, "count") for f in fields[:3]]
        if counts != [tasks, robots, humans]:
            raise BadInput(
                f"{header_path}:{line}: says {counts[0]} tasks, {counts[1]} robots and "
                f"{counts[2]} humans; the files have {tasks}, {robots} and {humans}"
            )

    curves = []
    for line, fields in human_rows:
        if len(fields) != width:
            raise BadInput(
                f"{human_path}:{line}: {numbers(len(fields))} where every row has {width}"
            )
        values = [truncated(human_path, line, f, "curve parameter") for f in fields]
        curves.append([values[h * HUMAN_COLUMNS:(h + 1) * HUMAN_COLUMNS] for h in range(humans)])

    names = [f"robot-{w + 1}" for w in range(robots)] + [f"human-{h + 1}" for h in range(humans)]
    skills = []
    for t, (line, row) in enumerate(dur):
        for w, name in enumerate(names):
            duration = row[w]
            if w >= robots and human_durations == "curve":
                c, _, k, _, _, _ = curves[t][w - robots]
                # The environment's first repetition: int(c + k * exp(-beta * 0)).
                duration = c + k
                if duration <= 0:
                    raise BadInput(
                        f"{human_path}:{human_rows[t][0]}: {name}'s first duration c + k = "
                        f"{duration} is not positive"
                    )
            skills.append(
                {"agent": name, "task": f"task-{t + 1}", "c": float(duration),
                 "k": 0.0, "beta": 0.0, "sd": 0.0}
            )

    deadlines = []
    for line, row in read_table(ddl_path, 2, "task and deadline"):
        task = task_number(ddl_path, line, row[0], tasks)
        if row[1] < 0:
            raise BadInput(f"{ddl_path}:{line}: deadline {row[1]} is negative")
        deadlines.append({"job": f"task-{task}", "by": float(row[1])})

    waits = []
    for line, row in read_table(wait_path, 3, "task, earlier task and wait"):
        after = task_number(wait_path, line, row[0], tasks)
        before = task_number(wait_path, line, row[1], tasks)
        if after == before:
            raise BadInput(f"{wait_path}:{line}: task {after} waits for itself")
        if row[2] < 0:
            raise BadInput(f"{wait_path}:{line}: wait {row[2]} is negative")
        waits.append((line, after, before, row[2]))
    check_acyclic(wait_path, waits, tasks)

    problem = {"version": 1}
    if risk is not None:
        problem["risk"] = risk
    problem["agents"] = [
        {"id": name, "kind": "robot" if w < robots else "human"} for w, name in enumerate(names)
    ]
    problem["skills"] = skills
    problem["jobs"] = [{"id": f"task-{t}", "task": f"task-{t}"} for t in range(1, tasks + 1)]
    problem["precedence"] = [
        {"before": f"task-{before}", "after": f"task-{after}", "wait": float(wait)}
        for _, after, before, wait in waits
    ]
    problem["deadlines"] = deadlines
    return problem


def main():
    parser = argparse.ArgumentParser(
        description="Convert a HybridNet instance (PREFIX_dur.txt, _human.txt, _ddl.txt, "
        "_wait.txt) into a proficio problem file."
    )
    parser.add_argument("prefix", metavar="INSTANCE_PREFIX",
                        help="the files' common prefix, e.g. data/large_test_set/problem_0001")
    parser.add_argument("-o", "--output", default="-",
                        help="where to write the problem file (default: standard output)")
    parser.add_argument("--human-durations", choices=["table", "curve"], default="table",
                        help="humans' durations: the _dur.txt columns (default), or the learning "
                        "curve's first repetition, int(c + k), as HybridNet's environment has them")
    parser.add_argument("--risk", type=float, default=None,
                        help="the problem's risk, in (0, 1) (default: not written, so 0.05)")
    args = parser.parse_args()
    if args.risk is not None and not 0.0 < args.risk < 1.0:
        print(f"hybridnet-import: error: --risk {args.risk} is not in (0, 1)", file=sys.stderr)
        sys.exit(2)
    try:
        problem = convert(args.prefix, args.human_durations, args.risk)
    except BadInput as error:
        print(f"hybridnet-import: error: {error}", file=sys.stderr)
        sys.exit(2)
    text = json.dumps(problem, indent=2) + "\n"
    if args.output == "-":
        sys.stdout.write(text)
        return
    try:
        with open(args.output, "w", encoding="utf-8") as handle:
            handle.write(text)
    except OSError as error:
        print(f"hybridnet-import: error: {args.output}: cannot be written ({error})",
              file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
