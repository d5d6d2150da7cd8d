"""`dec` against python-control, an independent implementation of linear systems.

With the dead band θ = 0 the DEC model is linear. The state-space model here is built
from the paper's component equations (torques, sensor fusion, leaky integrator), not
from dec's matrices: the physical state z = [α_BS, α̇_BS, α̂_FS, α_FS] with input the
tilt speed u, and A, B read off the component right-hand side by unit impulses (it is
linear in z and u when θ = 0)."""

import numpy as np
import pytest

control = pytest.importorskip("control")

import dec


def linear_params(base=None, **controller):
    params = (base or dec.Params.human()).to_dict()
    params["sensory"]["dead_band"] = 0.0
    params["controller"].update(controller)
    return params


def gravity_compensation_gain(p):
    gc = p["gravity_compensation"]
    if "gain" in gc:
        return gc["gain"]
    body = p["body"]
    return gc["fraction"] * body["mass"] * body.get("gravity", 9.81) * body["com_height"]


def component_rhs(p, z, u):
    """dz/dt by the paper's component equations, θ = 0 (the dead band is the identity)."""
    body, passive, sensory, ctrl = p["body"], p["passive"], p["sensory"], p["controller"]
    body_sway, sway_rate, tilt_estimate, tilt = z
    ankle_angle = body_sway - tilt                      # α_BF = α_BS − α_FS
    ankle_rate = sway_rate - u                          # α̇_BF = α̇_BS − u
    fused_tilt_speed = sway_rate - ankle_rate           # vestibular − proprioceptive
    tilt_estimate_rate = fused_tilt_speed - sensory["leak_rate"] * tilt_estimate
    sway_estimate = tilt_estimate + ankle_angle         # α̂_BS = α̂_FS + α_BF
    sway_estimate_rate = tilt_estimate_rate + ankle_rate
    gravity = body["mass"] * body.get("gravity", 9.81) * body["com_height"] * body_sway
    passive_torque = passive["stiffness"] * ankle_angle + passive["damping"] * ankle_rate
    compensation = gravity_compensation_gain(p) * body_sway
    servo = ctrl["kp"] * sway_estimate + ctrl["kd"] * sway_estimate_rate
    acceleration = (-compensation + servo + passive_torque + gravity) / body["inertia"]
    return np.array([sway_rate, acceleration, tilt_estimate_rate, u])


def component_state_space(p):
    """control.ss of the component equations; outputs α_BS and the full state."""
    a = np.column_stack([component_rhs(p, e, 0.0) for e in np.eye(4)])
    b = component_rhs(p, np.zeros(4), 1.0).reshape(4, 1)
    c = np.vstack([np.eye(4)[0], np.eye(4)])
    return control.ss(a, b, c, np.zeros((5, 1)))


def physical_from_reduced(x):
    """dec's reduced state [α_BS, α̇_BS, α̂_BS, α_FS] -> z (α̂_FS = α̂_BS − α_BF)."""
    return np.array([x[0], x[1], x[2] - (x[0] - x[3]), x[3]])


CASES = [
    dict(),
    dict(kp=-1500.0, kd=-300.0),
    dict(kp=-900.0, kd=-50.0),  # unstable: K_d^a > −K_d^p fails
]


@pytest.mark.parametrize("controller", CASES)
def test_poles_equal_python_control(controller):
    p = linear_params(**controller)
    report = dec.stability(p)
    ours = np.array([complex(e["re"], e["im"]) for e in report["eigenvalues"]])
    theirs = np.asarray(control.poles(component_state_space(p)))
    assert len(ours) == len(theirs) == 4
    # Match each of ours to the nearest remaining one of theirs.
    remaining = list(theirs)
    for z in ours:
        k = int(np.argmin([abs(z - w) for w in remaining]))
        assert abs(z - remaining.pop(k)) < 1e-10, (ours, theirs)


def test_poles_of_paper_literal_equal_python_control():
    p = linear_params(dec.Params.paper_literal())
    report = dec.stability(p)
    key = lambda z: (z.real, z.imag)
    ours = sorted((complex(e["re"], e["im"]) for e in report["eigenvalues"]), key=key)
    theirs = sorted(np.asarray(control.poles(component_state_space(p))), key=key)
    assert np.max(np.abs(np.array(ours) - np.array(theirs))) < 1e-10
    assert report["verdict"] == "unstable"


def forced(p, scenario):
    """python-control's forced_response on dec's output grid, from dec's x0 and u(t)."""
    sim = dec.simulate(p, scenario)
    t = sim["t"]
    assert len(t) == round(scenario["t_end"] / scenario["dt"]) + 1
    z0 = physical_from_reduced(np.array(scenario["x0"], dtype=float))
    response = control.forced_response(component_state_space(p), T=t, U=sim["u"], X0=z0)
    return sim, response.outputs


def test_forced_response_piecewise_linear_input_equals_python_control():
    """Samples joined by straight lines: python-control's first-order hold is then exact,
    so the two implementations must agree to rounding, not to a discretisation error."""
    p = linear_params(kp=-1500.0, kd=-400.0)
    knots = np.linspace(0.0, 4.0, 41)
    values = 0.05 * np.sin(2.3 * knots) + 0.02 * np.cos(7.0 * knots)
    dt = 0.01
    scenario = {
        "x0": [0.02, -0.01, 0.015, 0.005],
        "input": {"kind": "samples", "t": knots, "u": values},
        "t_end": 4.0,
        "dt": dt,
    }
    sim, outputs = forced(p, scenario)
    sway, state = outputs[0], outputs[1:]
    scale = np.max(np.abs(sim["alpha_bs"]))
    assert np.max(np.abs(sim["alpha_bs"] - sway)) < 1e-10 * max(scale, 1.0)
    # Every physical state variable, through dec's derived columns.
    assert np.max(np.abs(sim["alpha_bs_dot"] - state[1])) < 1e-9
    assert np.max(np.abs(sim["alpha_fs_hat"] - state[2])) < 1e-10
    assert np.max(np.abs(sim["alpha_fs"] - state[3])) < 1e-10


def test_forced_response_cosine_converges_to_python_control_at_second_order():
    """A cosine input is integrated exactly by dec; python-control's first-order hold
    interpolates it linearly between grid points, an O(dt²) error. The difference must
    be small on a fine grid and fall by about 4 when dt halves."""
    p = linear_params()
    errors = []
    for dt in (2e-3, 1e-3):
        scenario = {
            "x0": [0.0, 0.0, 0.0, 0.0],
            "input": {"kind": "cosine", "amplitude": 0.1, "frequency": 10.0},
            "t_end": 3.0,
            "dt": dt,
        }
        sim, outputs = forced(p, scenario)
        errors.append(np.max(np.abs(sim["alpha_bs"] - outputs[0])))
    # The linear-interpolation error of u is dt²/8·max|ü| = dt²/8·0.1·10²; the sway
    # error is that times the tilt-speed-to-sway gain, well below 1e-5 at dt = 1e-3.
    assert errors[1] < 1e-5
    ratio = errors[0] / errors[1]
    assert 3.0 < ratio < 5.0, errors


@pytest.mark.parametrize("controller", CASES[:2])
def test_frequency_response_equals_python_control(controller):
    p = linear_params(**controller)
    omega = np.logspace(-2, 2, 61)
    ours = dec.frequency_response(p, omega)
    sys = component_state_space(p)
    # α_BS per α_FS: the input is u = iω α_FS.
    theirs = control.frequency_response(sys[0, 0], omega).complex.ravel() * (1j * omega)
    assert ours.dtype == np.complex128
    assert np.max(np.abs(ours - theirs) / np.abs(theirs)) < 1e-10
    # A dead band that never opens (c = 0) is a different system: not equal.
    closed = dec.frequency_response(p, omega, dead_band_gain=0.0)
    assert np.max(np.abs(closed - theirs)) > 1e-3
