"""dec.likeness and dec.build_reference against a direct NumPy computation: the score
D = sqrt(d' W inv(Sigma) W d) on random FRFs and references, its invariances, the
Ledoit-Wolf reference written from the formulas of Ledoit & Wolf (2004), and the CLI's
JSON for the same input."""

import json

import numpy as np
import pytest

import dec

FREQUENCIES = [0.05, 0.15, 0.3, 0.4, 0.55, 0.7, 0.9, 1.1, 1.35, 1.75, 2.2]


def _frf(values):
    """An FRF document (the measured layout) from complex values at FREQUENCIES."""
    return {
        "stimulus": {"kind": "prts", "sequence": "prts80", "state_duration": 0.25},
        "bins": [
            {"frequency_hz": f, "re": float(h.real), "im": float(h.imag)}
            for f, h in zip(FREQUENCIES, values)
        ],
    }


def _random_reference(rng, n=11):
    p = 2 * n
    a = rng.normal(size=(p, p))
    sigma = a @ a.T + p * np.eye(p)
    return {
        "frequencies_hz": FREQUENCIES[:n],
        "mean": {"re": rng.normal(size=n).tolist(), "im": rng.normal(size=n).tolist()},
        "inverse_covariance": np.linalg.inv(sigma).tolist(),
        "weights": rng.uniform(0.1, 1.0, size=n).tolist(),
        "source": "random",
    }


def _numpy_score(reference, values):
    z = np.concatenate([np.real(values), np.imag(values)])
    m = np.concatenate([reference["mean"]["re"], reference["mean"]["im"]])
    w = np.array(reference["weights"])
    big_w = np.diag(np.concatenate([w, w]))
    d = z - m
    return float(np.sqrt(d @ big_w @ np.array(reference["inverse_covariance"]) @ big_w @ d))


@pytest.mark.parametrize("seed", range(8))
def test_score_matches_numpy_on_random_frfs_and_references(seed):
    rng = np.random.default_rng(seed)
    reference = _random_reference(rng)
    values = rng.normal(size=11) + 1j * rng.normal(size=11)
    result = dec.likeness(_frf(values), reference=reference)
    expected = _numpy_score(reference, values)
    assert result["score"] == pytest.approx(expected, rel=1e-12)
    shares = sum(b["contribution"] for b in result["bins"])
    assert shares == pytest.approx(result["score"] ** 2, rel=1e-12)
    assert result["source"] == "random"


def test_invariances():
    rng = np.random.default_rng(11)
    reference = _random_reference(rng)
    mean = np.array(reference["mean"]["re"]) + 1j * np.array(reference["mean"]["im"])
    assert dec.likeness(_frf(mean), reference=reference)["score"] == pytest.approx(0, abs=1e-12)
    d = rng.normal(size=11) + 1j * rng.normal(size=11)
    one = dec.likeness(_frf(mean + d), reference=reference)["score"]
    three = dec.likeness(_frf(mean + 3 * d), reference=reference)["score"]
    assert three == pytest.approx(3 * one, rel=1e-12)
    euclid = {
        "frequencies_hz": FREQUENCIES,
        "mean": {"re": [0.0] * 11, "im": [0.0] * 11},
        "inverse_covariance": np.eye(22).tolist(),
    }
    values = rng.normal(size=11) + 1j * rng.normal(size=11)
    result = dec.likeness(_frf(values), reference=euclid)
    assert result["score"] == pytest.approx(np.linalg.norm(values), rel=1e-13)


def _ledoit_wolf(data):
    """Ledoit & Wolf (2004): Sigma = a mu I + (1 - a) S with their 1/N normalisation."""
    n, p = data.shape
    x = data - data.mean(axis=0)
    s = x.T @ x / n
    mu = np.trace(s) / p
    delta2 = np.sum((s - mu * np.eye(p)) ** 2) / p
    beta_bar2 = sum(np.sum((np.outer(r, r) - s) ** 2) for r in x) / (n * n * p)
    a = min(beta_bar2, delta2) / delta2
    return a, a * mu * np.eye(p) + (1 - a) * s


@pytest.mark.parametrize("subjects", [3, 8, 40])
def test_built_reference_matches_numpy_ledoit_wolf(subjects):
    rng = np.random.default_rng(subjects)
    group = [rng.normal(size=11) + 1j * rng.normal(size=11) for _ in range(subjects)]
    reference = dec.build_reference([_frf(v) for v in group], source="group")
    data = np.array([np.concatenate([v.real, v.imag]) for v in group])
    a, sigma = _ledoit_wolf(data)
    assert reference["group_size"] == subjects
    assert reference["shrinkage"] == pytest.approx(a, rel=1e-10)
    np.testing.assert_allclose(reference["mean"]["re"], data[:, :11].mean(axis=0), rtol=0, atol=1e-14)
    np.testing.assert_allclose(
        np.array(reference["inverse_covariance"]), np.linalg.inv(sigma), rtol=1e-9, atol=1e-12
    )
    # The built reference scores like the NumPy one.
    probe = rng.normal(size=11) + 1j * rng.normal(size=11)
    expected = dict(reference, inverse_covariance=np.linalg.inv(sigma).tolist())
    assert dec.likeness(_frf(probe), reference=reference)["score"] == pytest.approx(
        _numpy_score(expected, probe), rel=1e-9
    )


def test_the_module_and_the_cli_give_the_same_report(cli, tmp_path):
    rng = np.random.default_rng(5)
    reference = _random_reference(rng)
    ref_path = tmp_path / "reference.json"
    ref_path.write_text(json.dumps(reference))
    values = rng.normal(size=11) + 1j * rng.normal(size=11)
    frf_path = tmp_path / "frf.json"
    frf_path.write_text(json.dumps(_frf(values)))
    expected = cli("likeness", "--frf", frf_path, "--reference", ref_path)
    assert dec.likeness(str(frf_path), reference=str(ref_path)) == expected
    model = cli("likeness", "--reference", ref_path, "--delay", "0.05")
    assert dec.likeness(reference=reference, delay=0.05)["score"] == model["score"]


def test_bad_input_raises_value_error_naming_the_field():
    rng = np.random.default_rng(3)
    reference = _random_reference(rng)
    values = rng.normal(size=11) + 1j * rng.normal(size=11)
    bad = dict(reference, inverse_covariance=(-np.eye(22)).tolist())
    with pytest.raises(ValueError, match="not positive definite"):
        dec.likeness(_frf(values), reference=bad)
    with pytest.raises(ValueError, match="do not match"):
        dec.likeness(_frf(values[:10]), reference=reference)
    with pytest.raises(ValueError, match="weights"):
        dec.likeness(_frf(values), reference=dict(reference, weights=[1.0] * 10))
    with pytest.raises(ValueError, match="at least 2"):
        dec.build_reference([_frf(values)])
