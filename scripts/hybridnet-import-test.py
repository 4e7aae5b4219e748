#!/usr/bin/env python3
"""Tests of `scripts/hybridnet-import.py` on a tiny hand-written instance
(`scripts/testdata/hybridnet/problem_0001_*`: three tasks, one robot, one human), through the real
`proficio validate` and `proficio evaluate`. `.ci/run` runs it after the tests, which built the
binary; `PROFICIO_CLI` names another one. Standard library only:

    python3 scripts/hybridnet-import-test.py

The instance, worked out by hand (durations robot / human, the human's curve `c + k`):

    task 1: 10 / 20 (curve 12 + 6 = 18)     task 3 starts >= 4 s after task 1 finishes
    task 2: 15 /  5 (curve  4 + 3 =  7)     task 2 finishes by 20 s
    task 3:  7 /  9 (curve  8 + 0 =  8)
"""

import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
SCRIPT = os.path.join(HERE, "hybridnet-import.py")
DATA = os.path.join(HERE, "testdata", "hybridnet")
PROFICIO = os.environ.get("PROFICIO_CLI", os.path.join(ROOT, "target", "debug", "proficio"))


def convert(prefix, *options):
    return subprocess.run([sys.executable, SCRIPT, prefix, *options], capture_output=True,
                          text=True)


class Converted(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp()

    def tearDown(self):
        shutil.rmtree(self.dir)

    def problem(self, *options):
        out = os.path.join(self.dir, "problem.json")
        done = convert(os.path.join(DATA, "problem_0001"), "-o", out, *options)
        self.assertEqual(done.returncode, 0, done.stderr)
        with open(out, encoding="utf-8") as handle:
            return out, json.load(handle)

    def evaluate(self, problem, lists):
        schedule = os.path.join(self.dir, "schedule.json")
        with open(schedule, "w", encoding="utf-8") as handle:
            json.dump({"version": 1, "agents": lists}, handle)
        done = subprocess.run([PROFICIO, "validate", problem, schedule], capture_output=True,
                              text=True)
        self.assertEqual(done.returncode, 0, done.stderr)
        done = subprocess.run([PROFICIO, "evaluate", problem, schedule, "--method", "mean"],
                              capture_output=True, text=True)
        self.assertEqual(done.returncode, 0, done.stderr)
        evaluation = json.loads(done.stdout)
        return evaluation["makespan"]["mean"], [d["met"] for d in evaluation["deadlines"]]

    def test_the_files_become_a_deterministic_problem(self):
        _, problem = self.problem()
        self.assertEqual(problem["agents"], [{"id": "robot-1", "kind": "robot"},
                                             {"id": "human-1", "kind": "human"}])
        durations = {(s["agent"], s["task"]): s["c"] for s in problem["skills"]}
        self.assertEqual(durations, {
            ("robot-1", "task-1"): 10, ("human-1", "task-1"): 20,
            ("robot-1", "task-2"): 15, ("human-1", "task-2"): 5,
            ("robot-1", "task-3"): 7, ("human-1", "task-3"): 9,
        })
        self.assertTrue(all(s["k"] == 0 and s["beta"] == 0 and s["sd"] == 0
                            for s in problem["skills"]))
        self.assertEqual([j["id"] for j in problem["jobs"]], ["task-1", "task-2", "task-3"])
        # `3 1 4`: task 3 starts at least 4 after task 1 finishes.
        self.assertEqual(problem["precedence"],
                         [{"before": "task-1", "after": "task-3", "wait": 4.0}])
        self.assertEqual(problem["deadlines"], [{"job": "task-2", "by": 20.0}])
        self.assertNotIn("risk", problem)

    def test_the_human_curve_gives_the_first_repetition(self):
        _, problem = self.problem("--human-durations", "curve", "--risk", "0.1")
        durations = {(s["agent"], s["task"]): s["c"] for s in problem["skills"]}
        self.assertEqual([durations[("human-1", f"task-{t}")] for t in (1, 2, 3)], [18, 7, 8])
        # Robots keep their column.
        self.assertEqual([durations[("robot-1", f"task-{t}")] for t in (1, 2, 3)], [10, 15, 7])
        self.assertEqual(problem["risk"], 0.1)

    def test_proficio_times_the_schedules_as_worked_out_by_hand(self):
        path, _ = self.problem()
        # Robot: task 1 (0-10), task 3 from 10 + 4 (14-21); human: task 2 (0-5).
        self.assertEqual(self.evaluate(path, {"robot-1": ["task-1", "task-3"],
                                              "human-1": ["task-2"]}), (21.0, [True]))
        # Robot: task 2 (0-15); human: task 1 (0-20), task 3 from 24 (24-33).
        self.assertEqual(self.evaluate(path, {"robot-1": ["task-2"],
                                              "human-1": ["task-1", "task-3"]}), (33.0, [True]))
        path, _ = self.problem("--human-durations", "curve")
        # Human: task 1 (0-18), task 3 from 22 (22-30).
        self.assertEqual(self.evaluate(path, {"robot-1": ["task-2"],
                                              "human-1": ["task-1", "task-3"]}), (30.0, [True]))
        # All on the robot: task 1 (0-10), task 3 (14-21), task 2 (21-36), past its 20.
        self.assertEqual(self.evaluate(path, {"robot-1": ["task-1", "task-3", "task-2"],
                                              "human-1": []}), (36.0, [False]))


class BadInput(unittest.TestCase):
    """Each broken copy of the instance is refused with exit status 2 and a message that names
    the file, the line and the problem."""

    def setUp(self):
        self.dir = tempfile.mkdtemp()
        for name in os.listdir(DATA):
            shutil.copy(os.path.join(DATA, name), self.dir)
        self.prefix = os.path.join(self.dir, "problem_0001")

    def tearDown(self):
        shutil.rmtree(self.dir)

    def refused(self, suffix, text, *expected):
        with open(self.prefix + suffix, "w", encoding="utf-8") as handle:
            handle.write(text)
        done = convert(self.prefix)
        self.assertEqual(done.returncode, 2, done.stderr)
        self.assertTrue(done.stderr.startswith("hybridnet-import: error: "), done.stderr)
        for e in expected:
            self.assertIn(e, done.stderr)
        self.assertNotIn("Traceback", done.stderr)

    def test_a_missing_file(self):
        os.remove(self.prefix + "_wait.txt")
        done = convert(self.prefix)
        self.assertEqual(done.returncode, 2)
        self.assertIn("problem_0001_wait.txt: no such file", done.stderr)

    def test_an_unknown_task(self):
        self.refused("_wait.txt", "3 1 4\n9 1 2\n", "_wait.txt:2:", "task 9 is not one of the 3")

    def test_a_duration_that_is_not_a_number(self):
        self.refused("_dur.txt", "10 20\n15 x\n7 9\n", "_dur.txt:2:", "`x` is not a whole number")

    def test_a_short_row(self):
        self.refused("_dur.txt", "10 20\n15\n7 9\n", "_dur.txt:2:",
                     "1 number where every row has 2")

    def test_a_zero_duration(self):
        self.refused("_dur.txt", "10 20\n0 5\n7 9\n", "_dur.txt:2:", "duration 0 is not positive")

    def test_curves_that_are_not_six_numbers_a_human(self):
        self.refused("_human.txt", "12 1 6 1 50\n4 1 3 1 40\n8 1 0 0 30\n", "_human.txt:1:",
                     "not a multiple of 6")

    def test_curves_for_other_tasks(self):
        self.refused("_human.txt", "12 1 6 1 50 5\n", "1 rows where", "has 3 tasks")

    def test_a_task_that_waits_for_itself(self):
        self.refused("_wait.txt", "2 2 1\n", "_wait.txt:1:", "task 2 waits for itself")

    def test_a_cycle_of_waits(self):
        self.refused("_wait.txt", "3 1 4\n1 3 1\n", "the waits form a cycle through tasks 1, 3")

    def test_a_deadline_row_of_three(self):
        self.refused("_ddl.txt", "2 20 1\n", "_ddl.txt:1:", "3 numbers where every row has 2")

    def test_a_risk_out_of_range(self):
        done = convert(self.prefix, "--risk", "1.5")
        self.assertEqual(done.returncode, 2)
        self.assertIn("--risk 1.5 is not in (0, 1)", done.stderr)


if __name__ == "__main__":
    if not os.access(PROFICIO, os.X_OK):
        print(f"hybridnet-import-test: {PROFICIO} is not built (cargo build -p proficio-cli)",
              file=sys.stderr)
        sys.exit(2)
    unittest.main()
