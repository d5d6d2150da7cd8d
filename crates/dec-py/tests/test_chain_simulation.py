"""`dec.simulate` on a chain against `dec simulate --params chain.json --format json`
(the same columns, number for number), and NumPy checks of the columns' relations."""

import json

import numpy as np
import pytest

import dec

CHAIN = "params/two-link.json"

SCENARIO = {
    "x0": {"phi": [0.005, -0.004], "phi_dot": [0.01, -0.02], "support_estimate": [0.001, 0.0]},
    "input": {"kind": "cosine", "amplitude": 0.03, "frequency": 3.0},
    "t_end": 0.5,
    "dt": 0.002,
}


def test_chain_simulation_equals_cli(cli, repo, tmp_path):
    path = tmp_path / "scenario.json"
    path.write_text(json.dumps(SCENARIO))
    for delay in (None, 0.1):
        extra = [] if delay is None else ["--delay", str(delay)]
        expected = cli(
            "simulate", "--params", CHAIN, "--scenario", path, "--format", "json", *extra
        )
        got = dec.simulate(str(repo / CHAIN), SCENARIO, delay=delay)
        assert list(got) == list(expected)
        for name, column in expected.items():
            np.testing.assert_array_equal(got[name], np.array(column), err_msg=name)
    got = dec.simulate(json.loads((repo / CHAIN).read_text()), str(path))
    assert len(got["t"]) == 251
    np.testing.assert_allclose(got["t"], np.arange(251) * 0.002, rtol=0, atol=1e-12)
    # Joint angles are differences of in-space angles; α_FS integrates u = 0.03 cos 3t.
    np.testing.assert_allclose(got["joint_angle_hip"], got["phi_trunk"] - got["phi_legs"], atol=1e-15)
    np.testing.assert_allclose(got["joint_angle_ankle"], got["phi_legs"] - got["alpha_fs"], atol=1e-15)
    np.testing.assert_allclose(got["alpha_fs"], 0.01 * np.sin(3 * got["t"]), rtol=0, atol=1e-14)


def test_chain_simulation_refusals(repo):
    path = str(repo / CHAIN)
    with pytest.raises(ValueError, match="condition: not available for a chain"):
        dec.simulate(path, condition=1)
    with pytest.raises(ValueError, match="x0.phi"):
        dec.simulate(path, {"x0": {"phi": [0.1]}, "input": {"kind": "zero"}, "t_end": 0.1})
    with pytest.raises(ValueError, match="motor_noise: not available"):
        dec.simulate(path, SCENARIO, motor_noise=1.0)
    with pytest.raises(ValueError, match="delay"):
        dec.simulate(path, SCENARIO, delay=-1.0)
