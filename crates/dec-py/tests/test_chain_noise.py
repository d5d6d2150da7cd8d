"""`dec.noise` on a chain: the CLI's report number for number, a one-segment chain equal to
the single link's study with the same seed, and NumPy checks of the report's relations."""

import json

import numpy as np

import dec

CHAIN = "params/two-link.json"

NOISE = {
    "vestibular": {"sd": 0.0124, "correlation_time": 0.1},
    "motor": {"sd": 1.0, "correlation_time": 0.1},
    "seed": 4,
}
SCENARIO = {"input": {"kind": "zero"}, "dt": 0.002, "t_end": 3.0, "noise": NOISE}


def test_chain_noise_equals_cli(cli, repo, tmp_path):
    path = tmp_path / "scenario.json"
    path.write_text(json.dumps(SCENARIO))
    expected = cli(
        "noise", "--params", CHAIN, "--scenario", path, "--runs", "3",
        "--psd-segment", "1", "--dead-band", "0,0.0028",
    )
    got = dec.noise(str(repo / CHAIN), SCENARIO, runs=3, psd_segment=1.0, dead_band=[0, 0.0028])
    assert len(got["results"]) == 2
    np.testing.assert_array_equal(got["frequencies"], np.array(expected["frequencies"]))
    for g, e in zip(got["results"], expected["results"]):
        assert list(g["outputs"]) == ["legs", "trunk", "com"]
        assert list(e["outputs"]) == ["legs", "trunk", "com"]
        np.testing.assert_array_equal(g["dead_bands"], e["dead_bands"])
        for name, stats in e["outputs"].items():
            for key in ("rms_sway", "mean_square_sway", "mean_abs_sway_velocity"):
                assert g["outputs"][name][key]["mean"] == stats[key]["mean"], (name, key)
            np.testing.assert_array_equal(
                g["outputs"][name]["psd"]["mean"], np.array(stats["psd"]["mean"]), err_msg=name
            )
        # The RMS is the square root of the mean square, and its interval that of the
        # mean square's.
        for stats in g["outputs"].values():
            np.testing.assert_allclose(
                stats["rms_sway"]["mean"] ** 2, stats["mean_square_sway"]["mean"], rtol=1e-12
            )


def one_segment(repo):
    """The adult body as a single link and as a one-segment chain (J_B = I_1 + m h²)."""
    m, h, own = 77.68, 1.0105, 12.07
    single = json.loads((repo / "params" / "adult.json").read_text())
    single["body"]["inertia"] = own + m * h * h
    single["controller"]["delay"] = 0.0
    chain = {
        "gravity": single["body"]["gravity"],
        "delay": 0.0,
        "segments": [{"name": "body", "mass": m, "length": 1.8, "com": h, "inertia": own}],
        "joints": [
            {
                "name": "ankle",
                "passive": single["passive"],
                "gravity_compensation": {"fraction": 0.8},
                "sensory": single["sensory"],
                "controller": {"kp": single["controller"]["kp"], "kd": single["controller"]["kd"]},
            }
        ],
    }
    return single, chain


def test_one_segment_chain_is_the_single_link(repo):
    single, chain = one_segment(repo)
    scenario = dict(SCENARIO, x0=[0, 0, 0, 0])
    a = dec.noise(single, scenario, runs=3, psd_segment=1.0, dead_band=[0, 0.0028])
    b = dec.noise(chain, SCENARIO, runs=3, psd_segment=1.0, dead_band=[0, 0.0028])
    for s, c in zip(a["results"], b["results"]):
        for name in ("body", "com"):
            out = c["outputs"][name]
            for key in ("rms_sway", "mean_square_sway", "mean_abs_sway_velocity", "sway_path_per_second"):
                np.testing.assert_allclose(out[key]["mean"], s[key]["mean"], rtol=1e-9, err_msg=key)
            np.testing.assert_allclose(out["psd"]["mean"], s["psd"]["mean"], rtol=1e-9)
            np.testing.assert_allclose(
                out["prediction"]["mean_square_sway"], s["prediction"]["mean_square_sway"], rtol=1e-9
            )
