"""Peterka's independent-channel model from Python: ``dec.fit(..., model="ic")`` against
an independent NumPy evaluation of H(s), and ``dec.compare`` against the CLI."""

import json

import numpy as np
import pytest

import dec

TRUTH = {
    "model": "independent_channel",
    "body": {"mass": 77.68, "com_height": 1.0105, "inertia": 91.39, "gravity": 9.81},
    "weights": {"proprioceptive": 0.62},
    "controller": {"kp": 1050.0, "kd": 310.0, "ki": 60.0, "delay": 0.18},
    "passive": {"stiffness": 120.0, "damping": 25.0},
}


def peterka_h(p, omega):
    """θ/θ_FS of the block diagram: body 1/(J s² − m g h), passive (K + B s)(θ_FS − θ),
    active NC(s) e^{−sτ} (W_p θ_FS − θ), NC = K_P + K_D s + K_I/s."""
    s = 1j * np.asarray(omega)
    b, c, q = p["body"], p["controller"], p["passive"]
    body = 1.0 / (b["inertia"] * s**2 - b["mass"] * b["gravity"] * b["com_height"])
    active = (c["kp"] + c["kd"] * s + c["ki"] / s) * np.exp(-s * c["delay"])
    passive = q["stiffness"] + q["damping"] * s
    wp = p["weights"]["proprioceptive"]
    return body * (passive + wp * active) / (1.0 + body * (passive + active))


def one_harmonic_frf(params, degrees=(1.0, 2.0, 4.0)):
    """A `dec frf` file of `params` with one bin per stimulus harmonic (first = last), so
    a bin's value is H(iω) itself; frequencies and speeds from `dec.frf`."""
    template = dec.frf(sequence="prts80", state_duration=0.25,
                       peak_to_peak=[np.radians(d) for d in degrees])
    amplitudes = []
    for a in template["amplitudes"]:
        hz = a["harmonics"]["frequency_hz"]
        h = peterka_h(params, 2 * np.pi * hz)
        amplitudes.append({
            "peak_to_peak": a["peak_to_peak"], "speed": a["speed"],
            "bins": [{"frequency_hz": f, "re": v.real, "im": v.imag, "first": j, "last": j}
                     for j, (f, v) in enumerate(zip(hz.tolist(), h.tolist()), start=1)],
        })
    stimulus = {k: template["stimulus"][k] for k in ("kind", "sequence", "state_duration")}
    return {"stimulus": stimulus, "amplitudes": amplitudes}


def test_the_ic_fit_recovers_the_truth_and_its_model_bins_are_numpys_h():
    frf = one_harmonic_frf(TRUTH)
    result = dec.fit(frf, model="ic", weight="none")
    assert result["model"] == "independent_channel"
    assert result["global_optimum"] == "confirmed"
    fitted = result["params"]
    for section in ("weights", "controller", "passive"):
        for key, want in TRUTH[section].items():
            assert fitted[section][key] == pytest.approx(want, rel=1e-6), (section, key)
    # The report's model bins are H at the fitted values, evaluated here by NumPy.
    for amplitude in result["amplitudes"]:
        hz = np.array([b["frequency_hz"] for b in amplitude["bins"]])
        model = np.array([b["model"]["re"] + 1j * b["model"]["im"] for b in amplitude["bins"]])
        np.testing.assert_allclose(model, peterka_h(fitted, 2 * np.pi * hz), rtol=1e-12)


def test_per_amplitude_weights_come_back_as_one_file_per_amplitude():
    frf = one_harmonic_frf(TRUTH, degrees=(1.0, 4.0))
    result = dec.fit(frf, model="ic", weight="none", free=["wp", "kp"], params=TRUTH,
                     per_amplitude="wp", starts=8, max_starts=64)
    assert [p["name"] for p in result["parameters"]] == ["wp[0]", "wp[1]", "kp"]
    assert isinstance(result["params"], list) and len(result["params"]) == 2
    for p in result["params"]:
        assert p["weights"]["proprioceptive"] == pytest.approx(0.62, rel=1e-6)


def test_bad_ic_input_raises_value_error_naming_the_argument():
    frf = one_harmonic_frf(TRUTH, degrees=(1.0,))
    with pytest.raises(ValueError, match="^model \"x\""):
        dec.fit(frf, model="x", weight="none")
    with pytest.raises(ValueError, match="^free: unknown free parameter 'dead_band'"):
        dec.fit(frf, model="ic", free="dead_band", weight="none")
    with pytest.raises(ValueError, match="^per_amplitude: only with model=\"ic\""):
        dec.fit(frf, per_amplitude="wp", weight="none")
    bad = json.loads(json.dumps(TRUTH))
    bad["weights"]["proprioceptive"] = 1.5
    with pytest.raises(ValueError, match="^params: weights.proprioceptive: must be at most 1"):
        dec.fit(frf, model="ic", params=bad, weight="none")
    with pytest.raises(ValueError, match="^params_ic: weights.proprioceptive"):
        dec.compare(frf, models="ic", params_ic=bad, weight="none")
    with pytest.raises(ValueError, match="^models: unknown model 'x'"):
        dec.compare(frf, models=["dec", "x"], weight="none")


def test_compare_is_the_clis_and_prefers_the_ic_on_ic_data(tmp_path, cli):
    frf = one_harmonic_frf(TRUTH)
    path = tmp_path / "ic.json"
    path.write_text(json.dumps(frf))
    ours = dec.compare(str(path), models="dec,ic", weight="none", max_starts=256)
    theirs = cli("fit", "--frf", path, "--compare", "dec,ic", "--weight", "none",
                 "--max-starts", "256")
    assert ours == theirs
    assert ours["best"] == "ic"
    assert [m["model"] for m in ours["models"]] == ["dec", "ic"]
    assert ours["models"][1]["parameters"] == 7
    # Exact IC bins: the DEC cannot match them, and says so; the IC does (its cost is
    # rounding), so with 256 starts its only possible reason is the start budget.
    dec_score, ic_score = ours["models"]
    assert dec_score["global_optimum"] == "not_confirmed"
    assert any("does not describe the data" in r for r in dec_score["not_confirmed_reasons"])
    assert any(w.startswith("the ranking includes dec, whose global optimum is not confirmed")
               for w in ours["warnings"])
    assert ic_score["cost"] < 1e-20
    assert all(r.endswith("a lower optimum may exist") for r in ic_score["not_confirmed_reasons"])
    # With the default budget the IC's optimum is confirmed, without reasons.
    alone = dec.compare(str(path), models="ic", weight="none")
    assert alone["models"][0]["global_optimum"] == "confirmed"
    assert alone["models"][0]["not_confirmed_reasons"] == []
    assert alone["warnings"] == []


def test_compare_per_model_settings_are_the_clis(tmp_path, cli):
    frf = one_harmonic_frf(TRUTH)
    path = tmp_path / "ic.json"
    path.write_text(json.dumps(frf))
    ours = dec.compare(str(path), models="dec,ic", weight="none", max_starts=256,
                       free_dec=["kp", "kd"], free_ic="wp,kp,kd,delay",
                       bounds_ic={"wp": (0.0, 0.9)})
    theirs = cli("fit", "--frf", path, "--compare", "dec,ic", "--weight", "none",
                 "--max-starts", "256", "--free-dec", "kp,kd", "--free-ic", "wp,kp,kd,delay",
                 "--bounds-ic", "wp=0:0.9")
    assert ours == theirs
    assert [m["parameters"] for m in ours["models"]] == [2, 4]
    with pytest.raises(ValueError, match="^reweight: 'kd' is not free"):
        dec.compare(str(path), models="ic", free_ic="wp,kp", reweight="kd", weight="none")
    with pytest.raises(ValueError, match="^free_dec: "):
        dec.compare(str(path), models="dec", free_dec="nope", weight="none")
