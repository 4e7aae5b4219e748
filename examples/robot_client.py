#!/usr/bin/env python3
"""The robot's side of a live round: follow the console's live stream and
post the robot's own events (standard library only).

    python3 examples/robot_client.py --console http://127.0.0.1:8080 \\
        --session 1 --robot sawyer [--seconds-per-job 20]

With a console that has a token, give it in the environment as
`PROFICIO_TOKEN` (as `proficio serve` takes it; `--token` works too, but the
command line shows in `ps`): every request, the stream's included, carries it
as `Authorization: Bearer TOKEN`.

The console sends every new state of the session's current round on
`GET /api/sessions/{id}/live/stream` (Server-Sent Events: one JSON state per
`data:` line, `FORMAT.md` "Live rounds"). Whenever the robot is free, the
round has started, and the robot's next planned job has every predecessor
finished, the client starts it (`POST .../events`), does the work (here it
only waits `--seconds-per-job`; a real controller runs the fetch), and posts
its finish. Every event carries an id made of the round, the job and the
kind, so a post retried after a lost answer is applied once. The plan it
follows is the state's `plan`, which changes when the console re-plans.
"""

import argparse
import json
import os
import threading
import time
import urllib.error
import urllib.request


def post(console, path, body, token):
    """POST JSON; returns (status, decoded JSON answer)."""
    headers = {"Content-Type": "application/json"}
    if token:
        headers["Authorization"] = "Bearer " + token
    request = urllib.request.Request(
        console + path, data=json.dumps(body).encode(), headers=headers, method="POST"
    )
    try:
        with urllib.request.urlopen(request, timeout=60) as answer:
            return answer.status, json.load(answer)
    except urllib.error.HTTPError as error:
        return error.code, json.load(error)


def states(console, session, token):
    """Yields each state the live stream sends (reconnecting when it drops)."""
    url = f"{console}/api/sessions/{session}/live/stream"
    headers = {"Authorization": "Bearer " + token} if token else {}
    while True:
        try:
            request = urllib.request.Request(url, headers=headers)
            with urllib.request.urlopen(request, timeout=60) as stream:
                data = []
                for raw in stream:
                    line = raw.decode().rstrip("\r\n")
                    if line.startswith("data:"):
                        data.append(line[5:].lstrip())
                    elif not line and data:
                        yield json.loads("".join(data))
                        data = []
        except (urllib.error.URLError, TimeoutError, ConnectionError):
            time.sleep(1.0)


def next_job(state, robot):
    """The robot's next job to start now, or None (busy, or waiting)."""
    if not state["started"] or state["recorded"]:
        return None
    jobs = {job["job"]: job for job in state["jobs"]}
    if any(j["agent"] == robot and j["state"] == "started" for j in jobs.values()):
        return None
    for name in state["plan"]["agents"].get(robot, []):
        if jobs[name]["state"] == "planned":
            return name
    return None


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--console", default="http://127.0.0.1:8080")
    parser.add_argument("--session", type=int, required=True)
    parser.add_argument("--robot", required=True, help="the robot's agent id")
    parser.add_argument(
        "--token",
        default=os.environ.get("PROFICIO_TOKEN"),
        help="the console's token (default: PROFICIO_TOKEN from the environment)",
    )
    parser.add_argument("--seconds-per-job", type=float, default=20.0)
    args = parser.parse_args()
    working = threading.Lock()

    def work(round_, job):
        """Does the robot's jobs one after another while the answers name one
        (a state that arrives while the robot works is not missed: each
        finish's answer is the state after it)."""
        while job is not None:
            events = f"/api/sessions/{args.session}/rounds/{round_}/events"
            start = {"id": f"robot-{round_}-{job}-start", "job": job, "event": "start"}
            status, answer = post(args.console, events, start, args.token)
            if status != 200:
                # Not startable yet (a predecessor is running): a later state decides.
                print(f"start {job}: {status} {answer.get('error')}")
                break
            print(f"round {round_}: started {job}")
            time.sleep(args.seconds_per_job)
            finish = {"id": f"robot-{round_}-{job}-finish", "job": job, "event": "finish"}
            status, answer = post(args.console, events, finish, args.token)
            print(f"round {round_}: finished {job} ({status})")
            job = next_job(answer, args.robot) if status == 200 else None
        working.release()

    for state in states(args.console, args.session, args.token):
        job = next_job(state, args.robot)
        if job is not None and working.acquire(blocking=False):
            threading.Thread(target=work, args=(state["round"], job), daemon=True).start()


if __name__ == "__main__":
    main()
