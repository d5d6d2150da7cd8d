//! The one-step map x(t) ↦ x(t + h) of Lemma 2, eq. (sol):
//!
//! x(t+h) = e^{Ah} x(t) + ∫_0^h e^{A(h-s)} B(u(t+s)) ds.
//!
//! B(u) = [0, f(u), g(u), u]ᵀ (paper eq. (system_mat)) is split as
//! B(u) = e_u·u + e_c·sat_θ(u) with sat_θ(u) = clamp(u, -θ, θ): since
//! g(u) = ρ(u) - u = -sat_θ(u) (paper eq. (g)) and f(u) = (K_d^a g(u) - K_d^p u)/J_B,
//! e_u = [0, -K_d^p/J_B, 0, 1]ᵀ and e_c = [0, -K_d^a/J_B, -1, 0]ᵀ.
//! The integral is taken by 4-point Gauss–Legendre quadrature on each piece of
//! the step between the instants where t ↦ B(u(t)) has a corner or a jump
//! ([`crate::kinks`]), so every piece is smooth and the rule keeps order 8.
//! For steps without such an instant all weight matrices are precomputed:
//! one step is e^{Ah}x plus four nodes' e^{A h(1-c_i)}[e_u e_c] w_i h times
//! [u_i, sat(u_i)].

use nalgebra::{Matrix4, Matrix4x2, Vector4};

use dec_model::Model;

use crate::error::SimError;
use crate::exp_table::ExpTable;
use crate::input::Input;
use crate::kinks::Kinks;
use crate::quadrature::{gauss_legendre, NODES};

/// Largest ||A||₁ · dt accepted by [`Propagator::new`]. Beyond it the output grid
/// is far coarser than the model's fastest time scale (and the e^{Aσ} table grows).
pub const MAX_SCALED_STEP: f64 = 100.0;

/// The exact (to quadrature order 8, rounding in practice) one-step map of the
/// reduced DEC model for one step size dt.
#[derive(Debug, Clone)]
pub struct Propagator {
    dt: f64,
    dead_band: f64,
    a: Matrix4<f64>,
    /// e^{A dt}.
    transition: Matrix4<f64>,
    /// [e_u e_c], the input directions.
    directions: Matrix4x2<f64>,
    nodes: [f64; NODES],
    weights: [f64; NODES],
    /// dt · w_i · e^{A dt (1 - c_i)} e_u.
    node_speed: [Vector4<f64>; NODES],
    /// dt · w_i · e^{A dt (1 - c_i)} e_c.
    node_clamped: [Vector4<f64>; NODES],
    table: ExpTable,
}

/// sat_θ(u) = clamp(u, -θ, θ), written out because `f64::clamp` panics on a NaN bound.
#[inline]
pub(crate) fn saturate(u: f64, dead_band: f64) -> f64 {
    if u > dead_band {
        dead_band
    } else if u < -dead_band {
        -dead_band
    } else {
        u
    }
}

impl Propagator {
    /// Precomputes e^{A dt}, the quadrature weight matrices and the e^{Aσ} table.
    ///
    /// Errors: dt not positive and finite ([`SimError::StepSize`]), or
    /// ||A||₁·dt > [`MAX_SCALED_STEP`] ([`SimError::StepTooLarge`]).
    pub fn new(model: &Model, dt: f64) -> Result<Self, SimError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SimError::StepSize(dt));
        }
        let a = model.a_matrix();
        let norm = a.column_iter().map(|c| c.abs().sum()).fold(0.0, f64::max);
        let scaled = norm * dt;
        if scaled.is_nan() || scaled > MAX_SCALED_STEP {
            return Err(SimError::StepTooLarge {
                dt,
                scaled,
                limit: MAX_SCALED_STEP,
            });
        }
        let p = model.params();
        let inertia = p.body.inertia;
        let speed_direction = Vector4::new(0.0, -p.passive.damping / inertia, 0.0, 1.0);
        let clamped_direction = Vector4::new(0.0, -p.controller.kd / inertia, -1.0, 0.0);
        let directions = Matrix4x2::from_columns(&[speed_direction, clamped_direction]);
        let (nodes, weights) = gauss_legendre();
        let mut node_speed = [Vector4::zeros(); NODES];
        let mut node_clamped = [Vector4::zeros(); NODES];
        for i in 0..NODES {
            let to_end = (a * (dt * (1.0 - nodes[i]))).exp() * (dt * weights[i]);
            node_speed[i] = to_end * speed_direction;
            node_clamped[i] = to_end * clamped_direction;
        }
        Ok(Self {
            dt,
            dead_band: p.sensory.dead_band,
            a,
            transition: (a * dt).exp(),
            directions,
            nodes,
            weights,
            node_speed,
            node_clamped,
            table: ExpTable::new(&a, dt, &directions),
        })
    }

    /// The step size dt in s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The dead band θ in rad/s.
    pub fn dead_band(&self) -> f64 {
        self.dead_band
    }

    /// The state matrix A.
    pub fn a_matrix(&self) -> &Matrix4<f64> {
        &self.a
    }

    /// e^{A dt}, the free-response part of one step.
    pub fn transition_matrix(&self) -> &Matrix4<f64> {
        &self.transition
    }

    /// [e_u e_c]: B(u) = e_u·u + e_c·clamp(u, -θ, θ).
    pub fn input_directions(&self) -> &Matrix4x2<f64> {
        &self.directions
    }

    /// x(t + dt) from x(t) under `input`, Lemma 2 eq. (sol).
    ///
    /// The step is split at every dead-band crossing |u| = θ and input corner or
    /// jump inside (t, t + dt). `input` should satisfy [`Input::validate`]; an
    /// invalid one gives a meaningless result but never a panic.
    pub fn step(&self, x: &Vector4<f64>, t: f64, input: &Input) -> Vector4<f64> {
        let kinks = match input.harmonic() {
            // Cheap exclusion first: |u(t+s) - u(t)| <= |amplitude|·ω·s, so when
            // u(t) is farther than that from both ±θ no crossing can occur.
            Some(h) => {
                let u0 = h.value(t);
                let reach = (h.amplitude * h.omega * self.dt).abs() * (1.0 + 1e-9) + 1e-300;
                let theta = self.dead_band;
                if theta == 0.0 || ((u0 - theta).abs() > reach && (u0 + theta).abs() > reach) {
                    Kinks::Smooth
                } else {
                    Kinks::new(input, theta)
                }
            }
            None => Kinks::new(input, self.dead_band),
        };
        self.advance(x, t, self.dt, input, &kinks)
    }

    /// x(t + len) from x(t) for 0 <= len <= dt: a partial step, e.g. to sample
    /// between grid points.
    pub fn step_partial(
        &self,
        x: &Vector4<f64>,
        t: f64,
        len: f64,
        input: &Input,
    ) -> Result<Vector4<f64>, SimError> {
        if !(0.0..=self.dt).contains(&len) {
            return Err(SimError::SampleTime {
                time: t + len,
                problem: "more than one step dt past the state given",
            });
        }
        Ok(self.advance(x, t, len, input, &Kinks::new(input, self.dead_band)))
    }

    /// One full step whose input is smooth on [t, t + dt], from the input at the
    /// quadrature nodes t + c_i dt.
    #[inline]
    pub(crate) fn smooth_step(&self, x: &Vector4<f64>, node_inputs: &[f64; NODES]) -> Vector4<f64> {
        let mut next = self.transition * x;
        let weights = self.node_speed.iter().zip(&self.node_clamped);
        for (&u, (speed, clamped)) in node_inputs.iter().zip(weights) {
            next += speed * u + clamped * saturate(u, self.dead_band);
        }
        next
    }

    /// The quadrature nodes c_i in (0, 1).
    pub(crate) fn nodes(&self) -> &[f64; NODES] {
        &self.nodes
    }

    /// x(t + len), 0 <= len <= dt, splitting at the breakpoints of `kinks`.
    pub(crate) fn advance(
        &self,
        x: &Vector4<f64>,
        t: f64,
        len: f64,
        input: &Input,
        kinks: &Kinks<'_>,
    ) -> Vector4<f64> {
        if len <= 0.0 {
            return *x;
        }
        let end = t + len;
        let first_kink = kinks.next_after(t).filter(|&k| k < end);
        if first_kink.is_none() && len == self.dt {
            let mut node_inputs = [0.0; NODES];
            for (u, c) in node_inputs.iter_mut().zip(&self.nodes) {
                *u = input.value(t + c * self.dt);
            }
            return self.smooth_step(x, &node_inputs);
        }
        let mut next = if len == self.dt {
            self.transition * x
        } else {
            self.table.exp(len) * x
        };
        // Pieces [piece_start, kink - t] in local time s ∈ [0, len].
        let mut piece_start = 0.0;
        let mut cursor = first_kink;
        while let Some(kink) = cursor {
            let local = kink - t;
            if local > piece_start && local < len {
                self.integrate_piece(&mut next, t, piece_start, local, len, input);
                piece_start = local;
            }
            // Guard against a breakpoint sequence that does not advance (possible
            // only for samples that fail validation).
            cursor = kinks.next_after(kink).filter(|&k| k > kink && k < end);
        }
        self.integrate_piece(&mut next, t, piece_start, len, len, input);
        next
    }

    /// Adds ∫_{s0}^{s1} e^{A(len - s)} B(u(t + s)) ds by Gauss–Legendre on the piece.
    fn integrate_piece(
        &self,
        acc: &mut Vector4<f64>,
        t: f64,
        s0: f64,
        s1: f64,
        len: f64,
        input: &Input,
    ) {
        let width = s1 - s0;
        if width <= 0.0 {
            return;
        }
        for i in 0..NODES {
            let s = s0 + self.nodes[i] * width;
            let u = input.value(t + s);
            let drive = self.table.drive(len - s);
            let weight = self.weights[i] * width;
            *acc += (drive.column(0) * u + drive.column(1) * saturate(u, self.dead_band)) * weight;
        }
    }
}
