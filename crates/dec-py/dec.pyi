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
    delay: Optional[float] = None,
    max_steps: int = 2_000_000,
    vestibular_noise: Optional[float] = None,
    motor_noise: Optional[float] = None,
    noise_correlation_time: Optional[float] = None,
    seed: Optional[int] = None,
    periodic_start: bool = False,
) -> Dict[str, npt.NDArray[np.float64]]:
    """A simulation: ``t``, ``u``, ``alpha_bs``, ``alpha_bs_dot``, ``alpha_bs_hat``,
    ``alpha_fs``, ``alpha_bf``, ``alpha_fs_hat``, ``ankle_torque`` as 1-D arrays, and with
    noise also ``vestibular_noise`` and ``motor_noise``; for a chain (``params`` with
    ``segments``) the columns of ``dec simulate --params chain.json``: ``t``, ``u``,
    ``phi_<segment>``, ``phi_dot_<segment>``, ``sigma_hat_<joint>``, ``alpha_fs``,
    ``joint_angle_<joint>``, ``joint_torque_<joint>``, ``com_angle``."""

def sweep(
    params: ParamsLike = None,
    *,
    frequency: float,
    amplitudes: Union[Sequence[float], npt.NDArray[np.float64]],
    method: Literal["periodic", "simulate"] = "periodic",
    delay: Optional[float] = None,
) -> Dict[str, Any]:
    """The tilt-to-sway gain against tilt amplitude, as ``dec sweep`` prints it (a chain's
    by its period map)."""

def limit_cycle(
    params: DocumentLike,
    *,
    delay: Optional[float] = None,
    grid_step: float = 0.001,
    perturbation: float = 0.001,
    settle: float = 60.0,
) -> Dict[str, Any]:
    """A chain's self-sustained sway oscillations with no input, stable and unstable, as
    ``dec limit-cycle`` reports them: per cycle its period, sway per segment, Floquet
    multipliers and stability, with the describing-function prediction beside it."""

def design(
    params: ParamsLike = None,
    *,
    natural_frequency: Optional[float] = None,
    damping_ratio: Optional[float] = None,
    poles: Optional[Tuple[complex, complex]] = None,
    allow_unstable: bool = False,
    delay: Optional[float] = None,
    fastest: bool = False,
    allow_not_dominant: bool = False,
    seed: Optional[int] = None,
    restarts: Optional[int] = None,
    evaluations: Optional[int] = None,
    box: Optional[Sequence[str]] = None,
) -> Dict[str, Any]:
    """Active gains placing the dominant pair, as ``dec design`` prints it, plus
    ``"params"``: the designed ``Params``; for a chain (``fastest=True``) the CLI's
    chain design."""

def region(
    params: ParamsLike = None,
    *,
    kp: Tuple[float, float, int],
    kd: Tuple[float, float, int],
    delay: Optional[float] = None,
    joint: Optional[str] = None,
    verdict_only: bool = False,
    max_pieces: Optional[int] = None,
) -> Dict[str, Any]:
    """The stability map over a K_p^a × K_d^a grid (for a chain, over ``joint``'s gains,
    the CLI's JSON; ``verdict_only`` and ``max_pieces`` as ``--verdict-only`` and
    ``--max-pieces N``, chain only); per-point data as 2-D arrays of
    shape (n_kd, n_kp): ``verdict`` (str), ``spectral_abscissa`` (float),
    ``lemma1_claims_stable`` (bool); with a delay the same layout plus ``delay`` and
    ``unstable_root_count`` (object array of int or None), without
    ``counterexample_band``."""

def robust(
    params: ParamsLike = None, *, uncertainty: DocumentLike, delay: Optional[float] = None
) -> Dict[str, Any]:
    """Worst-case margins over a box of uncertain parameters, as ``dec robust`` prints it;
    with a delay, the delayed loop over the whole box (``delayed``)."""

def frequency_response(
    params: ParamsLike,
    omega: Union[Sequence[float], npt.NDArray[np.float64]],
    dead_band_gain: float = 1.0,
) -> npt.NDArray[np.complex128]:
    """H(iω) from platform tilt to body sway with the dead band as the gain c."""

FloatArray = Union[Sequence[float], npt.NDArray[np.float64]]
"""A 1-D list or array of floats."""

def stimulus(
    kind: Literal["prts", "sine", "sum_of_sines"],
    *,
    rate: float = 100.0,
    sequence: Literal["peterka242", "prts80"] = "peterka242",
    state_duration: float = 0.25,
    peak_to_peak: Optional[float] = None,
    cycles: int = 6,
    frequency: Optional[float] = None,
    frequencies: Optional[FloatArray] = None,
    amplitudes: Optional[FloatArray] = None,
    phases: Optional[FloatArray] = None,
    seed: Optional[int] = None,
    duration: Optional[float] = None,
) -> Dict[str, Any]:
    """A tilt stimulus (rate in Hz, angles in rad, Δ and duration in s, frequencies in
    Hz), as ``dec stimulus --format json``: ``stimulus``, ``rate`` and the 1-D arrays
    ``t`` (s), ``tilt`` (rad), ``tilt_speed`` (rad/s)."""

def frf(
    params: ParamsLike = None,
    *,
    delay: Optional[float] = None,
    sequence: Optional[Literal["peterka242", "prts80", "auto"]] = None,
    state_duration: float = 0.25,
    peak_to_peak: Union[None, float, FloatArray] = None,
    max_frequency: float = 2.5,
    bins: Union[None, str, Sequence[Tuple[int, int]]] = None,
    measured: Union[
        None,
        str,
        "os.PathLike[str]",
        Dict[str, FloatArray],
        Sequence[Union[str, "os.PathLike[str]", Dict[str, FloatArray]]],
    ] = None,
    columns: Tuple[str, str, str] = ("t", "tilt", "sway"),
    units: Literal["rad", "deg"] = "rad",
    resample: Optional[float] = None,
    jitter_tolerance: float = 1e-3,
    fill_gaps: bool = False,
    cycle: Optional[float] = None,
    harmonics: Literal["odd", "all"] = "odd",
    delimiter: Literal["auto", ",", ";", "tab", "whitespace"] = "auto",
    decimal: Literal[".", ","] = ".",
    skip_lines: int = 0,
    time_unit: Optional[Literal["s", "ms", "us"]] = None,
    rate: Optional[float] = None,
    tilt_file: Union[None, str, "os.PathLike[str]"] = None,
    tilt_columns: Tuple[str, str] = ("1", "2"),
    start: Optional[float] = None,
    platform_lag: float = 0.0,
    skip_cycles: Optional[int] = None,
    skip: Optional[float] = None,
    sway: Optional[str] = None,
    sagittal_axes: str = "x,z",
    com_height: Optional[float] = None,
    allow_unstable: bool = False,
    as_frame: bool = False,
) -> Any:
    """Frequency response functions (gain rad/rad, phase deg, frequency Hz), as
    ``dec frf`` prints them: the model's under a PRTS, or one estimated from a
    recording (``measured``: a CSV or C3D path or a dict of arrays ``t``, ``tilt``,
    ``sway``; a C3D file's sway from a channel, ``sway="markers:ANKLE,SHOULDER"`` or
    ``"cop:CHANNEL"`` or ``"cop:plateN"`` with ``com_height``; with a PRTS, ``peak_to_peak`` is the recorded
    amplitude in rad, else estimated). A dict whose ``harmonics`` and ``bins`` are dicts
    of NumPy arrays, or with ``as_frame=True`` a pandas DataFrame of the CLI's CSV."""

def bode(
    params: ParamsLike = None,
    *,
    delay: Optional[float] = None,
    frequencies_rad_s: Optional[FloatArray] = None,
    frequencies_hz: Optional[FloatArray] = None,
    allow_unstable: bool = False,
    as_frame: bool = False,
) -> Any:
    """The linear tilt-to-sway response at both dead-band limits (frequency rad/s, gain
    rad/rad, phase deg), as ``dec bode`` prints it: the points as dicts of NumPy arrays,
    or with ``as_frame=True`` a pandas DataFrame of ``dec bode --format csv``."""

def fit(
    frf: Union[DocumentLike, Sequence[DocumentLike]],
    params: Union[ParamsLike, DocumentLike] = None,
    *,
    free: Union[None, str, Sequence[str]] = None,
    model: Literal["dec", "ic"] = "dec",
    per_amplitude: Union[None, str, Sequence[str]] = None,
    bounds: Union[None, str, Dict[str, Tuple[float, float]]] = None,
    weight: Literal["coherence", "none"] = "coherence",
    starts: int = 32,
    max_starts: int = 2048,
    confirmations: int = 5,
    seed: int = 1,
) -> Dict[str, Any]:
    """The model (the DEC, or with ``model="ic"`` Peterka's independent-channel model)
    fitted to measured FRFs, as ``dec fit`` prints it, plus ``"params"``: the fitted
    ``Params`` (the DEC) or parameter file as a dict (a list, one per amplitude, with
    ``per_amplitude``)."""

def compare(
    frf: Union[DocumentLike, Sequence[DocumentLike]],
    *,
    models: Union[None, str, Sequence[str]] = None,
    params_dec: ParamsLike = None,
    params_ic: Optional[DocumentLike] = None,
    weight: Literal["coherence", "none"] = "coherence",
    starts: int = 32,
    max_starts: int = 2048,
    confirmations: int = 5,
    seed: int = 1,
    free_dec: Union[None, str, Sequence[str]] = None,
    free_ic: Union[None, str, Sequence[str]] = None,
    reweight: Union[None, str, Sequence[str]] = None,
    bounds_dec: Union[None, str, Dict[str, Tuple[float, float]]] = None,
    bounds_ic: Union[None, str, Dict[str, Tuple[float, float]]] = None,
) -> Dict[str, Any]:
    """The DEC, ``ic`` and ``ic-reweighting`` (default all three) fitted to the same
    FRFs under one noise model and ranked by AIC/AICc/BIC with the likelihood-ratio test
    where they nest, as ``dec fit --compare`` prints it; each model's ``global_optimum``
    is judged as ``dec.fit``'s, with its ``not_confirmed_reasons``."""

def noise(
    params: ParamsLike = None,
    scenario: Optional[DocumentLike] = None,
    *,
    runs: int = 200,
    duration: Optional[float] = None,
    burn_in: float = 0.0,
    dead_band: Optional[FloatArray] = None,
    seed: Optional[int] = None,
    dt: Optional[float] = None,
    psd_segment: float = 40.0,
    psd_max_frequency: float = 5.0,
    max_steps: int = 2_000_000_000,
) -> Dict[str, Any]:
    """Sway statistics under noise per dead band θ (rad/s): Monte Carlo with 95%
    intervals beside the prediction, as ``dec noise`` prints it; for a chain (``params``
    with ``segments``) per segment and for the COM angle under ``outputs``."""

def reproduce(out_dir: Union[str, "os.PathLike[str]"]) -> Dict[str, Any]:
    """Re-derives every claim of the paper and writes ``report.md``, ``report.json``,
    ``parameters.md`` and the figures into ``out_dir`` (created if missing; each file
    written atomically), byte for byte what ``dec reproduce --out out_dir`` writes.

    Returns ``paper``, ``claims`` (one dict per claim: ``id``, ``key``, ``title``,
    ``source``, ``statement``, ``command``, ``result``, ``verdict``: ``"holds"``,
    ``"fails"``, ``"structural"`` or ``{"holds_under_reading": reading}``), ``figures``
    (``file``, ``caption``) and ``files`` (every file written, relative to ``out_dir``).
    Raises ``ValueError`` when ``out_dir`` cannot be a folder, ``RuntimeError`` when a
    file cannot be written."""

def likeness(
    frf: Optional[DocumentLike] = None,
    *,
    reference: DocumentLike,
    params: ParamsLike = None,
    delay: Optional[float] = None,
    sequence: Literal["peterka242", "prts80"] = "prts80",
    state_duration: float = 0.25,
    peak_to_peak: Optional[float] = None,
) -> Dict[str, Any]:
    """The human-likeness score of an FRF document (or of the model's FRF) against a
    normative reference, as ``dec likeness`` prints it."""

def build_reference(
    frfs: Sequence[DocumentLike],
    *,
    weights: Optional[Sequence[float]] = None,
    source: Optional[str] = None,
    peak_to_peak: Optional[float] = None,
) -> Dict[str, Any]:
    """A normative reference from a group's FRF documents, as ``dec likeness
    --build-reference`` writes it."""

def group(
    frfs: Sequence[DocumentLike],
    *,
    draws: int = 2000,
    seed: int = 1,
    confidence: float = 0.95,
    peak_to_peak: Optional[float] = None,
    condition_tolerance: float = 0.05,
    as_frame: bool = False,
) -> Any:
    """Subjects' FRF documents pooled per bin and per condition (amplitude) with
    bootstrap intervals of the group's gain, phase and coherence, as ``dec group`` prints
    it (one dict per condition in ``conditions``, its bins as a dict of NumPy arrays), or
    with ``as_frame=True`` the pandas DataFrame of ``dec group --format long``."""

def most_human_like(
    reference: DocumentLike,
    *,
    params: ParamsLike = None,
    delay: Optional[float] = None,
    free: str = "kp,kd",
    bounds: Optional[str] = None,
    sequence: Literal["peterka242", "prts80"] = "prts80",
    state_duration: float = 0.25,
    peak_to_peak: Optional[float] = None,
    min_margin: float = 0.03,
    starts: int = 16,
    seed: int = 1,
) -> Dict[str, Any]:
    """The parameters with the smallest human-likeness score against a reference,
    certified stable with a delay margin, as ``dec design --most-human-like``."""
