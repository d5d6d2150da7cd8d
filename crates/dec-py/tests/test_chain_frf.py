"""``dec.frf`` and ``dec.fit`` of a chain: the CLI's JSON for the same input, number for
number, and one FRF value against the chain's component equations solved by NumPy in the
Laplace domain (docs/multilink.md §1–2; not the library's state-space resolvent)."""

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


def linear_chain():
    """The two-link preset with every dead band 0 (the chain is then exactly linear)."""
    chain = json.loads(TWO_LINK.read_text())
    for joint in chain["joints"]:
        joint["sensory"]["dead_band"] = 0.0
    return chain


def as_records(frf):
    """The CLI's point lists from the module's columns."""
    out = json.loads(json.dumps(frf, default=lambda v: v.tolist()))
    for amplitude in out["amplitudes"]:
        for output in amplitude["outputs"].values():
            for key in ("harmonics", "bins"):
                columns = output[key]
                n = len(columns["frequency_hz"])
                output[key] = [{k: v[i] for k, v in columns.items()} for i in range(n)]
    return out


def component_frf(chain, omega):
    """φ_i / α_FS at s = iω from the component equations with every dead band 0:
    σ̂_k = s φ_{k−1}/(s + c_L,k), ψ_k = Σ_{i≥k} b_i φ_i / B_k, ψ̂_k = σ̂_k + ψ_k − φ_{k−1},
    T_k = e^{−sτ}(−K_G,k ψ_k + (K_p,k + s K_d,k) ψ̂_k) + (K^p_p,k + s K^p_d,k)(φ_k − φ_{k−1}),
    (s² M − G) φ = Q, Q_k = T_k − T_{k+1}, with φ_0 = 1 (the tilt)."""
    s = 1j * omega
    g = chain["gravity"]
    segs, joints = chain["segments"], chain["joints"]
    n = len(segs)
    m = [x["mass"] for x in segs]
    length = [x["length"] for x in segs]
    com = [x["com"] for x in segs]
    b = [m[i] * com[i] + length[i] * sum(m[i + 1:]) for i in range(n)]
    a = np.zeros((n, n))
    for k in range(n):
        for i in range(k):
            a[k, i] = length[i]
        a[k, k] = com[k]
    mass = np.diag([x["inertia"] for x in segs]) + sum(m[k] * np.outer(a[k], a[k]) for k in range(n))
    gravity = g * np.diag(b)
    # Each joint torque as a row over (φ_0, φ_1, ..., φ_N).
    torque = np.zeros((n, n + 1), dtype=complex)
    for k in range(n):
        j = joints[k]
        big_b = sum(b[k:])
        psi = np.zeros(n + 1, dtype=complex)
        psi[k + 1:] = np.array(b[k:]) / big_b
        support = np.zeros(n + 1, dtype=complex)
        support[k] = 1.0
        estimate = s / (s + j["sensory"]["leak_rate"]) * support
        psi_hat = estimate + psi - support
        kg = j["gravity_compensation"]["fraction"] * g * big_b
        c = j["controller"]
        delay = j.get("delay", chain["delay"])
        active = -kg * psi + (c["kp"] + s * c["kd"]) * psi_hat
        p = j["passive"]
        theta = np.zeros(n + 1, dtype=complex)
        theta[k + 1] += 1.0
        theta[k] -= 1.0
        torque[k] = np.exp(-s * delay) * active + (p["stiffness"] + s * p["damping"]) * theta
    q = torque.copy()
    q[:-1] -= torque[1:]
    lhs = s * s * mass - gravity - q[:, 1:]
    return np.linalg.solve(lhs, q[:, 0])


def test_chain_frf_matches_the_cli_and_the_component_equations(tmp_path):
    chain = linear_chain()
    ours = dec.frf(chain, sequence="prts80", state_duration=0.25, peak_to_peak=[0.01, 0.04])
    path = tmp_path / "chain.json"
    path.write_text(json.dumps(chain))
    theirs = cli("frf", "--params", str(path), "--stimulus", "prts:prts80:0.25",
                 "--peak-to-peak", "0.01,0.04")
    records = as_records(ours)
    assert records.keys() == theirs.keys()
    assert records == theirs
    amplitude = ours["amplitudes"][0]
    assert sorted(amplitude["outputs"]) == ["com", "legs", "trunk"]
    legs = amplitude["outputs"]["legs"]["harmonics"]
    assert isinstance(legs["gain"], np.ndarray)
    # One harmonic against NumPy's solve of the component equations.
    f = legs["frequency_hz"][3]
    expected = component_frf(chain, 2 * np.pi * f)
    for name, i in (("legs", 0), ("trunk", 1)):
        h = amplitude["outputs"][name]["harmonics"]
        got = h["re"][3] + 1j * h["im"][3]
        assert abs(got - expected[i]) < 1e-9 * abs(expected[i]), (name, got, expected[i])


def test_chain_frf_of_the_nonlinear_preset_and_refusals():
    # The preset's hip band is 0.0028 rad/s: the period map, as the CLI computes it.
    report = dec.frf(str(TWO_LINK), sequence="prts80", state_duration=0.05, peak_to_peak=0.0175)
    assert report["method"] == "period_map"
    assert as_records(report) == cli("frf", "--params", str(TWO_LINK), "--stimulus",
                                     "prts:prts80:0.05", "--peak-to-peak", "0.0175")
    assert report["amplitudes"][0]["orbit"]["events_per_cycle"] > 0
    with pytest.raises(ValueError, match="limit cycle"):
        dec.frf(str(TWO_LINK), sequence="prts80", peak_to_peak=0.01, delay=0.16)
    with pytest.raises(ValueError, match="as_frame"):
        dec.frf(str(TWO_LINK), sequence="prts80", peak_to_peak=0.01, as_frame=True)


def test_chain_fit_matches_the_cli_and_recovers_the_gains(tmp_path):
    chain = linear_chain()
    frf_path = tmp_path / "frf.json"
    chain_path = tmp_path / "chain.json"
    chain_path.write_text(json.dumps(chain))
    frf = dec.frf(chain, sequence="prts80", state_duration=0.25, peak_to_peak=[0.0175, 0.07])
    frf_path.write_text(json.dumps(cli("frf", "--params", str(chain_path), "--stimulus",
                                       "prts:prts80:0.25", "--peak-to-peak", "0.0175,0.07")))
    start = json.loads(json.dumps(chain))
    start["joints"][1]["controller"]["kp"] *= 1.25
    start["joints"][1]["controller"]["kd"] *= 0.8
    start_path = tmp_path / "start.json"
    start_path.write_text(json.dumps(start))
    settings = dict(free="kp[hip],kd[hip]", weight="none", starts=8, max_starts=8,
                    confirmations=1)
    ours = dec.fit(frf, start, **settings)
    theirs = cli("fit", "--params", str(start_path), "--frf", str(frf_path), "--free",
                 "kp[hip],kd[hip]", "--weight", "none", "--starts", "8", "--max-starts", "8",
                 "--confirmations", "1")
    fitted = ours.pop("params")
    assert ours == theirs
    truth = chain["joints"][1]["controller"]
    got = fitted["joints"][1]["controller"]
    assert abs(got["kp"] - truth["kp"]) < 1e-6 * abs(truth["kp"])
    assert abs(got["kd"] - truth["kd"]) < 1e-6 * abs(truth["kd"])
    with pytest.raises(ValueError, match="free"):
        dec.fit(frf, start, free="kp[knee]")
    with pytest.raises(ValueError, match="model"):
        dec.fit(frf, start, model="ic")
