#!/usr/bin/env python3
"""Times Python's Simulator.step against the same run in C++ (docs/python.md, "A controller in
Python"): a timed script, not a test. For each solver it runs bench_stepper (Google Benchmark:
100 steps of 10 ms of bench/stepper_case.toml with SteppedRun, and the same 1 s as one run),
then 100 Simulator.step calls of 10 ms on the same case, best and median of REPEATS rounds, and
prints the per-step times and their ratios to the C++ figures of the same run. All are CPU
times of the process (Google Benchmark's cpu_time, Python's time.process_time): on a loaded
machine the wall-clock times of the two programs differ by how much of a core each was given.

    PYTHONPATH=build/python python3 bench/python_stepper.py [BUILD_DIR] [REPEATS]
"""

import json
import pathlib
import statistics
import subprocess
import sys
import time

import tcpfinger

ROOT = pathlib.Path(__file__).resolve().parents[1]
BUILD = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "build"
REPEATS = int(sys.argv[2]) if len(sys.argv) > 2 else 7
SOLVERS = ["rk45", "rk4", "bdf", "rosenbrock"]
STEPS, DT = 100, 0.01


def cpp_times():
    p = subprocess.run([str(BUILD / "bench" / "bench_stepper"), "--benchmark_format=json",
                        f"--benchmark_repetitions={REPEATS}",
                        "--benchmark_report_aggregates_only=true"],
                       check=True, capture_output=True, text=True)
    out = {}
    for b in json.loads(p.stdout)["benchmarks"]:
        if b.get("aggregate_name") != "median":
            continue
        name, arg = b["run_name"].split("/")
        out[(name, SOLVERS[int(arg)])] = b["cpu_time"] * 1e-6  # us -> s
    return out


def python_times(solver):
    cfg = tcpfinger.load(ROOT / "bench" / "stepper_case.toml")
    cfg.solver = solver
    sim = tcpfinger.Simulator(cfg)
    rounds = []
    for _ in range(REPEATS):
        sim.reset()
        start = time.process_time()
        for _ in range(STEPS):
            sim.step(0.8, DT)
        rounds.append((time.process_time() - start) / STEPS)
    return min(rounds), statistics.median(rounds)


def main():
    cpp = cpp_times()
    print(f"{'solver':<11} {'Simulator.step':>16} {'C++ SteppedRun':>15} {'ratio':>6} "
          f"{'C++ 1 s run / 100':>18} {'ratio':>6}")
    for s in SOLVERS:
        best, median = python_times(s)
        step = cpp[("BM_SteppedRun100", s)] / STEPS
        whole = cpp[("BM_Simulate1s", s)] / STEPS
        print(f"{s:<11} {best * 1e6:8.1f} us ({median * 1e6:5.1f}) {step * 1e6:12.1f} us "
              f"{median / step:6.2f} {whole * 1e6:15.1f} us {median / whole:6.1f}")
    print("(CPU time per 10 ms step; Simulator.step: best of the rounds and, in brackets, their "
          "median; C++: medians; ratios of the medians)")


if __name__ == "__main__":
    main()
