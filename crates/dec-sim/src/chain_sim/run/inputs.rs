//! The input's values and jets at the instants a chain run asks for: a sinusoid's phase
//! advanced by rotation per [`Line`], the node inputs of a piece.

use super::*;

/// Which instants a sinusoid's phase is asked at ([`ChainSimulation::sin_cos`]): the
/// present (the run's t) or τ_1 back (module 1's delayed input). Each advances by whole
/// substeps between its asks, so each remembers its last instant.
#[derive(Clone, Copy)]
pub(super) enum Line {
    Now = 0,
    Delayed = 1,
}

impl ChainSimulation<'_> {
    /// The input's jets [u, u̇, ü] and ρ_1's at `t` on the branch holding at `reference`
    /// (zero before the run); `line`: whether `t` is the present or τ_1 back ([`Line`]).
    pub(super) fn input_jets(&self, t: f64, reference: f64, line: Line) -> ([f64; 3], [f64; 3]) {
        if reference < self.t_start {
            return ([0.0; 3], [0.0; 3]);
        }
        let (u, u_reference) = match self.harmonic {
            Some(hm) => {
                let (s, c) = self.sin_cos(t, line);
                let (trig, slope) = if hm.sine { (s, c) } else { (c, -s) };
                let (a, w) = (hm.amplitude, hm.omega);
                let u = hm.offset + a * trig;
                // The branch of ρ_1 that holds at `reference` (no kink lies between it and
                // t) is the one of u(t) unless u(t) is at ±θ_1 (then t is the kink).
                let theta = self.maps.first_dead_band;
                let u_reference = if (u.abs() - theta).abs() > 1e-9 * (theta + u.abs()) {
                    u
                } else {
                    let (s, c) = (hm.omega * reference + hm.phase).sin_cos();
                    hm.offset + a * if hm.sine { s } else { c }
                };
                ([u, a * w * slope, -a * w * w * trig], u_reference)
            }
            None => (
                input_jet(self.input, t, reference),
                self.input.value(reference),
            ),
        };
        let band = dead_band_jet(u, self.maps.first_dead_band, u_reference);
        (u, band)
    }

    /// sin and cos of the sinusoid's phase ω t + φ on `line`, which remembers the last
    /// instant asked (a substep's end is the next one's start). An instant a whole substep
    /// after the remembered one (to 1e-9 h) is reached by rotating that one's phase by ω h
    /// and then by the small remainder ε = ω (t − t₀ − h) (sin ε = ε and cos ε = 1 to
    /// ε²/2 ≤ 1e-16 ε); after [`RESYNC`] rotations the phase is evaluated directly again, so
    /// the rotations' rounding (an ulp each) stays below the rounding of ω t + φ itself
    /// (ω t ulp(1) at the run's times).
    pub(super) fn sin_cos(&self, t: f64, line: Line) -> (f64, f64) {
        let slot = &self.trig_cache[line as usize];
        let (t0, s0, c0, age) = slot.get();
        if t0 == t {
            return (s0, c0);
        }
        let hm = self.harmonic.expect("sin_cos is only asked for a sinusoid");
        let h = self.h;
        let (s, c, age) = if age < RESYNC && ((t - t0) - h).abs() <= 1e-9 * h {
            let (cr, sr) = self.step_rotation;
            let (s1, c1) = (s0 * cr + c0 * sr, c0 * cr - s0 * sr);
            let eps = hm.omega * ((t - t0) - h);
            (s1 + eps * c1, c1 - eps * s1, age + 1)
        } else {
            let (s, c) = (hm.omega * t + hm.phase).sin_cos();
            (s, c, 0)
        };
        slot.set((t, s, c, age));
        (s, c)
    }

    /// A sinusoid's values at the piece's nodes, now and τ_1 earlier, by rotating the phase
    /// at the piece's start (two sin_cos a piece instead of eight cos); `None` for the
    /// other inputs.
    pub(super) fn node_inputs(
        &self,
        p: f64,
        len: f64,
        whole: bool,
    ) -> Option<([f64; NODES], [f64; NODES])> {
        let hm = self.harmonic?;
        let computed;
        let rotation = if whole {
            &self.node_rotation
        } else {
            computed = std::array::from_fn(|i| {
                let (s, c) = (hm.omega * self.nodes[i] * len).sin_cos();
                (c, s)
            });
            &computed
        };
        let at = |t0: f64, line: Line| -> [f64; NODES] {
            let (s, c) = self.sin_cos(t0, line);
            std::array::from_fn(|i| {
                let (cr, sr) = rotation[i];
                let trig = if hm.sine {
                    s * cr + c * sr
                } else {
                    c * cr - s * sr
                };
                hm.offset + hm.amplitude * trig
            })
        };
        let then = if self.maps.input_delay > 0.0 {
            at(p - self.maps.input_delay, Line::Delayed)
        } else {
            [0.0; NODES]
        };
        Some((at(p, Line::Now), then))
    }
}
