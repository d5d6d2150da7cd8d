//! Running the propagator over a grid t_k = t_start + k·dt, k = 0..=steps,
//! without I/O: step by step, as an iterator of rows, sampled at chosen times,
//! or straight to the end. Memory stays constant however long the run.

use nalgebra::Vector4;

use crate::error::{finite, SimError};
use crate::input::{Harmonic, Input};
use crate::kinks::Kinks;
use crate::propagator::Propagator;
use crate::quadrature::NODES;

/// How often (in steps) the rotation recurrence for cos/sin is reset from the
/// exact trigonometric values, so that its rounding drift stays near 1e-14.
const RESYNC_STEPS: u64 = 256;

/// Relative slack, in units of dt, by which samples may fall short of the run's ends.
const COVER_SLACK: f64 = 1e-9;

/// One output row: time, input and state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// t in s.
    pub t: f64,
    /// u(t), the platform tilt speed in rad/s.
    pub u: f64,
    /// x(t) = [α_BS, α̇_BS, α̂_BS, α_FS] (rad, rad/s, rad, rad).
    pub state: Vector4<f64>,
}

/// Input values at the quadrature nodes of full steps, computed incrementally.
#[derive(Debug, Clone)]
enum Drive {
    /// Evaluate [`Input::value`] at each node.
    Direct,
    /// cos/sin of the phase ψ_k = ω t_k + φ advanced by rotation, so that a step
    /// costs a few multiplications instead of four trigonometric calls.
    Rotating {
        harmonic: Harmonic,
        cos_phase: f64,
        sin_phase: f64,
        /// cos, sin of ω·dt.
        step_rotation: (f64, f64),
        /// cos, sin of ω·c_i·dt.
        node_rotation: [(f64, f64); NODES],
    },
}

/// A run of the propagator over the grid t_k = t_start + k·dt, k = 0..=steps.
///
/// As an [`Iterator`] it yields `steps + 1` rows, the initial one first.
///
/// ```
/// use dec_model::Model;
/// use dec_sim::{Input, Propagator, Simulation};
/// use nalgebra::Vector4;
///
/// let model = Model::human();
/// let propagator = Propagator::new(&model, 0.001)?;
/// let input = Input::Cosine { amplitude: 0.1, frequency: 10.0, phase: 0.0, offset: 0.0 };
/// let run = Simulation::new(&propagator, &input, Vector4::zeros(), 0.0, 1000)?;
/// let last = run.last().expect("a run has at least one row");
/// assert!((last.t - 1.0).abs() < 1e-12);
/// # Ok::<(), dec_sim::SimError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Simulation<'a> {
    propagator: &'a Propagator,
    input: &'a Input,
    kinks: Kinks<'a>,
    drive: Drive,
    t_start: f64,
    steps: u64,
    done: u64,
    state: Vector4<f64>,
    /// The first breakpoint after the current time (∞ if none).
    next_kink: f64,
    /// Whether the iterator has yielded the initial row.
    started: bool,
}

impl<'a> Simulation<'a> {
    /// A run from `x0` at `t_start` for `steps` steps of the propagator's dt.
    ///
    /// Validates the input ([`Input::validate`]), `x0` and `t_start` (finite),
    /// that samples cover [t_start, t_start + steps·dt], and that a sinusoid's
    /// ω·dt <= π.
    pub fn new(
        propagator: &'a Propagator,
        input: &'a Input,
        x0: Vector4<f64>,
        t_start: f64,
        steps: u64,
    ) -> Result<Self, SimError> {
        input.validate()?;
        for (i, v) in x0.iter().enumerate() {
            finite(&format!("x0[{i}]"), *v)?;
        }
        if !t_start.is_finite() {
            return Err(SimError::StartTime(t_start));
        }
        let dt = propagator.dt();
        let t_end = t_start + steps as f64 * dt;
        if let Input::Samples { t, .. } = input {
            let (first, last) = (t[0], t[t.len() - 1]);
            let slack = COVER_SLACK * dt;
            if first > t_start + slack || last < t_end - slack {
                return Err(SimError::SamplesDoNotCover {
                    start: t_start,
                    end: t_end,
                    first,
                    last,
                });
            }
        }
        let drive = match input.harmonic() {
            Some(h) => {
                if h.omega * dt > std::f64::consts::PI {
                    return Err(SimError::FrequencyTooHigh {
                        frequency: h.omega,
                        dt,
                    });
                }
                let mut node_rotation = [(1.0, 0.0); NODES];
                for (rot, c) in node_rotation.iter_mut().zip(propagator.nodes()) {
                    let (s, co) = (h.omega * c * dt).sin_cos();
                    *rot = (co, s);
                }
                let (s, c) = (h.omega * dt).sin_cos();
                let (sin_phase, cos_phase) = (h.omega * t_start + h.phase).sin_cos();
                Drive::Rotating {
                    harmonic: h,
                    cos_phase,
                    sin_phase,
                    step_rotation: (c, s),
                    node_rotation,
                }
            }
            None => Drive::Direct,
        };
        let kinks = Kinks::new(input, propagator.dead_band());
        let next_kink = kinks.next_after(t_start).unwrap_or(f64::INFINITY);
        Ok(Self {
            propagator,
            input,
            kinks,
            drive,
            t_start,
            steps,
            done: 0,
            state: x0,
            next_kink,
            started: false,
        })
    }

    /// The current time t_k = t_start + k·dt, s.
    pub fn time(&self) -> f64 {
        self.time_at(self.done)
    }

    fn time_at(&self, k: u64) -> f64 {
        self.t_start + k as f64 * self.propagator.dt()
    }

    /// The time of the last grid point, t_start + steps·dt, s.
    pub fn end_time(&self) -> f64 {
        self.time_at(self.steps)
    }

    /// The current state x(t_k).
    pub fn state(&self) -> Vector4<f64> {
        self.state
    }

    /// Steps taken so far, k.
    pub fn steps_done(&self) -> u64 {
        self.done
    }

    /// Steps in the whole run.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The current row (t_k, u(t_k), x(t_k)).
    pub fn row(&self) -> Row {
        let t = self.time();
        Row {
            t,
            u: self.input.value(t),
            state: self.state,
        }
    }

    /// Takes one step and returns the new row, or `None` at the end of the run.
    pub fn step(&mut self) -> Option<Row> {
        if self.done >= self.steps {
            return None;
        }
        self.started = true;
        self.advance_one();
        Some(self.row())
    }

    /// Runs to the end and returns the final row.
    pub fn run_to_end(&mut self) -> Row {
        self.started = true;
        while self.done < self.steps {
            self.advance_one();
        }
        self.row()
    }

    /// Rows at the given times, which must not decrease and must lie in
    /// [current time, end time]. Between grid points the state comes from a
    /// partial step of the same propagator; the run itself stays on its grid
    /// (it ends at the grid point at or before the last time asked for).
    pub fn sample_at(&mut self, times: &[f64]) -> Result<Vec<Row>, SimError> {
        let dt = self.propagator.dt();
        let mut previous = self.time();
        let end = self.end_time();
        let mut rows = Vec::with_capacity(times.len());
        for &time in times {
            if !time.is_finite() {
                return Err(SimError::SampleTime {
                    time,
                    problem: "not a finite number",
                });
            }
            if time < previous {
                return Err(SimError::SampleTime {
                    time,
                    problem: "before the current time or an earlier sample time",
                });
            }
            if time > end + COVER_SLACK * dt {
                return Err(SimError::SampleTime {
                    time,
                    problem: "after the end of the run",
                });
            }
            previous = time;
            while self.done < self.steps && self.time_at(self.done + 1) <= time {
                self.advance_one();
            }
            let t = self.time();
            let len = (time - t).clamp(0.0, dt);
            let state = self
                .propagator
                .advance(&self.state, t, len, self.input, &self.kinks);
            rows.push(Row {
                t: time,
                u: self.input.value(time),
                state,
            });
        }
        self.started = true;
        Ok(rows)
    }

    fn advance_one(&mut self) {
        let k = self.done;
        let t = self.time_at(k);
        let dt = self.propagator.dt();
        let smooth = self.next_kink >= t + dt;
        let next_state = match (&mut self.drive, smooth) {
            (
                Drive::Rotating {
                    harmonic,
                    cos_phase,
                    sin_phase,
                    node_rotation,
                    ..
                },
                true,
            ) => {
                let mut node_inputs = [0.0; NODES];
                for (u, &(c, s)) in node_inputs.iter_mut().zip(node_rotation.iter()) {
                    // trig(ψ + δ) from trig(ψ) and the node's rotation δ = ω c_i dt.
                    let trig = if harmonic.sine {
                        *sin_phase * c + *cos_phase * s
                    } else {
                        *cos_phase * c - *sin_phase * s
                    };
                    *u = harmonic.offset + harmonic.amplitude * trig;
                }
                self.propagator.smooth_step(&self.state, &node_inputs)
            }
            (Drive::Direct, true) => {
                let mut node_inputs = [0.0; NODES];
                for (u, c) in node_inputs.iter_mut().zip(self.propagator.nodes()) {
                    *u = self.input.value(t + c * dt);
                }
                self.propagator.smooth_step(&self.state, &node_inputs)
            }
            (_, false) => {
                let next = self
                    .propagator
                    .advance(&self.state, t, dt, self.input, &self.kinks);
                let t_next = self.time_at(k + 1);
                self.next_kink = self.kinks.next_after(t_next).unwrap_or(f64::INFINITY);
                next
            }
        };
        self.state = next_state;
        self.done = k + 1;
        let t_now = self.time_at(self.done);
        if let Drive::Rotating {
            harmonic,
            cos_phase,
            sin_phase,
            step_rotation: (c, s),
            ..
        } = &mut self.drive
        {
            if self.done.checked_rem(RESYNC_STEPS) == Some(0) {
                let psi = harmonic.omega * t_now + harmonic.phase;
                (*sin_phase, *cos_phase) = psi.sin_cos();
            } else {
                let (co, si) = (*cos_phase, *sin_phase);
                *cos_phase = co * *c - si * *s;
                *sin_phase = si * *c + co * *s;
            }
        }
    }
}

impl Iterator for Simulation<'_> {
    type Item = Row;

    fn next(&mut self) -> Option<Row> {
        if !self.started {
            self.started = true;
            return Some(self.row());
        }
        self.step()
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = (self.steps - self.done + u64::from(!self.started)) as usize;
        (left, Some(left))
    }
}
