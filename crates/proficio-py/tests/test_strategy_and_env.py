"""A callable strategy, the Gymnasium environment, and threads."""

import threading
import time

import pytest

import proficio


def test_a_callable_strategy_is_asked_every_round_and_its_weight_used():
    problem = proficio.Problem.lego_cell()
    asked = []

    def strategy(round, estimates, history):
        asked.append((round, len(history), len(estimates)))
        return 50.0 if round == 2 else None

    session = proficio.Session(problem, strategy=strategy, rounds=3, seed=2, generations=30)
    team = proficio.SimulatedTeam(problem, seed=4)
    while not session.finished:
        session.record(session.round, team.perform(session))
    assert session.strategy == "custom"
    assert [a[:2] for a in asked] == [(1, 0), (2, 1), (3, 2)]
    assert all(a[2] == len(problem.skills) for a in asked)
    lambdas = [r["lambda"] for r in session.history]
    assert lambdas[0] == 0.0 and lambdas[2] == 0.0 and lambdas[1] > 0.0
    # A weight of 50 is the paper's: round 2 is what explore-exploit plans
    # from the same history, so an explore-exploit session fed the same times
    # plans the same round 2.
    paper = proficio.Session(problem, strategy="explore-exploit", rounds=3, seed=2,
                             generations=30)
    paper.record(1, proficio.Observations.from_json(
        _times_of(session.history[0])))
    assert paper.schedule.to_json() == proficio.Schedule.from_json(
        _schedule_of(session.history[1])).to_json()
    # A custom session read back needs its callable.
    again = proficio.Session.from_json(session.to_json(), strategy=strategy)
    assert again.to_json() == session.to_json()


def _times_of(entry):
    import json
    return json.dumps({"version": 1, "round": entry["round"], "observations": entry["times"]})


def _schedule_of(entry):
    import json
    return json.dumps(entry["schedule"])


def test_a_bad_schedule_from_the_strategy_is_refused_clearly():
    problem = proficio.Problem.lego_cell()
    good = proficio.solve(problem, generations=5)
    agents = good.agents
    first = next(iter(agents))
    agents[first] = agents[first][:-1]
    import json
    bad = proficio.Schedule.from_json(json.dumps({"version": 1, "agents": agents}))
    with pytest.raises(proficio.InputError) as raised:
        proficio.Session(problem, strategy=lambda *args: bad, rounds=2, generations=5)
    message = str(raised.value)
    assert message.startswith("strategy: round 1: schedule"), message
    with pytest.raises(proficio.InputError) as raised:
        proficio.Session(problem, strategy=lambda *args: "lots", rounds=2, generations=5)
    assert "expected a number (the weight), a Schedule or None" in str(raised.value)
    # An exception inside the strategy reaches the caller as it is.
    def broken(*args):
        raise KeyError("mine")
    with pytest.raises(KeyError):
        proficio.Session(problem, strategy=broken, rounds=2, generations=5)


def test_team_env_passes_gymnasiums_check_and_is_seeded():
    gym = pytest.importorskip("gymnasium")
    from gymnasium.utils.env_checker import check_env
    from proficio.gym import TeamEnv

    env = TeamEnv(rounds=3, generations=20)
    check_env(env, skip_render_check=True)
    first, _ = env.reset(seed=11)
    rewards = []
    terminated = False
    while not terminated:
        _, reward, terminated, truncated, info = env.step([25.0])
        assert not truncated
        rewards.append(reward)
    assert len(rewards) == 3 and all(r < 0 for r in rewards)
    again, _ = env.reset(seed=11)
    assert (first == again).all()
    replay = []
    terminated = False
    while not terminated:
        _, reward, terminated, _, _ = env.step([25.0])
        replay.append(reward)
    assert replay == rewards
    robust = TeamEnv(rounds=2, generations=20, reward="robust")
    robust.reset(seed=1)
    _, reward, _, _, info = robust.step([0.0])
    assert reward < 0 and info["lambda"] == 0.0
    assert isinstance(env.observation_space, gym.spaces.Box)


def test_two_threads_solve_at_once_and_get_the_sequential_results():
    problem = proficio.generate(jobs=60, agents=4, seed=3)
    seeds = [1, 2]
    sequential = [proficio.solve(problem, generations=40, seed=s).to_json() for s in seeds]
    results = {}

    def run(seed):
        results[seed] = proficio.solve(problem, generations=40, seed=seed).to_json()

    threads = [threading.Thread(target=run, args=(s,)) for s in seeds]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert [results[s] for s in seeds] == sequential

    # The search releases the interpreter lock: a Python thread keeps counting
    # while one solve runs. Holding the lock, it could not count at all until
    # the solve returned.
    counted = 0
    stop = threading.Event()

    def count():
        nonlocal counted
        while not stop.is_set():
            counted += 1
            time.sleep(0)

    counter = threading.Thread(target=count)
    counter.start()
    time.sleep(0.01)
    before = counted
    proficio.solve(problem, generations=40, seed=9)
    during = counted - before
    stop.set()
    counter.join()
    assert during > 100, during


def test_a_simulated_team_with_a_seed_is_the_one_simulate_draws():
    # The same seed gives the same people and the same noise as `proficio simulate`: a
    # session driven round by round by the team is the command's session.
    problem = proficio.Problem.lego_cell()
    trace = proficio.simulate(problem, strategy="explore-exploit", rounds=3, seed=5,
                              generations=30)
    session = proficio.Session(problem, strategy="explore-exploit", rounds=3, seed=5,
                               generations=30)
    team = proficio.SimulatedTeam(problem, seed=5)
    while not session.finished:
        session.record(session.round, team.perform(session))
    assert len(session.history) == len(trace["rounds"]) == 3
    for ours, theirs in zip(session.history, trace["rounds"]):
        assert ours["schedule"] == theirs["schedule"]
        assert ours["times"] == theirs["observations"]
        assert ours["makespan"] == theirs["makespan"]
        assert ours["explored"] == theirs["explored"]
