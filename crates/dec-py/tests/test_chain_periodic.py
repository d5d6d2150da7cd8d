"""``dec.limit_cycle`` and ``dec.sweep`` of a chain: the CLI's report key for key and
number for number, and the cycle checked against ``dec.simulate`` of the chain from the
same small lean (the simulation's own integrator), with NumPy."""

import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

import dec

ROOT = pathlib.Path(__file__).resolve().parents[3]
TWO_LINK = ROOT / "params" / "two-link.json"


def cli(*args):
    exe = os.environ.get("DEC_CLI")
    if not exe:
        pytest.skip("DEC_CLI is not set")
    out = subprocess.run([exe, *args], capture_output=True, text=True, cwd=ROOT, check=True)
    return json.loads(out.stdout)


def test_limit_cycle_matches_the_cli_and_a_simulation():
    report = dec.limit_cycle(str(TWO_LINK), delay=0.16)
    assert report == cli("limit-cycle", "--params", str(TWO_LINK), "--delay", "0.16")
    cycle = report["cycle"]
    assert cycle["stable"]
    # dec.simulate of the chain from the same 1 mrad lean: the last ten upward zero
    # crossings of the legs' rate give the period, the last cycles the sway.
    scenario = {"x0": {"phi": [1e-3, 0.0]}, "input": {"kind": "zero"}, "t_end": 100.0,
                "dt": 1e-3}
    run = dec.simulate(str(TWO_LINK), scenario, delay=0.16)
    t, rate, legs = run["t"], run["phi_dot_legs"], run["phi_legs"]
    ups = np.nonzero((rate[:-1] < 0) & (rate[1:] >= 0))[0]
    crossing = t[ups] - rate[ups] * (t[ups + 1] - t[ups]) / (rate[ups + 1] - rate[ups])
    period = (crossing[-1] - crossing[-11]) / 10
    assert abs(period - cycle["period"]) < 1e-5 * cycle["period"]
    last = legs[ups[-11]:]
    assert abs((last.max() - last.min()) / 2 - cycle["sway"][0]["amplitude"]) < 1e-4 * cycle["sway"][0]["amplitude"]


def test_limit_cycle_reasons_and_errors():
    report = dec.limit_cycle(str(TWO_LINK))
    assert report["cycle"] is None
    assert report["no_cycle"]["reason"] == "decays"
    with pytest.raises(ValueError, match="settle"):
        dec.limit_cycle(str(TWO_LINK), settle=0.0)
    with pytest.raises(ValueError, match="not a chain"):
        dec.limit_cycle(str(ROOT / "params" / "adult.json"))


def test_chain_sweep_matches_the_cli():
    ours = dec.sweep(str(TWO_LINK), frequency=6.0, amplitudes=[0.001, 0.01])
    theirs = cli("sweep", "--params", str(TWO_LINK), "--frequency", "6", "--amplitudes",
                 "0.001,0.01")
    assert ours == theirs
    assert ours["method"] == "period_map"
    with pytest.raises(ValueError, match="method"):
        dec.sweep(str(TWO_LINK), frequency=6.0, amplitudes=[0.01], method="simulate")
