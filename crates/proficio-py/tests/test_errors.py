"""Every class of bad input raises InputError with the command line's message."""

import json

import pytest

import proficio


def cli_error(cli, *args):
    status, _, err = cli(*args)
    assert status == 2, err
    first = err.splitlines()[0]
    assert first.startswith("proficio: error: ")
    return first[len("proficio: error: "):]


BAD_PROBLEMS = {
    "empty": "",
    "malformed": '{"version": 1, "agents": [',
    "wrong-shape": '{"version": 1, "agents": 3, "skills": [], "jobs": []}',
    "version": '{"version": 7, "agents": [], "skills": [], "jobs": []}',
    "duplicate": json.dumps({
        "version": 1,
        "agents": [{"id": "a", "kind": "human"}, {"id": "a", "kind": "robot"}],
        "skills": [], "jobs": [],
    }),
    "unknown-task": json.dumps({
        "version": 1,
        "agents": [{"id": "a", "kind": "human"}],
        "skills": [{"agent": "a", "task": "t", "c": 10, "k": 1, "beta": 0.5, "sd": 1}],
        "jobs": [{"id": "j", "task": "nope"}],
    }),
    "negative": json.dumps({
        "version": 1,
        "agents": [{"id": "a", "kind": "human"}],
        "skills": [{"agent": "a", "task": "t", "c": -10, "k": 1, "beta": 0.5, "sd": 1}],
        "jobs": [{"id": "j", "task": "t"}],
    }),
}


@pytest.mark.parametrize("case", sorted(BAD_PROBLEMS))
def test_a_bad_problem_file_raises_the_cli_message(cli, examples, tmp_path, case):
    path = tmp_path / f"{case}.json"
    path.write_text(BAD_PROBLEMS[case])
    expected = cli_error(cli, "evaluate", path, examples / "lego-cell.schedule.json")
    with pytest.raises(proficio.InputError) as raised:
        proficio.Problem.from_file(str(path))
    assert str(raised.value) == expected
    assert isinstance(raised.value, ValueError)
    # From text the message is the same without the file's name.
    with pytest.raises(proficio.InputError) as raised:
        proficio.Problem.from_json(BAD_PROBLEMS[case])
    assert f"{path}: {raised.value}" == expected


def test_an_unreadable_file_raises_the_cli_message(cli, examples, tmp_path):
    missing = tmp_path / "missing.json"
    expected = cli_error(cli, "evaluate", missing, examples / "lego-cell.schedule.json")
    with pytest.raises(proficio.InputError) as raised:
        proficio.Problem.from_file(str(missing))
    assert str(raised.value) == expected


def test_a_schedule_that_does_not_fit_raises_the_cli_message(cli, examples, tmp_path):
    schedule = json.loads((examples / "lego-cell.schedule.json").read_text())
    first = next(iter(schedule["agents"]))
    schedule["agents"]["nobody"] = schedule["agents"].pop(first)
    path = tmp_path / "schedule.json"
    path.write_text(json.dumps(schedule))
    expected = cli_error(cli, "evaluate", examples / "lego-cell.json", path)
    problem = proficio.Problem.from_file(str(examples / "lego-cell.json"))
    bad = proficio.Schedule.from_file(str(path))
    for call in (
        lambda: proficio.evaluate(problem, bad),
        lambda: proficio.montecarlo_makespans(problem, bad, 10),
        lambda: proficio.solve(problem, start=bad, generations=1),
    ):
        with pytest.raises(proficio.InputError) as raised:
            call()
        assert str(raised.value) == expected


def test_observations_of_unknown_agents_raise_the_cli_message(cli, examples, tmp_path):
    path = tmp_path / "times.json"
    path.write_text(json.dumps({
        "version": 1,
        "observations": [{"agent": "zoe", "task": "build-car", "duration": 80}],
    }))
    expected = cli_error(cli, "update", examples / "lego-cell.json", path)
    problem = proficio.Problem.from_file(str(examples / "lego-cell.json"))
    with pytest.raises(proficio.InputError) as raised:
        proficio.update(problem, proficio.Observations.from_file(str(path)))
    assert str(raised.value) == expected


def test_options_out_of_range_are_input_errors():
    problem = proficio.Problem.lego_cell()
    schedule = proficio.solve(problem, generations=2)
    cases = [
        (lambda: proficio.solve(problem, lambda_=-1), "--lambda must be a finite number >= 0"),
        (lambda: proficio.solve(problem, time_limit=0), "--time-limit must be a positive"),
        (lambda: proficio.solve(problem, pin=["build-car#1"]), "--pin needs --start"),
        (lambda: proficio.evaluate(problem, schedule, method="guess"), "unknown method `guess`"),
        (lambda: proficio.evaluate(problem, schedule, samples=0), "samples must lie in"),
        (lambda: proficio.update(problem, proficio.Observations.from_json(
            '{"version": 1, "observations": []}'), estimator="oracle"), "unknown estimator"),
        (lambda: proficio.Session(problem, strategy="greedy"), "unknown strategy `greedy`"),
        (lambda: proficio.Session(problem, rounds=0), "rounds must lie in [1, 100], found 0"),
        (lambda: proficio.Session(problem, generations=10_001), "generations must lie in [1, 10000]"),
        (lambda: proficio.simulate(problem, shared=2.0), "shared must lie in [0, 1]"),
        (lambda: proficio.simulate(problem, transfer=-0.1), "transfer must lie in [0, 1]"),
        (lambda: proficio.SimulatedTeam(problem, transfer=1.5), "transfer must lie in [0, 1]"),
        (lambda: proficio.SimulatedTeam(problem, shared=-1), "shared must lie in [0, 1]"),
        (lambda: proficio.SimulatedTeam(problem, spread=float("nan")), "spread must be a finite"),
        (lambda: proficio.generate(jobs=0), "jobs"),
    ]
    for call, message in cases:
        with pytest.raises(proficio.InputError) as raised:
            call()
        assert message in str(raised.value)


def test_a_session_refuses_times_of_another_round_and_stays_as_it_was():
    problem = proficio.Problem.lego_cell()
    session = proficio.Session(problem, rounds=2, generations=10)
    team = proficio.SimulatedTeam(problem, seed=1)
    times = team.perform(session)
    before = session.to_json()
    with pytest.raises(proficio.InputError) as raised:
        session.record(2, times)
    assert "open round is 1" in str(raised.value)
    assert session.to_json() == before
    session.record(1, times)
    assert session.round == 2


def test_a_grid_beyond_its_memory_budget_is_refused_with_the_cli_message(cli, tmp_path):
    n = 3000
    problem = {
        "version": 1,
        "agents": [{"id": "ann", "kind": "human"}],
        "skills": [{"agent": "ann", "task": "t", "c": 30, "k": 10, "beta": 0.3, "sd": 2}],
        "jobs": [{"id": f"j{i}", "task": "t"} for i in range(n)],
        "precedence": [{"before": f"j{i}", "after": f"j{i + 1}"} for i in range(n - 1)],
    }
    schedule = {"version": 1, "agents": {"ann": [f"j{i}" for i in range(n)]}}
    (tmp_path / "p.json").write_text(json.dumps(problem))
    (tmp_path / "s.json").write_text(json.dumps(schedule))
    expected = cli_error(
        cli, "evaluate", tmp_path / "p.json", tmp_path / "s.json", "--method", "quadrature",
        "--memory-budget", "16M",
    )
    with pytest.raises(proficio.InputError) as raised:
        proficio.evaluate(
            proficio.Problem.from_json(json.dumps(problem)),
            proficio.Schedule.from_json(json.dumps(schedule)),
            method="quadrature",
            memory_budget=16 << 20,
        )
    assert str(raised.value) == expected
    assert "16" in expected
