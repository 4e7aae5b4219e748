"""Simulates a session of the bundled LEGO cell with each strategy and plots
the makespan by round.

    python crates/proficio-py/examples/plot_session.py [--rounds 5] [--seed 1] [--out makespan.png]
"""

import argparse

import matplotlib

matplotlib.use("Agg")  # a file, no window
import matplotlib.pyplot as plt

import proficio


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", default="makespan-by-round.png")
    args = parser.parse_args()

    cell = proficio.Problem.lego_cell()
    fig, ax = plt.subplots(figsize=(7, 4))
    for strategy in proficio.strategies():
        # The same seed draws the same simulated team for every strategy.
        trace = proficio.simulate(cell, strategy=strategy, rounds=args.rounds, seed=args.seed)
        rounds = [r["round"] for r in trace["rounds"]]
        ax.plot(rounds, [r["makespan"] for r in trace["rounds"]], marker="o", label=strategy)
        print(f"{strategy:16s}", " ".join(f"{r['makespan']:6.1f}" for r in trace["rounds"]))
    ax.set_xlabel("round")
    ax.set_ylabel("observed makespan (seconds)")
    ax.set_xticks(range(1, args.rounds + 1))
    ax.set_title(f"LEGO cell, one simulated team (seed {args.seed})")
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
