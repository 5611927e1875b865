"""docs/cable-hysteresis.png: the README's cable-friction figure. examples/hysteresis.csv
(a bend and return) solved statically without friction and with mu_cable = 0.15, motor
tension against cable displacement. Run from the repository root with the package
installed."""

import argparse
import os

from usrt import _core, plots
from usrt.run_trajectory import run

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default=os.path.join(ROOT, "docs", "cable-hysteresis.png"))
    parser.add_argument("--mu", type=float, default=0.15)
    args = parser.parse_args(argv)
    trajectory = os.path.join(ROOT, "examples", "hysteresis.csv")
    solutions = [(f"mu = {mu:g}", run(trajectory, "static", params=_core.Parameters(mu_cable=mu)))
                 for mu in (0.0, args.mu)]
    plots.motor_tension_loops(args.out, solutions, "bend and return (examples/hysteresis.csv), static model")
    print(args.out)


if __name__ == "__main__":
    main()
