"""The package gives exactly the command line's output on the bundled example."""

import json
import re

import numpy as np
import pytest

import proficio


def cli_json(cli, *args):
    status, out, err = cli(*args)
    assert status == 0, err
    return json.loads(out)


@pytest.mark.parametrize("method", ["bound", "grid-bound", "clark", "montecarlo"])
def test_evaluate_is_the_cli_evaluation(cli, examples, method):
    problem = proficio.Problem.from_file(str(examples / "lego-cell.json"))
    schedule = proficio.Schedule.from_file(str(examples / "lego-cell.schedule.json"))
    ours = proficio.evaluate(problem, schedule, method=method, samples=20000, seed=4)
    theirs = cli_json(
        cli, "evaluate", examples / "lego-cell.json", examples / "lego-cell.schedule.json",
        "--method", method, "--samples", 20000, "--seed", 4,
    )
    assert ours == theirs


def test_montecarlo_makespans_are_the_evaluators_samples(examples):
    problem = proficio.Problem.from_file(str(examples / "lego-cell.json"))
    schedule = proficio.Schedule.from_file(str(examples / "lego-cell.schedule.json"))
    samples = proficio.montecarlo_makespans(problem, schedule, samples=20000, seed=4)
    assert isinstance(samples, np.ndarray) and samples.shape == (20000,)
    assert np.array_equal(samples, proficio.montecarlo_makespans(problem, schedule, 20000, 4))
    evaluation = proficio.evaluate(problem, schedule, method="montecarlo", samples=20000, seed=4)
    # The evaluator's mean is the mean of these very samples.
    assert samples.mean() == pytest.approx(evaluation["makespan"]["mean"], rel=1e-12)


def test_solve_with_generations_is_the_cli_schedule(cli, examples):
    problem = proficio.Problem.from_file(str(examples / "lego-cell.json"))
    ours = proficio.solve(problem, generations=25, seed=3)
    theirs = cli_json(
        cli, "solve", examples / "lego-cell.json", "--generations", 25, "--seed", 3, "--quiet"
    )
    assert json.loads(ours.to_json()) == theirs


def test_solve_from_a_start_file_is_the_cli_schedule(cli, examples, tmp_path):
    problem = proficio.Problem.from_file(str(examples / "lego-cell.json"))
    start = tmp_path / "start.json"
    start.write_text(proficio.solve(problem, generations=5, seed=1).to_json())
    ours = proficio.solve(
        problem, generations=10, seed=3, lambda_=20.0,
        start=proficio.Schedule.from_file(str(start)), pin=["build-car#1"],
    )
    theirs = cli_json(
        cli, "solve", examples / "lego-cell.json", "--generations", 10, "--seed", 3, "--quiet",
        "--start", start, "--pin", "build-car#1", "--lambda", 20,
    )
    assert json.loads(ours.to_json()) == theirs
    assert "build-car#1" in ours.pinned


@pytest.mark.parametrize("estimator", ["posterior", "map", "kalman"])
def test_update_is_the_cli_update(cli, examples, estimator):
    problem = proficio.Problem.from_file(str(examples / "lego-cell.json"))
    observations = proficio.Observations.from_file(str(examples / "lego-cell.observations.json"))
    ours = proficio.update(problem, observations, estimator=estimator)
    theirs = cli_json(
        cli, "update", examples / "lego-cell.json", examples / "lego-cell.observations.json",
        "--estimator", estimator,
    )
    assert ours.to_dict() == theirs


def test_simulate_is_the_cli_trace(cli, examples):
    problem = proficio.Problem.from_file(str(examples / "lego-cell.json"))
    ours = proficio.simulate(
        problem, strategy="explore-exploit", rounds=3, seed=5, generations=30
    )
    theirs = cli_json(
        cli, "simulate", examples / "lego-cell.json", "--json", "--strategy", "explore-exploit",
        "--rounds", 3, "--seed", 5, "--generations", 30,
    )
    assert ours == theirs
    # On seed 0 exploring moves kits, and the trace says which, as the command line's does.
    moved = proficio.simulate(
        problem, strategy="explore-exploit", rounds=3, seed=0, generations=30
    )
    assert any(r["explored"] for r in moved["rounds"][1:])
    assert moved == cli_json(
        cli, "simulate", examples / "lego-cell.json", "--json", "--strategy", "explore-exploit",
        "--rounds", 3, "--seed", 0, "--generations", 30,
    )


def test_simulate_with_transfer_is_the_cli_trace(cli, examples):
    problem = proficio.Problem.from_file(str(examples / "lego-cell.json"))
    ours = proficio.simulate(
        problem, strategy="explore-exploit", rounds=3, seed=2, generations=30, transfer=0.5
    )
    theirs = cli_json(
        cli, "simulate", examples / "lego-cell.json", "--json", "--strategy", "explore-exploit",
        "--rounds", 3, "--seed", 2, "--generations", 30, "--transfer", 0.5,
    )
    assert ours == theirs
    # The scheduler's model was told the world's transfer.
    assert all(s.get("transfer") == 0.5 for s in ours["rounds"][0]["skills"] if s["agent"] != "sawyer")


def test_prior_and_generate_are_the_cli_outputs(cli, examples):
    ours = proficio.prior(str(examples / "lego-pilot.csv"), "newcomer", bootstrap=20, seed=2)
    theirs = cli_json(
        cli, "prior", examples / "lego-pilot.csv", "--agent", "newcomer", "--bootstrap", 20,
        "--seed", 2,
    )
    assert ours == theirs
    ours = proficio.generate(jobs=30, agents=4, seed=7)
    theirs = cli_json(cli, "generate", "--jobs", 30, "--agents", 4, "--seed", 7)
    assert ours.to_dict() == theirs


def test_files_round_trip_and_show_plain_values(examples):
    problem = proficio.Problem.from_file(str(examples / "lego-cell.json"))
    assert problem.people == ["alex", "sam"]
    assert {a["id"] for a in problem.agents} == {"alex", "sam", "sawyer"}
    assert len(problem.jobs) == 12
    again = proficio.Problem.from_json(problem.to_json())
    assert again.to_dict() == problem.to_dict()
    schedule = proficio.Schedule.from_file(str(examples / "lego-cell.schedule.json"))
    assert sum(len(jobs) for jobs in schedule.agents.values()) == 12
    observations = proficio.Observations.from_file(str(examples / "lego-cell.observations.json"))
    assert len(observations) == len(observations.observations) > 0


def test_an_experiment_run_from_python_is_the_commands_report(cli, examples, tmp_path):
    options = dict(sessions=3, rounds=2, generations=5, no_replan=True, sweep_sessions=2,
                   lambdas=[0, 50], seed=2)
    problem = proficio.Problem.from_file(str(examples / "lego-cell.json"))
    ours = proficio.experiment("study", tmp_path / "py", problem=problem, **options)
    assert ours == tmp_path / "py" / "report.md"
    flags = []
    for key, value in options.items():
        flag = "--" + key.replace("_", "-")
        if value is True:
            flags.append(flag)
        else:
            flags += [flag, ",".join(map(str, value)) if isinstance(value, list) else value]
    status, _, err = cli("experiment", "study", "--out", tmp_path / "cli",
                         "--problem", examples / "lego-cell.json", *flags)
    assert status == 0, err
    for name in ["results.csv", "sessions.csv", "sweep.csv"]:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name

    def normalised(folder):
        text = (folder / "report.md").read_text()
        return re.sub(r"in \d+ s on this machine", "in N s on this machine",
                      text.replace(str(folder), "OUT"))

    assert normalised(tmp_path / "py") == normalised(tmp_path / "cli")


def test_an_experiment_refuses_unknown_settings(tmp_path):
    with pytest.raises(proficio.InputError, match="unknown field `session`"):
        proficio.experiment("study", tmp_path, session=3)
    with pytest.raises(proficio.InputError, match="unknown experiment `boundary`"):
        proficio.experiment("boundary", tmp_path)
    with pytest.raises(proficio.InputError, match="--sessions must be at least 3"):
        proficio.experiment("study", tmp_path, sessions=2)


def test_study_power_is_the_commands(cli, examples):
    data = (examples / "study-example.csv").read_text()
    ours = proficio.study_power(data, sessions=[3, 9], replicates=300, seed=4)
    theirs = cli_json(cli, "study", "power", examples / "study-example.csv",
                      "--sessions", "3,9", "--replicates", 300, "--seed", 4, "--json")
    assert [s["sessions"] for s in ours["sizes"]] == [3, 9]
    for size, row in zip(ours["sizes"], theirs):
        assert size["power"] == row["power"] and size["se"] == row["se"]
        assert size["pairs"] == row["pairs"]
    assert ours["reached"][0]["test"] == "overall"
    with pytest.raises(proficio.InputError, match="alpha must lie in"):
        proficio.study_power(data, alpha=2.0)
    with pytest.raises(proficio.InputError, match="data: line 1"):
        proficio.study_power("nonsense\n")


def test_analyze_study_with_a_survey_is_the_commands(cli, examples, tmp_path):
    # The simulated study's files: its sessions and their synthetic questionnaires.
    report = proficio.experiment("study", tmp_path, sessions=3, rounds=2, generations=5,
                                 no_replan=True, no_sweep=True)
    assert "H2 to H4" in report.read_text()
    data = (tmp_path / "sessions.csv").read_text()
    survey = (tmp_path / "survey.csv").read_text()
    ours = proficio.analyze_study(data, survey=survey)
    theirs = cli_json(cli, "study", "analyze", tmp_path / "sessions.csv",
                      "--survey", tmp_path / "survey.csv", "--json")
    assert ours == theirs
    assert [s["hypothesis"] for s in ours["questionnaire"]["scales"]] == ["H2", "H3", "H4"]
    assert "questionnaire" not in proficio.analyze_study(data)


def test_the_power_experiment_from_python_is_the_commands(cli, tmp_path):
    options = dict(teams=3, rounds=2, generations=5, sessions=[3, 5], replicates=100,
                   strategies=["exploit", "annealed"])
    proficio.experiment("power", tmp_path / "py", **options)
    status, _, err = cli("experiment", "power", "--out", tmp_path / "cli", "--teams", 3,
                         "--rounds", 2, "--generations", 5, "--sessions", "3,5",
                         "--replicates", 100, "--strategies", "exploit,annealed")
    assert status == 0, err
    for name in ["power.csv", "sessions.csv", "power.svg"]:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    with pytest.raises(proficio.InputError, match="unknown strategy `greedy`"):
        proficio.experiment("power", tmp_path, strategies=["greedy", "exploit"])
