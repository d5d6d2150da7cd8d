"""Type stubs of the ``dec`` module (the DEC balance model, SI units throughout)."""

import os
from typing import Any, Dict, Literal, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

class Params:
    """A validated parameter set (the parameter file's layout, SI units)."""

    @staticmethod
    def human() -> "Params": ...
    @staticmethod
    def paper_literal() -> "Params": ...
    @staticmethod
    def from_dict(params: Dict[str, Any]) -> "Params": ...
    @staticmethod
    def from_file(path: Union[str, "os.PathLike[str]"]) -> "Params": ...
    def with_delay(self, delay: float) -> "Params": ...
    def to_dict(self) -> Dict[str, Any]: ...
    def to_json(self) -> str: ...

ParamsLike = Union[None, Params, Dict[str, Any], str, "os.PathLike[str]"]
"""``None`` (the human preset), a ``Params``, a dict or the path of a parameter file."""

DocumentLike = Union[Dict[str, Any], str, "os.PathLike[str]"]
"""A dict or the path of a JSON file."""

def stability(params: ParamsLike = None, delay: Optional[float] = None) -> Dict[str, Any]:
    """The stability report, as ``dec stability`` prints it."""

def simulate(
    params: ParamsLike = None,
    scenario: Optional[DocumentLike] = None,
    *,
    condition: Optional[Literal[1, 2, 3]] = None,
    t_end: Optional[float] = None,
    dt: Optional[float] = None,
    max_steps: int = 2_000_000,
) -> Dict[str, npt.NDArray[np.float64]]:
    """A simulation: ``t``, ``u``, ``alpha_bs``, ``alpha_bs_dot``, ``alpha_bs_hat``,
    ``alpha_fs``, ``alpha_bf``, ``alpha_fs_hat``, ``ankle_torque`` as 1-D arrays."""

def sweep(
    params: ParamsLike = None,
    *,
    frequency: float,
    amplitudes: Union[Sequence[float], npt.NDArray[np.float64]],
    method: Literal["periodic", "simulate"] = "periodic",
) -> Dict[str, Any]:
    """The tilt-to-sway gain against tilt amplitude, as ``dec sweep`` prints it."""

def design(
    params: ParamsLike = None,
    *,
    natural_frequency: Optional[float] = None,
    damping_ratio: Optional[float] = None,
    poles: Optional[Tuple[complex, complex]] = None,
    allow_unstable: bool = False,
) -> Dict[str, Any]:
    """Active gains placing the dominant pair, as ``dec design`` prints it, plus
    ``"params"``: the designed ``Params``."""

def region(
    params: ParamsLike = None,
    *,
    kp: Tuple[float, float, int],
    kd: Tuple[float, float, int],
) -> Dict[str, Any]:
    """The stability map over a K_p^a × K_d^a grid; per-point data as 2-D arrays of
    shape (n_kd, n_kp): ``verdict`` (str), ``spectral_abscissa`` (float),
    ``lemma1_claims_stable`` (bool)."""

def robust(params: ParamsLike = None, *, uncertainty: DocumentLike) -> Dict[str, Any]:
    """Worst-case margins over a box of uncertain parameters, as ``dec robust`` prints it."""

def frequency_response(
    params: ParamsLike,
    omega: Union[Sequence[float], npt.NDArray[np.float64]],
    dead_band_gain: float = 1.0,
) -> npt.NDArray[np.complex128]:
    """H(iω) from platform tilt to body sway with the dead band as the gain c."""
