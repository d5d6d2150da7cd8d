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


def test_chain_region_options_equal_cli(cli, repo):
    """verdict_only and max_pieces give the CLI's --verdict-only and --max-pieces JSON."""
    path = str(repo / CHAIN)
    wide = ("--kp", "-1000:1000:3", "--kd", "-1000:1000:3")
    grid = dict(kp=(-1000, 1000, 3), kd=(-1000, 1000, 3))
    expected = cli("region", "--params", CHAIN, "--joint", "hip", *wide, "--verdict-only")
    got = dec.region(path, joint="hip", verdict_only=True, **grid)
    assert got == expected
    assert got["counting"]["verdict_only"] is True
    # On this grid some counts stop at a proven root: their lower bounds are at most the
    # full counts, and the verdicts are the full chart's.
    full = dec.region(path, joint="hip", **grid)
    assert full == cli("region", "--params", CHAIN, "--joint", "hip", *wide)
    assert full["counting"]["verdict_only"] is False
    assert full["verdict"] == got["verdict"]
    lower = 0
    for regime in ("inside", "outside"):
        rows = zip(got[f"{regime}_unstable_root_count"], full[f"{regime}_unstable_root_count"],
                   got[f"{regime}_count_is_lower_bound"])
        for bound_row, full_row, flag_row in rows:
            for bound, count, flag in zip(bound_row, full_row, flag_row):
                assert 1 <= bound <= count if flag else bound == count
                lower += flag
    assert lower > 0
    assert not any(any(row) for row in full["inside_count_is_lower_bound"])

    # A small cap leaves every cell undecided, the reason naming the cap.
    small = ("--kp", "-100:0:4", "--kd", "-60:0:3", "--max-pieces", "2000")
    expected = cli("region", "--params", CHAIN, "--joint", "hip", *small)
    got = dec.region(path, joint="hip", kp=(-100, 0, 4), kd=(-60, 0, 3), max_pieces=2000)
    assert got == expected
    assert got["counting"]["max_pieces"] == 2000 and got["counting"]["capped_counts"] > 0
    assert got["summary"]["undecided_points"] == 12 and len(got["undecided"]) == 12
    assert all("cap of certified pieces" in cell["reason"] for cell in got["undecided"])
    assert {v for row in got["verdict"] for v in row} == {"undecided"}
    # Both options at once, and the largest cap, which is the default.
    both = dec.region(path, joint="ankle", kp=(-300, 0, 2), kd=(-300, 0, 2),
                      verdict_only=True, max_pieces=5000, delay=0.1)
    assert both == cli("region", "--params", CHAIN, "--joint", "ankle", "--kp", "-300:0:2",
                       "--kd", "-300:0:2", "--delay", "0.1", "--verdict-only",
                       "--max-pieces", "5000")
    default = dec.region(path, joint="hip", kp=(-100, 0, 4), kd=(-60, 0, 3))
    assert dec.region(path, joint="hip", kp=(-100, 0, 4), kd=(-60, 0, 3),
                      max_pieces=100_000_000) == default
    assert default["counting"]["max_pieces"] == 100_000_000


def test_chain_region_option_refusals(cli_error, repo):
    """Bad values raise naming the argument; on a single link both options are refused as
    the CLI refuses their flags (verdict_only=False is the flag not given)."""
    path = str(repo / CHAIN)
    grid = dict(kp=(-100, 0, 2), kd=(-60, 0, 2))
    status, message = cli_error("region", "--params", CHAIN, "--joint", "hip", "--kp",
                                "-100:0:2", "--kd", "-60:0:2", "--max-pieces", "0")
    assert status == 2 and message == "error: --max-pieces: 0 is outside 1..=100000000"
    for value in (0, 100_000_001):
        with pytest.raises(ValueError, match=rf"^max_pieces: {value} is outside 1\.\.=100000000$"):
            dec.region(path, joint="hip", max_pieces=value, **grid)
    for value in (-1, 2**64):
        with pytest.raises(ValueError, match="^max_pieces: .* out of range"):
            dec.region(path, joint="hip", max_pieces=value, **grid)
    for value in (2.0, "10", True, [10]):
        with pytest.raises(TypeError, match="^max_pieces: expected a whole number"):
            dec.region(path, joint="hip", max_pieces=value, **grid)
    for value in (1, "yes", None):
        with pytest.raises(TypeError, match="verdict_only"):
            dec.region(path, joint="hip", verdict_only=value, **grid)

    single = str(repo / "params/adult.json")
    for flag, argument in (("--verdict-only", dict(verdict_only=True)),
                           ("--max-pieces", dict(max_pieces=10))):
        status, message = cli_error("region", "--params", "params/adult.json", "--kp",
                                    "-100:0:2", "--kd", "-60:0:2", *flag.split(),
                                    *(["10"] if flag == "--max-pieces" else []))
        assert status == 2 and message.startswith(f"error: {flag}: applies to a chain file only")
        name = next(iter(argument))
        with pytest.raises(ValueError, match=f"^{name}: applies to a chain only"):
            dec.region(single, **argument, **grid)
    # The CLI refuses --max-pieces 0 on a single link as not applying, and so does Python.
    with pytest.raises(ValueError, match="^max_pieces: applies to a chain only"):
        dec.region(single, max_pieces=0, **grid)
    assert dec.region(single, verdict_only=False, max_pieces=None, **grid)["summary"] == (
        dec.region(single, **grid)["summary"]
    )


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
