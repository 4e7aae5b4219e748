#!/usr/bin/env python3
"""`proficio solve` against OR-Tools CP-SAT on HybridNet instances (BENCHMARKS.md, "HybridNet
large test set").

    scripts/hybridnet-benchmark.py DATA_DIR --out OUT [--first 1] [--last 10] [--time-limit 10]

For each instance `DATA_DIR/problem_NNNN` from `--first` to `--last` it converts the files with
`scripts/hybridnet-import.py` into `OUT/problem_NNNN.json`, runs `proficio solve PROBLEM
--time-limit T --seed S` (the release binary, `target/release/proficio`) and then
`scripts/cp-sat-peer.sh PROBLEM --time-limit T` (one worker), one after the other so that they do
not share the cores, and evaluates both schedules with `proficio evaluate --method mean` (the
problems are deterministic). It prints one tab-separated row per instance and a summary: the
mean of our makespan over CP-SAT's on the instances where CP-SAT found a schedule, and on how
many of those our schedule meets every deadline. The load average (`/proc/loadavg`) is printed
before each instance, since the machine may be shared. `--human-durations` goes to the
converter. Standard library only; exit status 2 for bad arguments or a missing instance, 1 when a
program fails.
"""

import argparse
import json
import math
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def fail(message, status=1):
    print(f"hybridnet-benchmark: error: {message}", file=sys.stderr)
    sys.exit(status)


def run(args, stdout=None):
    done = subprocess.run(args, stdout=stdout, stderr=subprocess.PIPE, text=True)
    if done.returncode != 0:
        fail(f"`{' '.join(args)}` exited with {done.returncode}:\n{done.stderr}")
    return done


def evaluate(binary, problem, schedule):
    """(makespan, every deadline met) of a schedule, by `proficio evaluate --method mean`."""
    out = run([binary, "evaluate", problem, schedule, "--method", "mean"],
              stdout=subprocess.PIPE).stdout
    evaluation = json.loads(out)
    return evaluation["makespan"]["mean"], all(d["met"] for d in evaluation["deadlines"])


def load():
    try:
        with open("/proc/loadavg", encoding="utf-8") as handle:
            return " ".join(handle.read().split()[:3])
    except OSError:
        return "-"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("data", help="the folder of the instances (problem_NNNN_dur.txt, ...)")
    parser.add_argument("--out", required=True, help="folder for problems, schedules and status")
    parser.add_argument("--first", type=int, default=1)
    parser.add_argument("--last", type=int, default=10)
    parser.add_argument("--time-limit", type=float, default=10.0, help="seconds, each solver")
    parser.add_argument("--seed", type=int, default=1, help="proficio solve's seed (default 1)")
    parser.add_argument("--binary", default=os.path.join(ROOT, "target", "release", "proficio"))
    parser.add_argument("--human-durations", choices=["table", "curve"], default="table",
                        help="the converter's choice of the humans' durations (default table)")
    args = parser.parse_args()
    if args.first < 1 or args.last < args.first:
        fail("--first must be at least 1 and --last no smaller", 2)
    if not (args.time_limit > 0 and math.isfinite(args.time_limit)):
        fail("--time-limit must be a positive number of seconds", 2)
    if not os.access(args.binary, os.X_OK):
        fail(f"{args.binary}: not an executable (cargo build --release -p proficio-cli)", 2)
    os.makedirs(args.out, exist_ok=True)
    limit = f"{args.time_limit:g}"

    print("instance\tjobs\tagents\tcp_sat_status\tcp_sat_makespan\tcp_sat_met\tours_makespan"
          "\tours_met\tratio\tload")
    ratios, solved, ours_feasible_there, ours_feasible = [], 0, 0, 0
    for number in range(args.first, args.last + 1):
        name = f"problem_{number:04d}"
        prefix = os.path.join(args.data, name)
        if not os.path.exists(prefix + "_dur.txt"):
            fail(f"{prefix}_dur.txt: no such instance", 2)
        problem = os.path.join(args.out, name + ".json")
        run([sys.executable, os.path.join(ROOT, "scripts", "hybridnet-import.py"), prefix,
             "-o", problem, "--human-durations", args.human_durations])
        with open(problem, encoding="utf-8") as handle:
            data = json.load(handle)
        before = load()

        ours = os.path.join(args.out, name + ".ours.json")
        with open(ours, "w", encoding="utf-8") as handle:
            run([args.binary, "solve", problem, "--time-limit", limit, "--seed",
                 str(args.seed), "--quiet"], stdout=handle)
        peer = os.path.join(args.out, name + ".cp-sat.json")
        status_path = os.path.join(args.out, name + ".cp-sat.status.json")
        run([os.path.join(ROOT, "scripts", "cp-sat-peer.sh"), problem, "--schedule", peer,
             "--status", status_path, "--time-limit", limit])
        with open(status_path, encoding="utf-8") as handle:
            status = json.load(handle)["status"]

        our_makespan, our_met = evaluate(args.binary, problem, ours)
        ours_feasible += our_met
        peer_makespan, peer_met, ratio = None, None, None
        if status in ("optimal", "feasible"):
            peer_makespan, peer_met = evaluate(args.binary, problem, peer)
            if peer_met:
                solved += 1
                ours_feasible_there += our_met
                ratio = our_makespan / peer_makespan
                ratios.append(ratio)

        def cell(value):
            if value is None:
                return "-"
            return f"{value:g}" if isinstance(value, float) else str(value)

        print("\t".join([
            name, str(len(data["jobs"])), str(len(data["agents"])), status, cell(peer_makespan),
            cell(None if peer_met is None else ("yes" if peer_met else "NO")), cell(our_makespan),
            "yes" if our_met else "NO", "-" if ratio is None else f"{ratio:.4f}", before,
        ]), flush=True)

    print(f"# instances: {args.last - args.first + 1}; ours meets every deadline on "
          f"{ours_feasible}; CP-SAT finds a schedule meeting them on {solved}, where ours "
          f"meets them on {ours_feasible_there}")
    if ratios:
        mean = sum(ratios) / len(ratios)
        geometric = math.exp(sum(math.log(r) for r in ratios) / len(ratios))
        print(f"# ours / CP-SAT makespan where CP-SAT solves: mean {mean:.4f} "
              f"(geometric {geometric:.4f}), better on {sum(r < 1 for r in ratios)}, "
              f"equal on {sum(r == 1 for r in ratios)}, worse on {sum(r > 1 for r in ratios)}")


if __name__ == "__main__":
    main()
