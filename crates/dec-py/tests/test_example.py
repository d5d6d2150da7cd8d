"""The notebook-style example runs to the end (plotting only if matplotlib is there)."""

import pathlib
import subprocess
import sys

EXAMPLE = pathlib.Path(__file__).resolve().parents[1] / "examples" / "design.py"


def test_design_example_runs(tmp_path):
    done = subprocess.run(
        [sys.executable, str(EXAMPLE), str(tmp_path)], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    assert "verdict lyapunov_stable" in done.stdout
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        assert "no plot" in done.stdout
    else:
        assert (tmp_path / "design.png").stat().st_size > 0


def test_package_ships_stubs_and_docstrings():
    import dec

    root = pathlib.Path(dec.__file__).parent
    assert (root / "py.typed").is_file()
    assert (root / "__init__.pyi").is_file() or (root / "dec.pyi").is_file()
    for name in ("stability", "simulate", "sweep", "design", "region", "robust",
                 "frequency_response", "stimulus", "frf", "bode", "fit", "noise"):
        doc = getattr(dec, name).__doc__
        assert doc and ("rad" in doc or "1/s" in doc or "N·m" in doc), name
    assert "params" in dec.stability.__text_signature__


def test_stub_matches_the_module():
    """Structural: every function in the stub exists with the same parameter names."""
    import ast
    import inspect

    import dec

    stub = ast.parse((pathlib.Path(dec.__file__).parent / "__init__.pyi").read_text())
    functions = {n.name: n for n in stub.body if isinstance(n, ast.FunctionDef)}
    public = {n for n in dir(dec) if not n.startswith("_") and callable(getattr(dec, n))}
    assert set(functions) | {"Params"} == public
    for name, node in functions.items():
        stub_args = [a.arg for a in node.args.args + node.args.kwonlyargs]
        real = list(inspect.signature(getattr(dec, name)).parameters)
        assert stub_args == real, name
