"""Every numeric argument of every function is checked by name: a negative or huge int
raises ValueError naming the argument (not PyO3's OverflowError), a value of the wrong
type TypeError naming it; and the library's size limits hold for Python as for the CLI."""

import inspect

import numpy as np
import pytest

import dec

# Each function with the arguments it needs to reach its checks, and its whole-number
# arguments (each tried with -1 and 2**64; ``delay`` with 10**400, past any float).
WHOLE_ARGUMENTS = [
    (dec.fit, dict(frf=None, free="kp"), ["starts", "max_starts", "confirmations", "seed"]),
    (dec.compare, dict(frf=None), ["starts", "max_starts", "confirmations", "seed"]),
    (dec.noise, dict(), ["runs", "seed", "max_steps"]),
    (dec.stimulus, dict(kind="prts", peak_to_peak=0.01), ["cycles", "seed"]),
    (dec.frf, dict(), ["skip_lines", "skip_cycles"]),
    (dec.simulate, dict(), ["condition", "max_steps", "seed"]),
    (dec.group, dict(frfs=[]), ["draws", "seed"]),
    (dec.most_human_like, dict(reference="missing.json"), ["starts", "seed"]),
    (dec.design, dict(params="params/two-link.json", fastest=True),
     ["seed", "restarts", "evaluations"]),
    (dec.region, dict(params="params/two-link.json", joint="hip", kp=(-1.0, 0.0, 2),
                      kd=(-1.0, 0.0, 2)), ["max_pieces"]),
]
DELAY_FUNCTIONS = [
    (dec.stability, dict()),
    (dec.design, dict(natural_frequency=3.0, damping_ratio=0.7)),
    (dec.region, dict(kp=(-3000.0, 0.0, 3), kd=(-600.0, 0.0, 3))),
    (dec.simulate, dict(condition=1)),
    (dec.sweep, dict(frequency=1.0, amplitudes=[0.01])),
    (dec.frf, dict()),
    (dec.bode, dict()),
    (dec.likeness, dict(reference="missing.json")),
]


@pytest.mark.parametrize(
    "function, base, name",
    [(f, base, name) for f, base, names in WHOLE_ARGUMENTS for name in names],
    ids=lambda v: getattr(v, "__name__", None) if callable(v) else None,
)
@pytest.mark.parametrize("value", [-1, 2**64, 10**400])
def test_whole_number_arguments_out_of_range_are_value_errors_naming_them(
    function, base, name, value
):
    with pytest.raises(ValueError) as caught:
        function(**base, **{name: value})
    assert str(caught.value).startswith(f"{name}: "), str(caught.value)
    assert "out of range" in str(caught.value)
    # A 401-digit int is not printed in full.
    assert len(str(caught.value)) < 200


@pytest.mark.parametrize("function, base", DELAY_FUNCTIONS, ids=lambda v: getattr(v, "__name__", None))
def test_a_delay_past_any_float_is_a_value_error_naming_delay(function, base):
    with pytest.raises(ValueError) as caught:
        function(**base, delay=10**400)
    assert str(caught.value).startswith("delay: "), str(caught.value)


def test_params_with_delay_and_region_counts_name_the_argument():
    with pytest.raises(ValueError, match="^delay: "):
        dec.Params.human().with_delay(10**400)
    with pytest.raises(ValueError, match="^kp: "):
        dec.region(kp=(-3000.0, 0.0, -1), kd=(-600.0, 0.0, 3))
    with pytest.raises(TypeError, match="^runs: expected a whole number"):
        dec.noise(runs=2.5)


def test_every_whole_number_argument_is_covered():
    """Structural: the lists above name every parameter the stub gives an ``int`` type."""
    covered = {(f.__name__, n) for f, _, names in WHOLE_ARGUMENTS for n in names}
    stub = (
        __import__("pathlib").Path(__file__).resolve().parents[1] / "dec.pyi"
    ).read_text()
    import re

    found = set()
    for match in re.finditer(r"^def (\w+)\((.*?)\) ->", stub, re.S | re.M):
        function, params = match.group(1), match.group(2)
        for p in re.finditer(r"(\w+): (?:Optional\[)?int\b", params):
            found.add((function, p.group(1)))
    assert found <= covered, sorted(found - covered)


def test_the_sizes_are_the_cli_limits():
    # dec frf --max-frequency 1e300 aborted Python; 1e5 Hz at five amplitudes is 1.5e7 points.
    for f in (1e300, 1e5):
        with pytest.raises(ValueError, match="^max_frequency "):
            dec.frf(max_frequency=f)
    with pytest.raises(ValueError, match="^frequencies_rad_s: 10000000 frequencies, more than"):
        dec.bode(frequencies_rad_s=np.logspace(-2, 1, 10**7))
    with pytest.raises(ValueError, match="^amplitudes: 200000 amplitudes with the periodic"):
        dec.sweep(frequency=1.0, amplitudes=np.full(200_000, 0.01))
    with pytest.raises(ValueError, match="^amplitudes: 201 amplitudes with the simulate"):
        dec.sweep(frequency=1.0, amplitudes=np.full(201, 0.01), method="simulate")
