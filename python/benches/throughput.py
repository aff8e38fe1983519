"""Throughput of `simulate_many` against the CLI's `sweep` of the same 10^6 designs
and against a Python loop of `simulate`, measured in one run.

    python python/benches/throughput.py [path/to/stickslip]

The grid is benches/problems/million-designs.toml (10 x 10 x 100 x 100 designs).
Each timing is the best of a few repetitions (the machine is shared).
"""

import os
import subprocess
import sys
import tempfile
import time

import numpy as np

import stickslip as ss

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
PROBLEM = os.path.join(ROOT, "benches", "problems", "million-designs.toml")
BINARY = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "target", "release", "stickslip")


def best(run, repeat=3):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return min(times)


def grid():
    mu, ratio, zeta, u = np.meshgrid(
        np.linspace(0.1, 0.5, 10),
        np.linspace(1.1, 1.8, 10),
        np.linspace(0.0, 1.1, 100),
        np.linspace(0.05, 0.5, 100),
        indexing="ij",
    )
    return dict(mass=1.0, stiffness=2.0, damping_ratio=zeta, drive_velocity=u, mu=mu, static_ratio=ratio)


def main():
    designs = grid()
    with tempfile.TemporaryDirectory() as out:
        cli = best(lambda: subprocess.run([BINARY, "-q", "sweep", PROBLEM, "--out", out], check=True))
    many = best(lambda: ss.simulate_many(**designs))
    one = best(lambda: ss.simulate_many(**designs, threads=1))
    problem = ss.load(os.path.join(ROOT, "problems", "seed-sample.toml"))
    count = 2000
    zetas = np.linspace(0.0, 1.1, count)
    loop = best(lambda: [ss.simulate(problem.with_(**{"system.damping_ratio": float(z)})) for z in zetas], 1)
    per_design_loop = loop / count
    per_design_many = many / 1e6
    print(f"CLI sweep of 10^6 designs (CSV to disk, whole process): {cli:.3f} s")
    print(f"simulate_many of the same 10^6 designs, all cores:      {many:.3f} s ({many / cli:.2f}x the CLI)")
    print(f"simulate_many, threads=1:                               {one:.3f} s")
    print(f"a loop of ss.simulate over {count} designs:             {loop:.3f} s "
          f"({per_design_loop * 1e6:.1f} us per design)")
    print(f"simulate_many per design: {per_design_many * 1e9:.0f} ns, "
          f"{per_design_loop / per_design_many:.0f}x faster than the loop")


if __name__ == "__main__":
    main()
