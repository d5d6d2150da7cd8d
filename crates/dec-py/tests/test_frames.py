"""Points as NumPy arrays and tables as pandas DataFrames: dec.frf, dec.bode and
dec.group return their points as dicts of NumPy arrays (checked against the CLI's JSON
read by the standard library and stacked by NumPy), and with as_frame=True the DataFrame
that pandas.read_csv reads from the CLI's CSV (`dec frf --format csv`, `dec bode --format
csv`, `dec group --format long`), exactly. Without pandas, as_frame=True raises an
ImportError that says what to do, and the default still works."""

import io
import json
import subprocess
import sys

import numpy as np
import pytest

import dec
from conftest import _find_cli, to_json



@pytest.fixture
def pd():
    """pandas, for the tests of the frames (the arrays and the ImportError need none)."""
    return pytest.importorskip("pandas")


def cli_text(*args):
    done = subprocess.run([str(_find_cli()), *map(str, args)], capture_output=True,
                          text=True)
    assert done.returncode == 0, done.stderr
    return done.stdout


def read_csv(pd, text):
    """The CSV as pandas reads it, every float exactly: the CLI writes Rust's shortest
    round-trip digits, which pandas before 3.0 reads exactly only with round_trip (3.0
    reads them exactly by default and deprecates the option)."""
    exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
    return pd.read_csv(io.StringIO(text), **exact)


@pytest.fixture
def recording(tmp_path):
    """Three PRTS80 cycles of tilt at 20 Hz and a low-passed, noisy copy as sway."""
    signal = dec.stimulus("prts", sequence="prts80", peak_to_peak=0.03, cycles=3, rate=20.0)
    t, tilt = signal["t"], signal["tilt"]
    rng = np.random.default_rng(11)
    sway = np.empty_like(tilt)
    state = 0.0
    for i, a in enumerate(tilt):
        state += 0.3 * (0.8 * a - state)
        sway[i] = state
    sway += 3e-3 * rng.standard_normal(len(tilt))
    path = tmp_path / "recording.csv"
    rows = ["t,tilt,sway"] + [f"{a!r},{b!r},{c!r}" for a, b, c in
                              zip(t.tolist(), tilt.tolist(), sway.tolist())]
    path.write_text("\n".join(rows) + "\n")
    return path


def stacked(points, key):
    """NumPy's stack of one field of the CLI's list of point dicts (null as NaN)."""
    values = [p[key] for p in points]
    if isinstance(values[0], list):
        return np.array([[np.nan if v is None else v for v in row] for row in values], float)
    return np.array([np.nan if v is None else v for v in values], float)


def test_model_frf_points_are_numpy_columns_of_the_cli_json(cli):
    expected = cli("frf", "--stimulus", "prts:prts80:0.25", "--peak-to-peak", "0.01,0.05")
    result = dec.frf(sequence="prts80", peak_to_peak=[0.01, 0.05])
    for got, want in zip(result["amplitudes"], expected["amplitudes"]):
        for kind in ("harmonics", "bins"):
            columns = got[kind]
            assert list(columns) == list(want[kind][0])
            for key, array in columns.items():
                assert isinstance(array, np.ndarray) and len(array) == len(want[kind])
                np.testing.assert_array_equal(array, stacked(want[kind], key), err_msg=key)
        assert got["bins"]["first"].dtype == np.int64
    # Such a dict is still a document: the fit reads it as it reads the CLI's file.
    fitted = dec.fit(result, free="kp", weight="none", starts=2, max_starts=4,
                     confirmations=1)
    assert fitted["parameters"][0]["value"] == pytest.approx(
        dec.Params.human().to_dict()["controller"]["kp"], rel=1e-6)


def test_measured_frf_columns_and_frame_equal_the_cli(recording, cli, pd):
    stimulus = ("--stimulus", "prts:prts80:0.25")
    expected = cli("frf", "--measured", recording, *stimulus)
    result = dec.frf(measured=str(recording), sequence="prts80")
    bins = result["bins"]
    assert bins["gain_ci95"].shape == (len(expected["bins"]), 2)
    for key in ("frequency_hz", "gain", "phase_deg", "coherence", "gain_ci95",
                "phase_ci95_deg"):
        np.testing.assert_array_equal(bins[key], stacked(expected["bins"], key), err_msg=key)
    assert bins["dof"].dtype == np.int64
    # The frame is the CLI's CSV as pandas reads it, column for column and bit for bit.
    frame = dec.frf(measured=str(recording), sequence="prts80", as_frame=True)
    want = read_csv(pd, cli_text("frf", "--measured", recording, *stimulus, "--format", "csv"))
    pd.testing.assert_frame_equal(frame, want, check_exact=True)
    # Its bins are the JSON's bins.
    np.testing.assert_array_equal(frame[frame["kind"] == "bin"]["gain"].to_numpy(),
                                  bins["gain"])
    # The dict, NaN bounds and all, is read back as the CLI's file is: the group of two
    # copies of it equals the group of two copies of the file.
    with_file = json.dumps(expected)
    path = recording.parent / "measured.json"
    path.write_text(with_file)
    from_dicts = to_json(dec.group([result, result], draws=20))["conditions"]
    from_files = to_json(dec.group([str(path), str(path)], draws=20))["conditions"]
    assert [c["bins"] for c in from_dicts] == [c["bins"] for c in from_files]
    assert from_dicts[0]["subjects"] == ["frfs[0]", "frfs[1]"]


def test_group_frame_at_several_conditions_is_the_long_table_of_the_cli(tmp_path, pd):
    docs = [dec.frf(sequence="prts80", peak_to_peak=[0.01, 0.03], delay=d)
            for d in (0.0, 0.05, 0.1)]
    paths = []
    for i, doc in enumerate(docs):
        path = tmp_path / f"m{i}.json"
        path.write_text(json.dumps(to_json(doc)))
        paths.append(str(path))
    frame = dec.group(paths, draws=200, as_frame=True)
    want = read_csv(pd, cli_text("group", "--frf", *paths, "--draws", "200", "--format",
                                 "long"))
    pd.testing.assert_frame_equal(frame, want, check_exact=True)
    # One condition per amplitude: the group's 2 × bins × 12 rows.
    amplitudes = sorted(set(frame["peak_to_peak_deg"]))
    np.testing.assert_allclose(amplitudes, np.degrees([0.01, 0.03]), rtol=1e-15)
    bins = len(docs[0]["amplitudes"][0]["bins"]["frequency_hz"])
    assert (frame["subject"] == "group").sum() == 2 * bins * 12


def test_model_frf_frame_equals_the_cli_csv(pd):
    frame = dec.frf(sequence="prts80", peak_to_peak=[0.01, 0.05], as_frame=True)
    want = read_csv(pd, cli_text("frf", "--stimulus", "prts:prts80:0.25", "--peak-to-peak",
                             "0.01,0.05", "--format", "csv"))
    pd.testing.assert_frame_equal(frame, want, check_exact=True)
    assert list(frame.columns) == ["peak_to_peak", "kind", "frequency_hz", "re", "im",
                                   "gain", "phase_deg"]


def test_bode_points_and_frame_equal_the_cli(cli, pd):
    expected = cli("bode", "--frequencies-hz", "0.05,0.5,2", "--delay", "0.1")
    result = dec.bode(frequencies_hz=[0.05, 0.5, 2.0], delay=0.1)
    for side in ("compensation_on", "compensation_off"):
        for key, array in result[side].items():
            np.testing.assert_array_equal(array, stacked(expected[side], key), err_msg=key)
    frame = dec.bode(frequencies_hz=[0.05, 0.5, 2.0], delay=0.1, as_frame=True)
    want = read_csv(pd, cli_text("bode", "--frequencies-hz", "0.05,0.5,2", "--delay", "0.1",
                             "--format", "csv"))
    pd.testing.assert_frame_equal(frame, want, check_exact=True)
    # Independent of the CSV: the gain is |re + i im| of the points.
    np.testing.assert_allclose(frame["gain_on"], np.hypot(frame["re_on"], frame["im_on"]),
                               rtol=1e-14)
    frame = dec.bode(as_frame=True)
    pd.testing.assert_frame_equal(frame, read_csv(pd, cli_text("bode", "--format", "csv")),
                                  check_exact=True)


def test_group_frame_is_the_long_table_of_the_cli(tmp_path, pd):
    rng = np.random.default_rng(4)
    frequencies = [0.1, 0.3, 0.9]
    paths = []
    for i in range(4):
        values = np.exp(-1j * np.array(frequencies)) * (1 + 0.2 * rng.normal())
        path = tmp_path / f"s{i},x.json" if i == 0 else tmp_path / f"s{i}.json"
        path.write_text(json.dumps({"bins": [
            {"frequency_hz": f, "re": float(h.real), "im": float(h.imag)}
            for f, h in zip(frequencies, values)]}))
        paths.append(str(path))
    frame = dec.group(paths, draws=300, seed=2, as_frame=True)
    want = read_csv(pd, cli_text("group", "--frf", *paths, "--draws", "300", "--seed", "2",
                             "--format", "long"))
    pd.testing.assert_frame_equal(frame, want, check_exact=True)
    assert list(frame.columns) == ["subject", "peak_to_peak_deg", "frequency_hz", "quantity",
                                   "value"]
    # Tidy: pivoting the group's rows gives the JSON's bins.
    bins = dec.group(paths, draws=300, seed=2)["conditions"][0]["bins"]
    group = frame[frame["subject"] == "group"].pivot(index="frequency_hz",
                                                     columns="quantity", values="value")
    np.testing.assert_array_equal(group["gain"].to_numpy(), bins["gain"])
    np.testing.assert_array_equal(group["gain_low"].to_numpy(), bins["gain_interval"][:, 0])
    # A subject's rows: |re + i im| is its gain.
    first = frame[frame["subject"] == paths[0]].pivot(index="frequency_hz",
                                                      columns="quantity", values="value")
    np.testing.assert_allclose(first["gain"], np.hypot(first["re"], first["im"]), rtol=1e-15)
    # Dicts are named by their position.
    docs = [json.loads(open(p).read()) for p in paths]
    named = dec.group(docs, draws=300, seed=2, as_frame=True)
    assert sorted(set(named["subject"])) == ["frfs[0]", "frfs[1]", "frfs[2]", "frfs[3]",
                                             "group"]


def test_as_frame_without_pandas_is_an_import_error_and_arrays_still_work(monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)
    calls = [
        ("dec.frf", lambda **k: dec.frf(sequence="prts80", peak_to_peak=[0.01], **k)),
        ("dec.bode", lambda **k: dec.bode(frequencies_hz=[0.1, 1.0], **k)),
        ("dec.group", lambda **k: dec.group(
            [{"bins": [{"frequency_hz": 0.1, "re": 1.0, "im": 0.0}]}] * 2, draws=10, **k)),
    ]
    for name, call in calls:
        with pytest.raises(ImportError, match=r"as_frame=True: .*pip install pandas"):
            call(as_frame=True)
        result = call()
        assert isinstance(result, dict), name
    assert isinstance(dec.frf(sequence="prts80", peak_to_peak=[0.01])["amplitudes"][0]
                      ["bins"]["gain"], np.ndarray)


def test_noise_spectra_are_numpy_arrays(cli, tmp_path):
    scenario = {"x0": [0, 0, 0, 0], "input": {"kind": "zero"}, "dt": 0.005, "t_end": 3.0,
                "noise": {"vestibular": {"sd": 0.0124, "correlation_time": 0.1}, "seed": 3}}
    path = tmp_path / "noise.json"
    path.write_text(json.dumps(scenario))
    expected = cli("noise", "--scenario", path, "--runs", "2", "--psd-segment", "1",
                   "--seed", "9")
    result = dec.noise(scenario=scenario, runs=2, psd_segment=1.0, seed=9)
    assert isinstance(result["frequencies"], np.ndarray)
    np.testing.assert_array_equal(result["frequencies"], np.array(expected["frequencies"]))
    psd = result["results"][0]["psd"]
    for key, value in expected["results"][0]["psd"].items():
        if isinstance(value, list):
            assert isinstance(psd[key], np.ndarray), key
            np.testing.assert_array_equal(
                psd[key], np.array([np.nan if v is None else v for v in value], float))
