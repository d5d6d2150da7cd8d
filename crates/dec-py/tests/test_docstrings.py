"""What ``help()`` shows is true: real signatures (no ``...`` defaults), the stub's
defaults, and every key a docstring's "Returns" part or docs/python.md's table names
exists in what the function returns."""

import ast
import inspect
import json
import pathlib
import re

import numpy as np
import pytest

import dec

ROOT = pathlib.Path(__file__).resolve().parents[1]
PYTHON_MD = ROOT.parents[1] / "docs" / "python.md"


def public_functions():
    return [
        name
        for name in dir(dec)
        if not name.startswith("_") and callable(getattr(dec, name)) and name != "Params"
    ]


@pytest.mark.parametrize("name", public_functions())
def test_signatures_show_real_defaults_equal_to_the_stubs(name):
    signature = inspect.signature(getattr(dec, name))
    stub = ast.parse((ROOT / "dec.pyi").read_text())
    node = next(n for n in stub.body if isinstance(n, ast.FunctionDef) and n.name == name)
    positional = node.args.args
    stub_defaults = dict(
        zip([a.arg for a in positional[len(positional) - len(node.args.defaults):]],
            node.args.defaults)
    )
    stub_defaults.update(
        {a.arg: d for a, d in zip(node.args.kwonlyargs, node.args.kw_defaults) if d is not None}
    )
    for parameter in signature.parameters.values():
        assert parameter.default is not Ellipsis, f"{name}({parameter.name}=...)"
        if parameter.name in stub_defaults:
            expected = ast.literal_eval(stub_defaults[parameter.name])
            assert parameter.default == expected, (name, parameter.name)


def stub_parameters(node):
    """(name, kind) of every parameter of a stub function, as ``inspect`` names kinds."""
    kinds = [(a.arg, "POSITIONAL_OR_KEYWORD") for a in node.args.posonlyargs + node.args.args]
    kinds += [(a.arg, "KEYWORD_ONLY") for a in node.args.kwonlyargs]
    return [(name, kind) for name, kind in kinds if name != "self"]


def test_the_stub_lists_every_function_with_the_modules_parameters():
    """Every public function of the module is in dec.pyi (and nothing else is), with the
    same parameter names in the same order and the same positional/keyword-only split."""
    stub = ast.parse((ROOT / "dec.pyi").read_text())
    functions = {n.name: n for n in stub.body if isinstance(n, ast.FunctionDef)}
    assert sorted(functions) == sorted(public_functions())
    for name, node in functions.items():
        actual = [
            (p.name, p.kind.name) for p in inspect.signature(getattr(dec, name)).parameters.values()
        ]
        assert actual == stub_parameters(node), name
    params = next(n for n in stub.body if isinstance(n, ast.ClassDef) and n.name == "Params")
    methods = {n.name: n for n in params.body if isinstance(n, ast.FunctionDef)}
    for name, node in methods.items():
        actual = [
            (p.name, p.kind.name)
            for p in inspect.signature(getattr(dec.Params, name)).parameters.values()
            if p.name != "self"
        ]
        assert actual == stub_parameters(node), f"Params.{name}"


def keys_of(value, found=None):
    """Every dict key at any depth."""
    found = set() if found is None else found
    if isinstance(value, dict):
        for key, item in value.items():
            found.add(key)
            keys_of(item, found)
    elif isinstance(value, (list, tuple)):
        for item in value:
            keys_of(item, found)
    return found


def named_keys(text):
    """The bare snake_case names in ``double backquotes``."""
    return {
        name
        for name in re.findall(r"``([^`]+)``", text)
        if re.fullmatch(r"[a-z][a-z0-9_]*", name)
    }


def recording():
    stimulus = dec.stimulus("prts", sequence="prts80", state_duration=0.25,
                            peak_to_peak=0.02, rate=50.0, cycles=3)
    return {"t": stimulus["t"], "tilt": stimulus["tilt"], "sway": 0.8 * stimulus["tilt"]}


def linear_chain():
    chain = json.loads((ROOT.parents[1] / "params" / "two-link.json").read_text())
    for joint in chain["joints"]:
        joint["sensory"]["dead_band"] = 0.0
    return chain


def calls(tmp_path):
    model_frf = dec.frf(sequence="prts80", peak_to_peak=[0.01])
    chain_frf = dec.frf(linear_chain(), sequence="prts80", peak_to_peak=[0.01])
    delayed_frf = dec.frf(sequence="prts80", peak_to_peak=[0.01], delay=0.05)
    bins = delayed_frf["amplitudes"][0]["bins"]
    reference = {
        "frequencies_hz": bins["frequency_hz"].tolist(),
        "mean": {"re": bins["re"].tolist(), "im": bins["im"].tolist()},
        "covariance": np.eye(2 * len(bins["frequency_hz"])).tolist(),
        "weights": [1.0] * len(bins["frequency_hz"]),
    }
    scenario = {"x0": [0, 0, 0, 0], "input": {"kind": "zero"}, "dt": 0.005, "t_end": 2.0,
                "noise": {"vestibular": {"sd": 0.0124, "correlation_time": 0.1}, "seed": 3}}
    return {
        "stability": [dec.stability(), dec.stability(delay=0.05),
                      dec.stability(str(ROOT.parents[1] / "params" / "two-link.json"))],
        "simulate": [dec.simulate(condition=1, t_end=0.1),
                     dec.simulate(condition=1, t_end=0.1, vestibular_noise=0.01, motor_noise=1.0)],
        "sweep": [dec.sweep(frequency=1.0, amplitudes=[0.01]),
                  dec.sweep(str(ROOT.parents[1] / "params" / "two-link.json"), frequency=6.0,
                            amplitudes=[0.01])],
        "limit_cycle": [
            dec.limit_cycle(str(ROOT.parents[1] / "params" / "two-link.json"), delay=0.16),
            dec.limit_cycle(str(ROOT.parents[1] / "params" / "two-link.json")),
        ],
        "design": [dec.design(natural_frequency=3.0, damping_ratio=0.7)],
        "region": [dec.region(kp=(-3000.0, 0.0, 3), kd=(-1200.0, 0.0, 3)),
                   dec.region(kp=(-3000.0, 0.0, 3), kd=(-1200.0, 0.0, 3), delay=0.05),
                   dec.region(str(ROOT.parents[1] / "params" / "two-link.json"), joint="hip",
                              kp=(-100.0, 0.0, 2), kd=(-60.0, 0.0, 2), verdict_only=True,
                              max_pieces=2000)],
        "robust": [dec.robust(uncertainty={"body": {"mass": [70, 90]}}),
                   dec.robust(uncertainty={"body": {"mass": [75, 80]}}, delay=0.05)],
        "stimulus": [dec.stimulus("prts", peak_to_peak=0.01, cycles=1)],
        "frf": [model_frf, chain_frf,
                dec.frf(measured=recording(), sequence="prts80", state_duration=0.25),
                dec.frf(measured=[recording(), recording()], sequence="auto")],
        "bode": [dec.bode()],
        "fit": [dec.fit(model_frf, free="kp", weight="none", starts=4, max_starts=16,
                        confirmations=2),
                dec.fit(model_frf, model="ic", free="wp,kp", weight="none", starts=4,
                        max_starts=16, confirmations=2),
                dec.fit(chain_frf, linear_chain(), free="kp[hip]", weight="none", starts=4,
                        max_starts=16, confirmations=2)],
        "compare": [dec.compare(dec.frf(sequence="prts80", peak_to_peak=[0.01, 0.03]),
                                weight="none", starts=4, max_starts=16, confirmations=2)],
        "noise": [dec.noise(scenario=scenario, runs=2, psd_segment=1.0)],
        "reproduce": [dec.reproduce(tmp_path / "reproduction")],
        "group": [dec.group([model_frf, delayed_frf], draws=50, peak_to_peak=0.01),
                  dec.group([dec.frf(sequence="prts80", peak_to_peak=[0.01, 0.03]),
                             model_frf], draws=50),
                  dec.group([dec.frf(measured=recording(), sequence="prts80")] * 2,
                            draws=50)],
        "most_human_like": [dec.most_human_like(reference, starts=2)],
    }


# Names in the "Returns" text that are not keys: arguments and values the text refers to.
NOT_KEYS = {"out_dir", "peak_to_peak", "measured", "runs", "delay", "reference",
            "per_amplitude"}


def test_every_key_the_docs_name_is_returned(tmp_path):
    results = calls(tmp_path)
    table = {}
    for line in PYTHON_MD.read_text().splitlines():
        match = re.match(r"\| `dec\.(\w+)\(.*?\| (.*?) \| (.*) \|$", line)
        if match:
            table[match.group(1)] = match.group(3)
    for name, outputs in results.items():
        returned = set()
        for output in outputs:
            keys_of(output, returned)
        doc = getattr(dec, name).__doc__
        returns = doc[doc.index("Returns"):] if "Returns" in doc else ""
        returns = returns.split("Raises")[0]
        promised = (named_keys(returns) | {
            k for k in re.findall(r"`([a-z][a-z0-9_]*)`", table.get(name, ""))
        }) - NOT_KEYS
        missing = sorted(promised - returned)
        assert not missing, f"dec.{name}: documented but not returned: {missing}"
