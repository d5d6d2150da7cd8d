//! The dead band ρ and the input nonlinearities g(u) and f(u) of the reduced model.

/// The dead band ρ(α) with threshold θ >= 0, paper eq. (deadband):
///
/// ρ(α) = α + θ for α <= -θ, 0 for -θ < α < θ, α - θ for α >= θ.
///
/// Continuous and piecewise linear; with θ = 0 it is the identity.
pub fn dead_band(speed: f64, threshold: f64) -> f64 {
    if speed >= threshold {
        speed - threshold
    } else if speed <= -threshold {
        speed + threshold
    } else {
        0.0
    }
}

/// g(u) = ρ(u) - u, paper eq. (g): the part of the tilt speed the estimate misses.
///
/// Equals -u inside the dead band and ∓θ outside it.
pub fn g_of_u(tilt_speed: f64, threshold: f64) -> f64 {
    dead_band(tilt_speed, threshold) - tilt_speed
}
