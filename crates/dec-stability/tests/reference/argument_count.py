"""Independent reference for the delayed root counts of q (docs/delay.md).

q(λ) = J λ² − K_d^p λ − k0 − e^{−λτ}(k_a + K_d^a λ), k0 = m g h + K_p^p, k_a = K_p^a − K_G,
with every input the exact binary value of its f64 (mpmath mpf of a Python float).

The number of roots in the open right half-plane is the winding number of q along the
boundary of {Re λ ≥ 0, ρ ≤ |λ| ≤ R}: down the imaginary axis from iR to iρ, round 0 through
+ρ (so a root at 0 is left outside), down to −iR and back along the arc through +R. R bounds
every root with Re λ ≥ 0 (|e^{−λτ}| ≤ 1 there: J|λ|² ≤ s|λ| + |k0| + |k_a|, s = |K_d^p| + |K_d^a|).
The contour is subdivided until every step turns arg q by less than 0.3 rad, at 60 digits.
The rightmost root is found by mpmath's findroot from the given start.

Run: python3 crates/dec-stability/tests/reference/argument_count.py
"""

import mpmath as mp

mp.mp.dps = 60


def make_q(mass, gravity, com_height, inertia, kpp, kdp, kg, kp, kd, tau):
    f = lambda x: mp.mpf(x)
    mgh = f(mass) * f(gravity) * f(com_height)
    J, dp, k0 = f(inertia), f(kdp), mgh + f(kpp)
    ka, da, t = f(kp) - kg(mgh), f(kd), f(tau)

    def q(lam):
        return J * lam**2 - dp * lam - k0 - mp.exp(-lam * t) * (ka + da * lam)

    s = abs(dp) + abs(da)
    R = 2 * (s + mp.sqrt(s**2 + 4 * J * (abs(k0) + abs(ka)))) / (2 * J) + 1
    return q, R


def winding(q, path, a, b, depth=0):
    """Change of arg q(path(u)) for u from a to b, subdividing adaptively."""
    za, zb = q(path(a)), q(path(b))
    d = mp.im(mp.log(zb / za))
    if abs(d) < 0.3 or depth > 60:
        if depth > 60:
            raise RuntimeError("no convergence")
        return d
    m = (a + b) / 2
    return winding(q, path, a, m, depth + 1) + winding(q, path, m, b, depth + 1)


def pieces(q, path, n):
    """Winding over [0, 1] split first into n equal pieces (n ≥ 4 R τ: e^{−λτ} turns by
    at most 1/4 rad per piece, so no full turn hides between two samples)."""
    return sum(winding(q, path, mp.mpf(k) / n, mp.mpf(k + 1) / n) for k in range(n))


def rhp_count(q, R, tau, rho=mp.mpf("1e-12")):
    n = int(max(64, 8 * R * mp.mpf(tau) + 64))
    total = mp.mpf(0)
    # Down the axis from iR to iρ.
    total += pieces(q, lambda u: 1j * (R - u * (R - rho)), n)
    # Round 0 through +ρ, from iρ to −iρ (clockwise about 0).
    total += pieces(q, lambda u: rho * mp.exp(1j * (mp.pi / 2 - u * mp.pi)), 64)
    # Down from −iρ to −iR.
    total += pieces(q, lambda u: -1j * (rho + u * (R - rho)), n)
    # The arc from −iR through R to iR.
    total += pieces(q, lambda u: R * mp.exp(1j * (-mp.pi / 2 + u * mp.pi)), 2 * n)
    n = total / (2 * mp.pi)
    assert abs(n - mp.nint(n)) < 1e-20, n
    return int(mp.nint(n))


HUMAN_BODY = dict(mass=80.0, gravity=9.81, com_height=1.80, inertia=71.55)


def double_root(tau, damping):
    # passive {stiffness: -2000, damping}, K_G = 1000, kp = 1000, kd = -damping.
    return make_q(kpp=-2000.0, kdp=damping, kg=lambda mgh: mp.mpf(1000), kp=1000.0,
                  kd=-damping, tau=tau, **HUMAN_BODY)


def double_zero(tau):
    # tests/fixtures/semisimple-double-zero.json: fraction 1, kp = -157.31, kd = -1000.
    return make_q(kpp=157.31, kdp=39.32, kg=lambda mgh: mgh, kp=-157.31, kd=-1000.0,
                  tau=tau, **HUMAN_BODY)


if __name__ == "__main__":
    for damping in (-39.32, 39.32):
        for tau in (0.05, 0.15, 1.0):
            q, R = double_root(tau, damping)
            print(f"double root of F, K_d^p = {damping}, tau = {tau}: {rhp_count(q, R, tau)} roots")
    for tau in (1e-9, 0.1, 0.5, 0.7, 1.0, 3.0):
        q, R = double_zero(tau)
        print(f"q(0) = 0 fixture, tau = {tau}: {rhp_count(q, R, tau)} roots besides 0")
