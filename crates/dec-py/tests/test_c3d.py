"""dec.frf(measured="x.c3d", ...) on C3D files written by ezc3d (an independent C++
writer): analog channels give the FRF of the same float32 numbers passed as arrays, bit
for bit; a marker sway the FRF of NumPy's arctan2 of the same float32 coordinates; the CLI
gives the same JSON; refusals are ValueErrors naming the file and the label."""

import numpy as np
import pytest

import dec
from conftest import to_json

ezc3d = pytest.importorskip("ezc3d")

CYCLE = 4.0
CYCLES = 4


def tilt_at(t):
    return 0.02 * np.sin(2 * np.pi * t / CYCLE) + 0.01 * np.sin(6 * np.pi * t / CYCLE + 0.3)


def write_c3d(path, point_rate, ratio, markers, analogs):
    """markers: {label: (3, frames) mm}; analogs: {label: (unit, samples)}."""
    c = ezc3d.c3d()
    frames = (
        next(iter(markers.values())).shape[1]
        if markers
        else len(next(iter(analogs.values()))[1]) // ratio
    )
    c["parameters"]["POINT"]["RATE"]["value"] = [point_rate]
    if markers:
        c["parameters"]["POINT"]["LABELS"]["value"] = list(markers)
        points = np.ones((4, len(markers), frames))
        for j, xyz in enumerate(markers.values()):
            points[:3, j, :] = xyz
        c["data"]["points"] = points
        c.add_parameter("POINT", "UNITS", "mm")
    else:
        c["data"]["points"] = np.ones((4, 0, frames))
    c["parameters"]["ANALOG"]["RATE"]["value"] = [point_rate * ratio]
    c["parameters"]["ANALOG"]["LABELS"]["value"] = list(analogs)
    c["parameters"]["ANALOG"]["UNITS"]["value"] = [unit for unit, _ in analogs.values()]
    c["data"]["analogs"] = np.array([s for _, s in analogs.values()])[np.newaxis, :, :]
    c.write(str(path))


def test_analog_channels_give_the_frf_of_the_same_float32_arrays(tmp_path, cli):
    rate = 100.0
    n = int(rate * CYCLE) * CYCLES
    t = np.arange(n) / rate
    tilt = tilt_at(t)
    sway = 0.5 * tilt_at(t - 2 / rate) + 2e-4 * np.sin(0.9 * t * t)
    path = tmp_path / "Trial.c3d"
    write_c3d(path, 50.0, 2, {}, {"Platform": ("rad", tilt), "Body": ("rad", sway)})
    from_c3d = to_json(dec.frf(measured=str(path), columns=("", "Platform", "Body"),
                               cycle=CYCLE, max_frequency=1.0))
    as32 = lambda v: v.astype(np.float32).astype(np.float64)
    arrays = to_json(dec.frf(measured={"t": t, "tilt": as32(tilt), "sway": as32(sway)},
                             cycle=CYCLE, max_frequency=1.0))
    assert from_c3d["harmonics"] == arrays["harmonics"]
    assert from_c3d["bins"] == arrays["bins"]
    assert from_c3d["recording"]["layout"]["c3d"]["rate"] == 100.0
    # The CLI reads the same file to the same JSON.
    expected = cli("frf", "--measured", str(path), "--columns", ",Platform,Body",
                   "--cycle", "4", "--max-frequency", "1")
    assert from_c3d == expected


def test_marker_sway_is_numpy_arctan2_of_the_float32_coordinates(tmp_path):
    point_rate = 100.0
    frames = int(point_rate * CYCLE) * CYCLES
    t = np.arange(frames) / point_rate
    theta = 0.5 * tilt_at(t - 0.02)
    ankle = np.array([[250.0], [600.0], [75.0]]) * np.ones((3, frames))
    shoulder = ankle + 1400.0 * np.array([np.sin(theta), np.zeros(frames), np.cos(theta)])
    hip = ankle + 850.0 * np.array([np.sin(theta), np.zeros(frames), np.cos(theta)])
    tilt_deg = np.degrees(tilt_at(np.arange(frames * 10) / 1000.0))
    path = tmp_path / "sway.c3d"
    write_c3d(path, point_rate, 10,
              {"LANK": ankle, "LGT": hip, "LSHO": shoulder}, {"Tilt": ("deg", tilt_deg)})
    got = to_json(dec.frf(measured=path, columns=("", "Tilt", ""), sway="markers:LANK,LSHO",
                          units="deg", cycle=CYCLE, max_frequency=1.0))
    a32 = ankle.astype(np.float32).astype(np.float64)
    s32 = shoulder.astype(np.float32).astype(np.float64)
    angle = np.degrees(np.arctan2(s32[0] - a32[0], s32[2] - a32[2]))
    tilt32 = tilt_deg.astype(np.float32).astype(np.float64)[::10]
    reference = to_json(dec.frf(measured={"t": t, "tilt": tilt32, "sway": angle},
                                units="deg", cycle=CYCLE, max_frequency=1.0))
    for a, b in zip(got["harmonics"], reference["harmonics"]):
        # The same f32 coordinates; atan2 and the degree conversions agree to an ulp.
        assert a["gain"] == pytest.approx(b["gain"], rel=1e-12)
        assert a["phase_deg"] == pytest.approx(b["phase_deg"], abs=1e-9)
    for h, k in zip(got["harmonics"], [1, 3]):
        assert h["gain"] == pytest.approx(0.5, rel=1e-5)
        assert h["phase_deg"] == pytest.approx(-360 * k / CYCLE * 0.02, abs=1e-3)
    com = to_json(dec.frf(measured=path, columns=("", "Tilt", ""), sway="markers:LANK,LGT,LSHO",
                          units="deg", cycle=CYCLE, max_frequency=1.0))
    assert com["harmonics"][0]["gain"] == pytest.approx(0.5, rel=1e-5)
    assert "centre of mass" in com["recording"]["layout"]["c3d"]["sway"]


def test_refusals_name_the_file_and_the_label(tmp_path):
    point_rate = 100.0
    frames = 400
    ankle = np.zeros((3, frames))
    wobble = 10.0 * np.sin(np.arange(frames) / 7.0)
    shoulder = np.array([wobble, np.zeros(frames), np.full(frames, 1400.0)])
    shoulder[0, 50] = np.nan  # ezc3d writes a NaN point as invalid (residual -1)
    path = tmp_path / "gappy.c3d"
    write_c3d(path, point_rate, 1, {"LANK": ankle, "LSHO": shoulder},
              {"Tilt": ("V", np.sin(np.arange(frames) / 10.0))})
    kwargs = dict(columns=("", "Tilt", ""), cycle=1.0)
    with pytest.raises(ValueError, match=r"gappy\.c3d: marker 'LSHO' is invalid at frame 51"):
        dec.frf(measured=path, sway="markers:LANK,LSHO", **kwargs)
    filled = dec.frf(measured=path, sway="markers:LANK,LSHO", fill_gaps=True, **kwargs)
    assert filled["recording"]["gaps_filled"] == 1
    with pytest.raises(ValueError, match=r"no marker 'RANK' \(its markers: LANK, LSHO\)"):
        dec.frf(measured=path, sway="markers:RANK,LSHO", **kwargs)
    with pytest.raises(ValueError, match="com_height"):
        dec.frf(measured=path, sway="cop:Tilt", **kwargs)
    with pytest.raises(ValueError, match="time column"):
        dec.frf(measured=path, columns=("t", "Tilt", "Sway"), cycle=1.0)
    with pytest.raises(ValueError, match="for delimited text"):
        dec.frf(measured=path, sway="markers:LANK,LSHO", rate=100.0, **kwargs)
    truncated = tmp_path / "cut.c3d"
    truncated.write_bytes(path.read_bytes()[:1500])
    with pytest.raises(ValueError, match=r"cut\.c3d: not a readable C3D file"):
        dec.frf(measured=truncated, sway="markers:LANK,LSHO", **kwargs)
    csv = tmp_path / "t.csv"
    csv.write_text("t,tilt,sway\n0,0,0\n0.1,1,1\n")
    with pytest.raises(ValueError, match="only for a C3D recording"):
        dec.frf(measured=csv, sway="markers:A,B", cycle=1.0)


def test_a_force_plate_sway_is_the_centre_of_pressure_ezc3d_computes(tmp_path, cli):
    """A type-2 plate turned 90° in the lab, its transducer origin 40 mm below the surface
    and off centre, the channels made from a moving COP by M = P × F: dec's sway from
    cop:plate1 gives the FRF of ezc3d's own centre of pressure (extract_forceplat_data,
    an independent implementation) over the COM height, and the CLI the same JSON."""
    rate, n, h = 100.0, int(100 * CYCLE) * CYCLES, 0.9
    t = np.arange(n) / rate
    theta = 0.5 * tilt_at(t - 0.02)
    a, b, c = 2.0, -3.0, -40.0
    px, py = -10.0 + a, 1000.0 * h * theta - 300.0 + b
    fx, fy, fz = 4 * np.sin(0.7 * t), 3 * np.cos(1.3 * t), 700 + 15 * np.sin(0.4 * t)
    mx, my = py * fz - c * fy, c * fx - px * fz
    path = tmp_path / "plate.c3d"
    f = ezc3d.c3d()
    f["parameters"]["POINT"]["RATE"]["value"] = [rate]
    f["parameters"]["POINT"]["LABELS"]["value"] = ["REF"]
    points = np.ones((4, 1, n))
    points[:3, 0, :] = [[0.0], [0.0], [1000.0]]
    f["data"]["points"] = points
    f.add_parameter("POINT", "UNITS", "mm")
    f["parameters"]["ANALOG"]["RATE"]["value"] = [rate]
    f["parameters"]["ANALOG"]["LABELS"]["value"] = ["Tilt", "Fx1", "Fy1", "Fz1", "Mx1", "My1",
                                                    "Mz1"]
    f["parameters"]["ANALOG"]["UNITS"]["value"] = ["rad", "N", "N", "N", "Nmm", "Nmm", "Nmm"]
    f["data"]["analogs"] = np.array([tilt_at(t), fx, fy, fz, mx, my, np.zeros(n)])[np.newaxis]
    plates = f["parameters"]["FORCE_PLATFORM"]
    plates["USED"]["value"] = np.array([1])
    plates["TYPE"]["value"] = np.array([2])
    plates["CHANNEL"]["value"] = np.array([[2], [3], [4], [5], [6], [7]])
    plates["ORIGIN"]["value"] = np.array([[a], [b], [c]])
    centre, ex, ey = np.array([300.0, 200.0, 0.0]), np.array([0, -1.0, 0]), np.array([1.0, 0, 0])
    corners = np.zeros((3, 4, 1))
    for k, (sx, sy) in enumerate([(1, 1), (-1, 1), (-1, -1), (1, -1)]):
        corners[:, k, 0] = centre + sx * 250 * ex + sy * 200 * ey
    plates["CORNERS"]["value"] = corners
    plates["CAL_MATRIX"]["value"] = np.zeros((6, 6, 1))
    f.write(str(path))
    cop = ezc3d.c3d(str(path), extract_forceplat_data=True)["data"]["platform"][0]
    assert cop["unit_position"] == "mm"
    ap = cop["center_of_pressure"][0]  # the lab's x, mm
    got = to_json(dec.frf(measured=str(path), columns=("", "Tilt", ""), sway="cop:plate1",
                          com_height=h, cycle=CYCLE, max_frequency=1.0))
    tilt32 = tilt_at(t).astype(np.float32).astype(np.float64)
    reference = to_json(dec.frf(measured={"t": t, "tilt": tilt32, "sway": ap / 1000.0 / h},
                                cycle=CYCLE, max_frequency=1.0))
    for x, y in zip(got["harmonics"], reference["harmonics"]):
        # Both from the same float32 channels; the two computations agree to rounding.
        assert x["gain"] == pytest.approx(y["gain"], rel=1e-9)
        assert x["phase_deg"] == pytest.approx(y["phase_deg"], abs=1e-7)
    for x, k in zip(got["harmonics"], [1, 3]):
        assert x["gain"] == pytest.approx(0.5, rel=1e-5)
        assert x["phase_deg"] == pytest.approx(-360 * k / CYCLE * 0.02, abs=1e-3)
    assert "force plate 1" in got["recording"]["layout"]["c3d"]["sway"]
    expected = cli("frf", "--measured", str(path), "--columns", ",Tilt,", "--sway", "cop:plate1",
                   "--com-height", "0.9", "--cycle", "4", "--max-frequency", "1")
    assert got == expected
    with pytest.raises(ValueError, match="force plate 2: the file describes 1 force plate"):
        dec.frf(measured=str(path), columns=("", "Tilt", ""), sway="cop:plate2",
                com_height=h, cycle=CYCLE)
