"""Wall time of a 1000 x 1000 stability map: `dec.region` from Python against the CLI.

    python crates/dec-py/benches/region_1000.py [path/to/dec] [repeats]

The CLI figure is the whole process (`dec region ... > /dev/null`: scan and JSON);
the Python figure is the call `dec.region(...)` returning NumPy arrays, in a warm
interpreter. Medians over `repeats` runs (default 5). Figures are in
docs/performance.md and docs/python.md.
"""

import os
import pathlib
import statistics
import subprocess
import sys
import time

import dec

REPO = pathlib.Path(__file__).resolve().parents[3]
cli = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else REPO / "target" / "release" / "dec"
repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 5
KP, KD = (-3000.0, 0.0, 1000), (-1200.0, 100.0, 1000)


def spec(axis):
    return f"{axis[0]}:{axis[1]}:{axis[2]}"


def time_cli():
    with open(os.devnull, "wb") as sink:
        start = time.perf_counter()
        subprocess.run([str(cli), "region", "--kp", spec(KP), "--kd", spec(KD)],
                       stdout=sink, check=True)
        return time.perf_counter() - start


def time_python():
    start = time.perf_counter()
    result = dec.region(kp=KP, kd=KD)
    elapsed = time.perf_counter() - start
    assert result["verdict"].shape == (1000, 1000)
    return elapsed


time_python()  # warm-up: page in the module and numpy
cli_times = [time_cli() for _ in range(repeats)]
py_times = [time_python() for _ in range(repeats)]
c, p = statistics.median(cli_times), statistics.median(py_times)
print(f"CLI    dec region 1000x1000 > /dev/null : median {c * 1e3:8.1f} ms  {[round(t * 1e3) for t in cli_times]}")
print(f"Python dec.region(1000x1000)           : median {p * 1e3:8.1f} ms  {[round(t * 1e3) for t in py_times]}")
print(f"Python / CLI = {p / c:.2f}")
