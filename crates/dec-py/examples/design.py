"""A design session in the style of a notebook: place the dominant poles, check the
design, simulate it, sweep its tilt-to-sway gain and map the stable region around it.

Run with `python crates/dec-py/examples/design.py [OUT_DIR]`; with matplotlib
installed it also writes design.png to OUT_DIR (default: the current directory).
"""

import pathlib
import sys

import numpy as np

import dec

out_dir = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else pathlib.Path(".")

# 1. Design: dominant pair at ω = 3 rad/s, ζ = 0.7 on the human preset.
design = dec.design(dec.Params.human(), natural_frequency=3.0, damping_ratio=0.7)
gains = design["gains"]
print(f"designed gains: K_p^a = {gains['kp']:.2f} N·m/rad, K_d^a = {gains['kd']:.2f} N·m·s/rad")
print(f"placement error {design['placement_error']:.1e} 1/s, verdict {design['verdict']}")
params = design["params"]

# 2. Check: the stability report of the designed parameters agrees.
report = dec.stability(params)
# Lyapunov (not asymptotically) stable: the platform tilt α_FS is an integrator of u,
# a simple zero eigenvalue whatever the gains.
assert report["verdict"] == design["verdict"] == "lyapunov_stable", report["verdict"]
dominant = max(report["eigenvalues"], key=lambda e: e["re"] if e["im"] != 0 else -np.inf)
print(f"dominant pair {dominant['re']:.4f} ± {abs(dominant['im']):.4f}i 1/s")

# 3. Simulate the paper's Condition 3 (u = 0.1 cos(10 t)) with the design.
run = dec.simulate(params, condition=3, t_end=10.0)
print(f"Condition 3: peak body sway {np.max(np.abs(run['alpha_bs'])):.4f} rad, "
      f"peak ankle torque {np.max(np.abs(run['ankle_torque'])):.1f} N·m")

# 4. Tilt-to-sway gain against amplitude at ω = 2 rad/s.
amplitudes = np.logspace(-4, 0, 17)
sweep = dec.sweep(params, frequency=2.0, amplitudes=amplitudes)
gain = np.array([p["gain"] for p in sweep["points"]])
print(f"sweep: gain from {gain.min():.3f} to {gain.max():.3f}, linear asymptote "
      f"{sweep['linear_gain']:.3f}")

# 5. The stable region around the design.
kp, kd = gains["kp"], gains["kd"]
region = dec.region(params, kp=(2 * kp, 0.0, 121), kd=(2 * kd, 0.0, 101))
stable = region["verdict"] != "unstable"
print(f"region: {stable.mean():.0%} of the grid stable; summary {region['summary']}")

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed: no plot")
else:
    fig, (ax1, ax2, ax3) = plt.subplots(1, 3, figsize=(15, 4))
    ax1.plot(run["t"], run["alpha_bs"], label="α_BS")
    ax1.plot(run["t"], run["alpha_fs"], label="α_FS")
    ax1.set(xlabel="t (s)", ylabel="rad", title="Condition 3")
    ax1.legend()
    ax2.semilogx(amplitudes, gain, "o-", label="exact")
    ax2.semilogx(amplitudes, [p["gain_describing_function"] for p in sweep["points"]],
                 label="describing function")
    ax2.set(xlabel="tilt amplitude (rad)", ylabel="gain", title="ω = 2 rad/s")
    ax2.legend()
    ax3.pcolormesh(region["kp_values"], region["kd_values"], region["spectral_abscissa"],
                   shading="auto", cmap="coolwarm", vmin=-5, vmax=5)
    ax3.contour(region["kp_values"], region["kd_values"], stable, levels=[0.5], colors="k")
    ax3.plot([kp], [kd], "k*", markersize=12)
    ax3.set(xlabel="K_p^a (N·m/rad)", ylabel="K_d^a (N·m·s/rad)", title="spectral abscissa")
    path = out_dir / "design.png"
    fig.savefig(path, dpi=80)
    print(f"wrote {path}")
