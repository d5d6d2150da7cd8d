"""`dec.region` and `dec.design` on a chain against `dec region --params chain.json --joint`
and `dec design --params chain.json --fastest`: the same JSON, bit for bit."""

import json

import pytest

import dec

CHAIN = "params/two-link.json"


def test_chain_region_equals_cli(cli, repo):
    expected = cli(
        "region", "--params", CHAIN, "--joint", "hip", "--kp", "-100:0:4", "--kd", "-60:0:3"
    )
    path = str(repo / CHAIN)
    assert dec.region(path, joint="hip", kp=(-100, 0, 4), kd=(-60, 0, 3)) == expected
    as_dict = json.loads((repo / CHAIN).read_text())
    assert dec.region(as_dict, joint="hip", kp=(-100, 0, 4), kd=(-60, 0, 3)) == expected
    delayed = cli(
        "region", "--params", CHAIN, "--joint", "ankle", "--kp", "-300:0:2", "--kd",
        "-300:0:2", "--delay", "0.1",
    )
    assert dec.region(path, joint="ankle", kp=(-300, 0, 2), kd=(-300, 0, 2), delay=0.1) == delayed
    assert len(expected["verdict"]) == 3 and len(expected["verdict"][0]) == 4


def test_chain_region_refusals(repo):
    path = str(repo / CHAIN)
    with pytest.raises(ValueError, match="joint: .*ankle, hip"):
        dec.region(path, joint="knee", kp=(-1, 0, 2), kd=(-1, 0, 2))
    with pytest.raises(ValueError, match="joint: .*ankle, hip"):
        dec.region(path, kp=(-1, 0, 2), kd=(-1, 0, 2))
    with pytest.raises(ValueError, match="joint: applies to a chain only"):
        dec.region(str(repo / "params/adult.json"), joint="hip", kp=(-1, 0, 2), kd=(-1, 0, 2))


def test_chain_design_equals_cli(cli, repo):
    expected = cli(
        "design", "--params", CHAIN, "--fastest", "--restarts", "0", "--evaluations", "60"
    )
    got = dec.design(str(repo / CHAIN), fastest=True, restarts=0, evaluations=60)
    assert got == expected
    assert got["verdict"] == "stable"
    assert got["regimes"]["inside"]["unstable_root_count"] == 0
    with pytest.raises(ValueError, match="natural_frequency"):
        dec.design(str(repo / CHAIN), natural_frequency=2.0, damping_ratio=0.7)
    with pytest.raises(ValueError, match="seed: applies to the search of a chain"):
        dec.design(fastest=True, delay=0.15, seed=3)
    # One module's search box, as the CLI's --box.
    box = "hip:-45:-40:-25:-22"
    expected = cli(
        "design", "--params", CHAIN, "--fastest", "--restarts", "0", "--evaluations", "40",
        "--box", box,
    )
    got = dec.design(str(repo / CHAIN), fastest=True, restarts=0, evaluations=40, box=[box])
    assert got == expected
    hip = next(g for g in got["gains"] if g["joint"] == "hip")
    assert -45 <= hip["kp"] <= -40 and -25 <= hip["kd"] <= -22
    with pytest.raises(ValueError, match="no joint named `knee`"):
        dec.design(str(repo / CHAIN), fastest=True, box=["knee:-1:0:-1:0"])
    with pytest.raises(ValueError, match="box: applies to the search of a chain"):
        dec.design(fastest=True, delay=0.15, box=["hip:-1:0:-1:0"])
