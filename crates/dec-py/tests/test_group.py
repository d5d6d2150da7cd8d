"""dec.group against NumPy (the complex mean, its gain and phase, the SDs, and the
bootstrap's percentile intervals recomputed from an independent NumPy resampling of the
same group, which agree to the Monte Carlo error), the CLI's JSON for the same files, and
dec.most_human_like against dec design --most-human-like."""

import json

import numpy as np
import pytest

import dec
from conftest import to_json

FREQUENCIES = [0.05, 0.15, 0.3, 0.4, 0.55, 0.7, 0.9, 1.1, 1.35, 1.75, 2.2]


def _frf(values):
    return {
        "bins": [
            {"frequency_hz": f, "re": float(h.real), "im": float(h.imag)}
            for f, h in zip(FREQUENCIES, values)
        ]
    }


def _group(rng, n=12):
    base = np.exp(-1j * np.linspace(0.2, 2.5, len(FREQUENCIES)))
    return [base * (1 + 0.2 * rng.normal()) * np.exp(1j * 0.1 * rng.normal()) for _ in range(n)]


def test_the_group_mean_sds_and_intervals_match_numpy():
    rng = np.random.default_rng(3)
    subjects = _group(rng)
    result = dec.group([_frf(v) for v in subjects], draws=4000, seed=7)
    values = np.array(subjects)
    mean = values.mean(axis=0)
    # An independent bootstrap of the same group with NumPy's generator.
    draws = rng.integers(0, len(subjects), size=(4000, len(subjects)))
    boot = values[draws].mean(axis=1)
    # The bins come back as NumPy columns, one entry per bin.
    assert len(result["conditions"]) == 1 and result["conditions"][0]["peak_to_peak"] is None
    bins = result["conditions"][0]["bins"]
    assert all(isinstance(v, np.ndarray) for v in bins.values())
    assert bins["n"].dtype == np.int64 and (bins["n"] == len(subjects)).all()
    assert bins["gain_interval"].shape == (len(FREQUENCIES), 2)
    np.testing.assert_allclose(bins["re"], mean.real, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(bins["im"], mean.imag, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(bins["gain"], np.abs(mean), rtol=1e-14)
    np.testing.assert_allclose(bins["phase_deg"], np.degrees(np.angle(mean)), atol=1e-12)
    np.testing.assert_allclose(bins["sd_re"], values.real.std(axis=0, ddof=1), rtol=1e-12)
    np.testing.assert_allclose(bins["sd_gain"], np.abs(values).std(axis=0, ddof=1), rtol=1e-12)
    low, high = np.quantile(np.abs(boot), [0.025, 0.975], axis=0)
    width = high - low
    assert (np.abs(bins["gain_interval"][:, 0] - low) <= 0.1 * width).all()
    assert (np.abs(bins["gain_interval"][:, 1] - high) <= 0.1 * width).all()


def test_the_module_and_the_cli_give_the_same_group(cli, tmp_path):
    rng = np.random.default_rng(5)
    paths = []
    for i, values in enumerate(_group(rng, n=5)):
        path = tmp_path / f"s{i}.json"
        path.write_text(json.dumps(_frf(values)))
        paths.append(path)
    expected = cli("group", "--frf", *paths, "--draws", "500", "--seed", "9")
    got = dec.group([str(p) for p in paths], draws=500, seed=9)
    assert to_json(got)["conditions"] == expected["conditions"]
    assert got["options"] == expected["options"]


def _model(amplitudes):
    """A model FRF document with one (peak-to-peak rad, values) entry per amplitude."""
    return {"amplitudes": [
        {"peak_to_peak": a, **_frf(values)} for a, values in amplitudes
    ]}


def test_each_condition_is_the_numpy_mean_of_its_subjects_and_agrees_with_the_cli(
        cli, tmp_path):
    rng = np.random.default_rng(8)
    one, four = np.radians(1.0), np.radians(4.0)
    at_one, at_four = _group(rng, n=6), _group(rng, n=6)
    # Subject 5 lacks the 1° condition.
    docs = [_model([(one, at_one[s]), (four, 0.3 * at_four[s])]) for s in range(5)]
    docs.append(_model([(four, 0.3 * at_four[5])]))
    result = dec.group(docs, draws=1000, seed=4)
    conditions = result["conditions"]
    assert [c["n"] for c in conditions] == [5, 6]
    assert conditions[0]["missing"] == ["frfs[5]"]
    np.testing.assert_allclose(conditions[0]["peak_to_peak_deg"], 1.0, rtol=1e-15)
    for condition, values in [(conditions[0], np.array(at_one[:5])),
                              (conditions[1], 0.3 * np.array(at_four))]:
        mean = values.mean(axis=0)
        bins = condition["bins"]
        np.testing.assert_allclose(bins["re"], mean.real, rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(bins["im"], mean.imag, rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(bins["sd_gain"], np.abs(values).std(axis=0, ddof=1),
                                   rtol=1e-12)
    # The CLI pools the same files into the same blocks.
    paths = []
    for i, doc in enumerate(docs):
        path = tmp_path / f"m{i}.json"
        path.write_text(json.dumps(doc))
        paths.append(str(path))
    expected = cli("group", "--frf", *paths, "--draws", "1000", "--seed", "4")
    got = to_json(dec.group(paths, draws=1000, seed=4))
    assert got["conditions"] == expected["conditions"]
    # One condition alone is that block.
    alone = dec.group(docs, draws=1000, seed=4, peak_to_peak=four)
    assert to_json(alone)["conditions"] == [to_json(result)["conditions"][1]]
    with pytest.raises(ValueError, match="peak_to_peak: no condition"):
        dec.group(docs, peak_to_peak=np.radians(2.0))
    with pytest.raises(ValueError, match="condition_tolerance"):
        dec.group(docs, condition_tolerance=0.7)


def test_the_group_coherence_is_the_numpy_mean_with_a_bootstrap_interval():
    rng = np.random.default_rng(11)
    subjects = _group(rng, n=8)
    coherences = rng.uniform(0.3, 0.95, size=(8, len(FREQUENCIES)))
    docs = []
    for values, gamma in zip(subjects, coherences):
        doc = _frf(values)
        for b, g in zip(doc["bins"], gamma):
            b["coherence"] = float(g)
        docs.append(doc)
    bins = dec.group(docs, draws=4000, seed=3)["conditions"][0]["bins"]
    np.testing.assert_allclose(bins["coherence"], coherences.mean(axis=0), rtol=1e-14)
    np.testing.assert_allclose(bins["sd_coherence"], coherences.std(axis=0, ddof=1),
                               rtol=1e-12)
    # An independent NumPy bootstrap of the mean coherence.
    draws = rng.integers(0, 8, size=(4000, 8))
    low, high = np.quantile(coherences[draws].mean(axis=1), [0.025, 0.975], axis=0)
    width = high - low
    assert (np.abs(bins["coherence_interval"][:, 0] - low) <= 0.1 * width).all()
    assert (np.abs(bins["coherence_interval"][:, 1] - high) <= 0.1 * width).all()


def test_bad_group_arguments_are_named():
    frf = _frf(np.ones(len(FREQUENCIES)))
    with pytest.raises(ValueError, match="draws"):
        dec.group([frf], draws=0)
    with pytest.raises(ValueError, match="draws"):
        dec.group([frf], draws=-1)
    with pytest.raises(ValueError, match="confidence"):
        dec.group([frf], confidence=1.5)
    with pytest.raises(ValueError, match="frfs"):
        dec.group([])


def test_most_human_like_matches_the_cli(cli, tmp_path, repo):
    adult = repo / "params" / "adult.json"
    subjects = [
        dec.frf(str(adult), sequence="prts80", peak_to_peak=[np.radians(1)], delay=d)
        for d in (0.14, 0.15, 0.16)
    ]
    reference = dec.build_reference(subjects, peak_to_peak=np.radians(1))
    ref_path = tmp_path / "reference.json"
    ref_path.write_text(json.dumps(reference))
    expected = cli(
        "design", "--most-human-like", "--params", adult, "--reference", ref_path,
        "--starts", "4",
    )
    got = dec.most_human_like(str(ref_path), params=str(adult), starts=4)
    for key in ("score", "start_score", "delay_margin", "stationary", "verdict"):
        assert got[key] == expected[key], key
    assert [p["optimum"] for p in got["parameters"]] == [
        p["optimum"] for p in expected["parameters"]
    ]
    assert got["score"] <= got["start_score"]
    with pytest.raises(ValueError, match="min_margin"):
        dec.most_human_like(reference, min_margin=-1.0)
    with pytest.raises(ValueError, match="starts"):
        dec.most_human_like(reference, starts=-1)
