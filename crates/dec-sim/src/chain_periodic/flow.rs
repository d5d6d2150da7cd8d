//! The chain's flow on a uniform grid with its exact tangent (`docs/multilink.md`, "The
//! period map").
//!
//! The state at the start of a cycle is the history segment X(−H h), …, X(0) on the grid
//! t_j = j h (H h ≥ τ_max plus the interpolation stencil). On each grid step, between the
//! input's kinks, their delayed copies, the delayed copies of past state events and the
//! state events themselves (σ′_k = ±θ_k, located on the propagated solution to 1e-13 s),
//! the sides s_k of the upper dead bands are fixed and the flow is the
//! variation-of-constants step of [`crate::chain_sim`]'s regime,
//!
//! X(p + L) = e^{A_s L} X(p) + L Σ_i w_i e^{A_s L (1 − c_i)} F(p + c_i L),
//!
//! (4-point Gauss–Legendre), F = c_s + b_u u + b_ρ ρ_1(u) + Σ_d A_d X(t − τ_d) +
//! Σ_k g_k ρ_k(φ′_{k−1}(t − τ_k)) + b1_u u(t − τ_1) + b1_ρ ρ_1(u(t − τ_1)), the delayed
//! states read off the grid by 6-point Lagrange interpolation (order 6).
//!
//! **Tangent.** The same steps applied to δX with F replaced by its derivative,
//! δF = Σ_d A_d δX(t − τ_d) + Σ_k g_k ρ_k′ δφ′_{k−1}(t − τ_k) (ρ_k′ = 1 outside the band,
//! 0 inside), with the sides of the orbit: the exact derivative of the discrete map between
//! events. At an event the saltation matrix S = I + (f⁺ − f⁻) ∇gᵀ / (∇gᵀ f⁻) is the
//! identity, because the dead band is continuous: at φ′_{k−1} = ±θ_k the affine pieces
//! z_k = |s_k| φ′_{k−1} − s_k θ_k of both sides are 0, so f⁺ = f⁻ (Leine & Nijmeijer 2004,
//! §7.1, for the saltation matrix of a continuous piecewise-smooth vector field). The
//! event-time correction therefore vanishes, and the tangent of a step cut at an event is
//! the product of its two pieces' tangents.

use std::collections::HashMap;

use dec_model::cancel::Cancel;
use dec_model::dead_band;
use dec_signal::prts::PrtsStimulus;

use crate::chain_sim::maps::{side, ChainMaps};
use crate::quadrature::{gauss_legendre, NODES};

/// Points of the Lagrange stencil that reads delayed states off the grid.
pub(crate) const STENCIL: usize = 6;

/// A periodic tilt speed u(t) (or none).
#[derive(Debug, Clone)]
pub(crate) enum Forcing {
    /// u = 0 (the autonomous flow).
    Zero,
    /// A PRTS, periodic with its cycle.
    Prts(PrtsStimulus),
    /// u = U cos(ω t + φ).
    Cosine {
        amplitude: f64,
        omega: f64,
        phase: f64,
    },
}

impl Forcing {
    /// u(t), continued periodically before 0.
    pub fn u(&self, t: f64) -> f64 {
        match self {
            Forcing::Zero => 0.0,
            Forcing::Prts(p) => {
                let t = t.rem_euclid(p.cycle());
                p.tilt_speed(t)
            }
            Forcing::Cosine {
                amplitude,
                omega,
                phase,
            } => amplitude * (omega * t + phase).cos(),
        }
    }

    /// The tilt φ_0(t) = ∫_0^t u (the PRTS's tilt from 0; U/ω sin for the cosine, whose
    /// integral from 0 differs by a constant, which does not move the rates).
    pub fn tilt(&self, t: f64) -> f64 {
        match self {
            Forcing::Zero => 0.0,
            Forcing::Prts(p) => p.tilt(t.rem_euclid(p.cycle())),
            Forcing::Cosine {
                amplitude,
                omega,
                phase,
            } => amplitude / omega * (omega * t + phase).sin(),
        }
    }

    /// The instants in (a, b) where u jumps or ρ_1(u) has a corner (u = ±θ_1).
    pub fn kinks(&self, a: f64, b: f64, theta: f64, out: &mut Vec<f64>) {
        match self {
            Forcing::Zero => {}
            Forcing::Prts(p) => {
                let d = p.state_duration;
                let mut m = (a / d).floor() + 1.0;
                while m * d < b {
                    if m * d > a {
                        out.push(m * d);
                    }
                    m += 1.0;
                }
            }
            Forcing::Cosine {
                amplitude,
                omega,
                phase,
            } => {
                if theta <= 0.0 || theta >= amplitude.abs() {
                    return;
                }
                let r = (theta / amplitude.abs()).acos();
                for base in [r, -r, std::f64::consts::PI - r, r - std::f64::consts::PI] {
                    // ω t + φ = base + 2π n
                    let period = std::f64::consts::TAU / omega;
                    let t0 = (base - phase) / omega;
                    let mut n = ((a - t0) / period).floor();
                    loop {
                        let t = t0 + n * period;
                        if t >= b {
                            break;
                        }
                        if t > a {
                            out.push(t);
                        }
                        n += 1.0;
                    }
                }
            }
        }
    }
}

/// The maps of one regime at the whole step h.
#[derive(Debug, Clone)]
struct RegimeMaps {
    a: Vec<f64>,
    c: Vec<f64>,
    whole: Maps,
}

/// e^{A L} and L w_i e^{A L (1 − c_i)}.
#[derive(Debug, Clone)]
struct Maps {
    transition: Vec<f64>,
    nodes: [Vec<f64>; NODES],
}

/// e^{A s} by scaling and squaring of the degree-16 Taylor polynomial (‖A s‖₁ scaled to at
/// most 1/2: truncation below 1e-20 relative), on row-major slices.
fn expm(a: &[f64], dim: usize, s: f64) -> Vec<f64> {
    let norm = (0..dim)
        .map(|c| (0..dim).map(|r| a[r * dim + c].abs()).sum::<f64>())
        .fold(0.0, f64::max)
        * s.abs();
    let squarings = if norm > 0.5 {
        (norm / 0.5).log2().ceil() as i32
    } else {
        0
    };
    let scale = s / 2f64.powi(squarings);
    let m: Vec<f64> = a.iter().map(|v| v * scale).collect();
    // Horner: I + M (I + M/2 (I + M/3 (...))).
    let mut e = vec![0.0; dim * dim];
    for i in 0..dim {
        e[i * dim + i] = 1.0;
    }
    let mut tmp = vec![0.0; dim * dim];
    for k in (1..=16).rev() {
        // e ← I + (M e) / k
        crate::chain_sim::kernels::mat_mul(&m, &e, dim, &mut tmp);
        for v in &mut tmp {
            *v /= k as f64;
        }
        for i in 0..dim {
            tmp[i * dim + i] += 1.0;
        }
        std::mem::swap(&mut e, &mut tmp);
    }
    for _ in 0..squarings {
        crate::chain_sim::kernels::mat_mul(&e, &e, dim, &mut tmp);
        std::mem::swap(&mut e, &mut tmp);
    }
    e
}

fn maps_of(a: &[f64], dim: usize, len: f64, nodes: &[f64; NODES], weights: &[f64; NODES]) -> Maps {
    Maps {
        transition: expm(a, dim, len),
        nodes: std::array::from_fn(|i| {
            let mut m = expm(a, dim, len * (1.0 - nodes[i]));
            for v in &mut m {
                *v *= len * weights[i];
            }
            m
        }),
    }
}

fn mat_vec_add(m: &[f64], x: &[f64], out: &mut [f64]) {
    let dim = x.len();
    for (r, o) in out.iter_mut().enumerate() {
        let row = &m[r * dim..(r + 1) * dim];
        *o += row.iter().zip(x).map(|(a, b)| a * b).sum::<f64>();
    }
}

/// A state event: joint `joint` (0-based, ≥ 1) switched to `side` at `t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Event {
    pub t: f64,
    pub joint: usize,
    pub side: i8,
}

/// The grid flow of one chain under one forcing.
#[derive(Debug, Clone)]
pub(crate) struct Flow {
    pub maps: ChainMaps,
    pub forcing: Forcing,
    pub h: f64,
    /// Grid points before t = 0 in the history (indices −hist..=0 are the cycle's start).
    pub hist: usize,
    /// Every distinct delay at which a past state enters F (A_d's and the upper τ_k > 0).
    delays: Vec<f64>,
    nodes: [f64; NODES],
    weights: [f64; NODES],
    regimes: Vec<RegimeMaps>,
    regime_index: HashMap<Vec<i8>, usize>,
    /// Stops a run early when cancelled (checked every [`CANCEL_STRIDE`] steps): the run
    /// then ends where it stopped and its caller, which holds the same token, discards it.
    pub cancel: Cancel,
}

/// Grid steps between two looks at [`Flow::cancel`] in a run.
const CANCEL_STRIDE: usize = 256;

/// A run's grid values (index j + hist is t_j = j h) with their tangents, the values at
/// the cuts inside grid steps (knots) and the instants where the state has a corner or a
/// jump in a higher derivative (breaks: the input's kinks and their delayed copies, the
/// state events and theirs).
#[derive(Debug, Clone)]
pub(crate) struct Run {
    pub hist: usize,
    pub h: f64,
    pub x: Vec<Vec<f64>>,
    pub dx: Option<Vec<Vec<f64>>>,
    pub events: Vec<Event>,
    knots: Vec<(f64, Vec<f64>, Option<Vec<f64>>)>,
    breaks: Vec<f64>,
}

#[derive(Debug, Clone, Copy)]
enum Node {
    Grid(isize),
    Knot(usize),
}

impl Run {
    fn node_time(&self, n: Node) -> f64 {
        match n {
            Node::Grid(i) => i as f64 * self.h,
            Node::Knot(k) => self.knots[k].0,
        }
    }

    fn value(&self, n: Node) -> &[f64] {
        match n {
            Node::Grid(i) => &self.x[(i + self.hist as isize) as usize],
            Node::Knot(k) => &self.knots[k].1,
        }
    }

    fn tangent(&self, n: Node) -> &[f64] {
        match n {
            Node::Grid(i) => {
                &self.dx.as_ref().expect("a tangent run")[(i + self.hist as isize) as usize]
            }
            Node::Knot(k) => self.knots[k].2.as_ref().expect("a tangent run"),
        }
    }

    /// Up to [`STENCIL`] nodes nearest to s on the smooth interval between the breaks
    /// around s, none after grid index `newest`; with their Lagrange weights and the weights'
    /// derivatives in s.
    fn stencil(&self, s: f64, newest: isize) -> (Vec<Node>, Vec<f64>, Vec<f64>) {
        let h = self.h;
        let oldest = -(self.hist as isize);
        let at = self.breaks.partition_point(|&b| b <= s + 1e-12 * h);
        let mut lo = if at > 0 {
            self.breaks[at - 1]
        } else {
            f64::NEG_INFINITY
        };
        let hi = self.breaks.get(at).copied().unwrap_or(f64::INFINITY);
        if (s - lo).abs() <= 1e-12 * h {
            // s is a break: read it from the left, where the past lies.
            lo = if at > 1 {
                self.breaks[at - 2]
            } else {
                f64::NEG_INFINITY
            };
        }
        let mut cand: Vec<(f64, Node)> = Vec::with_capacity(2 * STENCIL + 4);
        let centre = (s / h).round() as isize;
        for i in centre - STENCIL as isize..=centre + STENCIL as isize {
            if i < oldest || i > newest {
                continue;
            }
            let t = i as f64 * h;
            if t < lo - 1e-12 * h || t > hi + 1e-12 * h {
                continue;
            }
            cand.push(((t - s).abs(), Node::Grid(i)));
        }
        let first = self.knots.partition_point(|k| k.0 < s - STENCIL as f64 * h);
        for (k, knot) in self.knots.iter().enumerate().skip(first) {
            let t = knot.0;
            if t > s + STENCIL as f64 * h || t > newest as f64 * h {
                break;
            }
            if t < lo - 1e-12 * h || t > hi + 1e-12 * h {
                continue;
            }
            let grid = (t / h).round();
            if (t - grid * h).abs() <= 1e-9 * h {
                continue;
            }
            cand.push(((t - s).abs(), Node::Knot(k)));
        }
        if cand.len() < 2 {
            // Too few nodes on this side of a break: read across it.
            cand.clear();
            for i in centre - STENCIL as isize..=centre + STENCIL as isize {
                if i >= oldest && i <= newest {
                    cand.push(((i as f64 * h - s).abs(), Node::Grid(i)));
                }
            }
        }
        cand.sort_by(|a, b| a.0.total_cmp(&b.0));
        cand.truncate(STENCIL);
        let nodes: Vec<Node> = cand.iter().map(|c| c.1).collect();
        let ts: Vec<f64> = nodes.iter().map(|&n| (self.node_time(n) - s) / h).collect();
        let m = ts.len();
        let mut w = vec![0.0; m];
        let mut dw = vec![0.0; m];
        for k in 0..m {
            let mut num = 1.0;
            let mut den = 1.0;
            for l in 0..m {
                if l != k {
                    num *= -ts[l];
                    den *= ts[k] - ts[l];
                }
            }
            w[k] = num / den;
            let mut d = 0.0;
            for l in 0..m {
                if l == k {
                    continue;
                }
                let mut p = 1.0;
                for (q, tq) in ts.iter().enumerate() {
                    if q != k && q != l {
                        p *= -tq;
                    }
                }
                d += p;
            }
            dw[k] = d / den / h;
        }
        (nodes, w, dw)
    }

    /// The uniform 6-point stencil around s when it lies within the grid read so far and
    /// no break falls strictly inside it: its first index and weights.
    fn uniform(&self, s: f64, newest: isize) -> Option<(isize, [f64; STENCIL])> {
        let h = self.h;
        let i0 = (s / h).floor() as isize - (STENCIL as isize / 2 - 1);
        let i1 = i0 + STENCIL as isize - 1;
        if i0 < -(self.hist as isize) || i1 > newest {
            return None;
        }
        let (a, b) = (i0 as f64 * h, i1 as f64 * h);
        let at = self.breaks.partition_point(|&t| t <= a + 1e-12 * h);
        if self.breaks.get(at).is_some_and(|&t| t < b - 1e-12 * h) {
            return None;
        }
        let x = s / h - i0 as f64;
        let mut w = [0.0; STENCIL];
        for (k, wk) in w.iter_mut().enumerate() {
            let mut num = 1.0;
            let mut den = 1.0;
            for m in 0..STENCIL {
                if m != k {
                    num *= x - m as f64;
                    den *= k as f64 - m as f64;
                }
            }
            *wk = num / den;
        }
        Some((i0, w))
    }

    /// X(s) (and δX(s)) by the stencil, reading no grid index after `newest`.
    pub fn read(&self, s: f64, newest: isize, out: &mut [f64], dout: Option<&mut [f64]>) {
        if let Some((i0, w)) = self.uniform(s, newest) {
            out.iter_mut().for_each(|o| *o = 0.0);
            for (k, wk) in w.iter().enumerate() {
                let v = &self.x[(i0 + k as isize + self.hist as isize) as usize];
                for (o, x) in out.iter_mut().zip(v) {
                    *o += wk * x;
                }
            }
            if let (Some(d), Some(dx)) = (dout, self.dx.as_ref()) {
                d.iter_mut().for_each(|o| *o = 0.0);
                for (k, wk) in w.iter().enumerate() {
                    let v = &dx[(i0 + k as isize + self.hist as isize) as usize];
                    for (o, x) in d.iter_mut().zip(v) {
                        *o += wk * x;
                    }
                }
            }
            return;
        }
        let (nodes, w, _) = self.stencil(s, newest);
        out.iter_mut().for_each(|o| *o = 0.0);
        for (n, wk) in nodes.iter().zip(&w) {
            for (o, x) in out.iter_mut().zip(self.value(*n)) {
                *o += wk * x;
            }
        }
        if let Some(d) = dout {
            d.iter_mut().for_each(|o| *o = 0.0);
            for (n, wk) in nodes.iter().zip(&w) {
                for (o, x) in d.iter_mut().zip(self.tangent(*n)) {
                    *o += wk * x;
                }
            }
        }
    }

    /// X(s), δX(s) (if a tangent run) and X′(s) from the interpolant.
    pub fn read_with_slope(&self, s: f64, newest: isize) -> (Vec<f64>, Option<Vec<f64>>, Vec<f64>) {
        let dim = self.x[0].len();
        let (nodes, w, dw) = self.stencil(s, newest);
        let mut x = vec![0.0; dim];
        let mut slope = vec![0.0; dim];
        for ((n, wk), dk) in nodes.iter().zip(&w).zip(&dw) {
            for ((o, sl), v) in x.iter_mut().zip(slope.iter_mut()).zip(self.value(*n)) {
                *o += wk * v;
                *sl += dk * v;
            }
        }
        let dx = self.dx.as_ref().map(|_| {
            let mut d = vec![0.0; dim];
            for (n, wk) in nodes.iter().zip(&w) {
                for (o, v) in d.iter_mut().zip(self.tangent(*n)) {
                    *o += wk * v;
                }
            }
            d
        });
        (x, dx, slope)
    }

    /// The instants of the events in [end − reach, end], shifted by −end: the prior
    /// events of a run that starts where this one ends.
    pub fn events_before(&self, end: f64, reach: f64) -> Vec<f64> {
        self.events
            .iter()
            .filter(|e| e.t >= end - reach && e.t <= end)
            .map(|e| e.t - end)
            .collect()
    }

    fn add_break(&mut self, t: f64) {
        let at = self.breaks.partition_point(|&b| b < t);
        if self.breaks.get(at).is_some_and(|&b| (b - t).abs() <= 1e-13) {
            return;
        }
        self.breaks.insert(at, t);
    }
}

impl Flow {
    /// The flow with grid step `h`, the history long enough for every delay.
    pub fn new(maps: ChainMaps, forcing: Forcing, h: f64) -> Self {
        let mut delays: Vec<f64> = maps.delays.clone();
        for m in &maps.upper {
            if m.delay > 0.0 {
                delays.push(m.delay);
            }
        }
        if maps.input_delay > 0.0 {
            delays.push(maps.input_delay);
        }
        delays.sort_by(f64::total_cmp);
        delays.dedup();
        let reach = delays.last().copied().unwrap_or(0.0);
        let hist = if reach > 0.0 {
            (reach / h).ceil() as usize + STENCIL
        } else {
            0
        };
        let (nodes, weights) = gauss_legendre();
        Self {
            maps,
            forcing,
            h,
            hist,
            delays,
            nodes,
            weights,
            regimes: Vec::new(),
            regime_index: HashMap::new(),
            cancel: Cancel::never(),
        }
    }

    pub fn dim(&self) -> usize {
        self.maps.dim
    }

    /// How far back a run reads: the history segment and the longest delay.
    pub fn reach(&self) -> f64 {
        (self.hist + STENCIL) as f64 * self.h + self.delays.last().copied().unwrap_or(0.0)
    }

    fn regime(&mut self, sides: &[i8]) -> usize {
        if let Some(&i) = self.regime_index.get(sides) {
            return i;
        }
        let (a, c) = self.maps.regime(sides);
        let whole = maps_of(&a, self.maps.dim, self.h, &self.nodes, &self.weights);
        self.regimes.push(RegimeMaps { a, c, whole });
        self.regime_index
            .insert(sides.to_vec(), self.regimes.len() - 1);
        self.regimes.len() - 1
    }

    /// The forcing F (and, with a tangent, δF) at time t, reading the past off `run`
    /// (grid indices ≤ `newest`; the tilt from the stimulus itself).
    #[allow(clippy::too_many_arguments, clippy::needless_range_loop)]
    fn forcing_at(
        &self,
        t: f64,
        c: &[f64],
        run: &Run,
        newest: isize,
        f: &mut [f64],
        df: Option<&mut [f64]>,
        scratch: &mut [f64],
    ) {
        let m = &self.maps;
        let theta1 = m.first_dead_band;
        let u = self.forcing.u(t);
        let dim = f.len();
        for i in 0..dim {
            f[i] = c[i] + m.b_u[i] * u + m.b_rho[i] * dead_band(u, theta1);
        }
        let tangent = df.is_some();
        let mut df = df;
        if let Some(d) = df.as_deref_mut() {
            d.iter_mut().for_each(|v| *v = 0.0);
        }
        let (past, dpast) = scratch.split_at_mut(dim);
        for (delay, a) in &m.delayed {
            run.read(t - delay, newest, past, tangent.then_some(&mut *dpast));
            past[dim - 1] = self.forcing.tilt(t - delay);
            mat_vec_add(a, past, f);
            if let Some(d) = df.as_deref_mut() {
                dpast[dim - 1] = 0.0;
                mat_vec_add(a, dpast, d);
            }
        }
        for up in &m.upper {
            if up.delay <= 0.0 {
                continue;
            }
            run.read(t - up.delay, newest, past, tangent.then_some(&mut *dpast));
            let y = past[up.support_rate];
            let z = dead_band(y, up.dead_band);
            for (fi, g) in f.iter_mut().zip(&up.torque) {
                *fi += g * z;
            }
            if let Some(d) = df.as_deref_mut() {
                if up.dead_band == 0.0 || y.abs() > up.dead_band {
                    let dy = dpast[up.support_rate];
                    for (di, g) in d.iter_mut().zip(&up.torque) {
                        *di += g * dy;
                    }
                }
            }
        }
        if m.input_delay > 0.0 {
            let ud = self.forcing.u(t - m.input_delay);
            let rd = dead_band(ud, theta1);
            for i in 0..dim {
                f[i] += m.b1_u[i] * ud + m.b1_rho[i] * rd;
            }
        }
    }

    /// One piece [p, p + len] with fixed `sides` from (x_p, dx_p).
    #[allow(clippy::too_many_arguments)]
    fn piece(
        &mut self,
        sides: &[i8],
        p: f64,
        len: f64,
        xp: &[f64],
        dxp: Option<&[f64]>,
        run: &Run,
        newest: isize,
    ) -> (Vec<f64>, Option<Vec<f64>>) {
        let dim = self.maps.dim;
        // A whole grid step is h by construction ((j + 1) h − j h rounds off it).
        let whole = (len - self.h).abs() <= 1e-9 * self.h;
        let index = self.regime(sides);
        let partial =
            (!whole).then(|| maps_of(&self.regimes[index].a, dim, len, &self.nodes, &self.weights));
        let regime = &self.regimes[index];
        let maps = partial.as_ref().unwrap_or(&regime.whole);
        let mut out = vec![0.0; dim];
        mat_vec_add(&maps.transition, xp, &mut out);
        let mut dout = dxp.map(|d| {
            let mut o = vec![0.0; dim];
            mat_vec_add(&maps.transition, d, &mut o);
            o
        });
        let mut f = vec![0.0; dim];
        let mut df = vec![0.0; dim];
        let mut scratch = vec![0.0; 2 * dim];
        for i in 0..NODES {
            let t = p + self.nodes[i] * len;
            self.forcing_at(
                t,
                &regime.c,
                run,
                newest,
                &mut f,
                dout.as_ref().map(|_| df.as_mut_slice()),
                &mut scratch,
            );
            mat_vec_add(&maps.nodes[i], &f, &mut out);
            if let Some(o) = dout.as_mut() {
                mat_vec_add(&maps.nodes[i], &df, o);
            }
        }
        (out, dout)
    }

    /// The input's breaks in [a, b]: its kinks and their copies at every delay.
    fn input_breaks(&self, a: f64, b: f64) -> Vec<f64> {
        let reach = self.delays.last().copied().unwrap_or(0.0);
        let theta1 = self.maps.first_dead_band;
        let mut kinks = Vec::new();
        self.forcing
            .kinks(a - reach - self.h, b + self.h, theta1, &mut kinks);
        let mut out: Vec<f64> = kinks.clone();
        for d in &self.delays {
            out.extend(kinks.iter().map(|t| t + d));
        }
        out.retain(|&t| t >= a - self.h && t <= b + self.h);
        out.sort_by(f64::total_cmp);
        out.dedup_by(|p, q| (*p - *q).abs() <= 1e-13);
        out
    }

    /// Runs `steps` grid steps from the history `start` (hist + 1 states, t_{−hist}..t_0)
    /// with the optional tangent `dstart` (same layout). `prior_events` are the instants of
    /// the state events before 0 (on a periodic orbit, the previous cycle's), breaks of the
    /// history with their delayed copies. With `replay` (the events of a run from the
    /// same start) the bands switch at those instants instead of being located again: a
    /// tangent run along a known orbit.
    pub fn run(
        &mut self,
        start: &[Vec<f64>],
        dstart: Option<&[Vec<f64>]>,
        steps: usize,
        prior_events: &[f64],
        replay: Option<&[Event]>,
    ) -> Run {
        let dim = self.maps.dim;
        let h = self.h;
        let mut x: Vec<Vec<f64>> = Vec::with_capacity(self.hist + 1 + steps);
        x.extend(start.iter().cloned());
        let dx: Option<Vec<Vec<f64>>> = dstart.map(|d| {
            let mut v = Vec::with_capacity(self.hist + 1 + steps);
            v.extend(d.iter().cloned());
            v
        });
        let breaks = self.input_breaks(-(self.hist as f64) * h, steps as f64 * h);
        let mut run = Run {
            hist: self.hist,
            h,
            x,
            dx,
            events: Vec::new(),
            knots: Vec::new(),
            breaks,
        };
        let upper: Vec<(usize, f64)> = self
            .maps
            .upper
            .iter()
            .map(|m| (m.support_rate, m.dead_band))
            .collect();
        for &t in prior_events {
            run.add_break(t);
            for d in &self.delays {
                run.add_break(t + d);
            }
        }
        let x_init = run.x[self.hist].clone();
        let mut sides: Vec<i8> = upper.iter().map(|&(r, th)| side(x_init[r], th)).collect();
        let delays = self.delays.clone();
        let mut cuts = Vec::new();
        let mut replayed = 0usize;
        for j in 0..steps as isize {
            if (j as usize).is_multiple_of(CANCEL_STRIDE) && self.cancel.is_cancelled() {
                break;
            }
            let a = j as f64 * h;
            let b = (j + 1) as f64 * h;
            cuts.clear();
            let from = run.breaks.partition_point(|&t| t <= a + 1e-13);
            for &t in &run.breaks[from..] {
                if t >= b - 1e-13 {
                    break;
                }
                cuts.push(t);
            }
            if let Some(rep) = replay {
                for e in &rep[replayed..] {
                    if e.t >= b - 1e-13 {
                        break;
                    }
                    if e.t > a + 1e-13 {
                        cuts.push(e.t);
                    }
                }
                cuts.sort_by(f64::total_cmp);
            }
            cuts.push(b);
            let idx = j + self.hist as isize;
            let mut xp = run.x[idx as usize].clone();
            let mut dxp = run.dx.as_ref().map(|d| d[idx as usize].clone());
            let mut p = a;
            let mut stalls = 0;
            let mut k = 0;
            while k < cuts.len() {
                let q = cuts[k];
                let len = q - p;
                if len <= 1e-13 {
                    k += 1;
                    continue;
                }
                let (xq, dxq) = self.piece(&sides, p, len, &xp, dxp.as_deref(), &run, j);
                // The earliest band this piece crosses, if any.
                let mut first: Option<(f64, usize, i8)> = None;
                if replay.is_none() && stalls < 4 {
                    for (m, &(r, th)) in upper.iter().enumerate() {
                        if th == 0.0 || side(xq[r], th) == sides[m] {
                            continue;
                        }
                        let level = match sides[m] {
                            1 => th,
                            -1 => -th,
                            _ => th.copysign(xq[r]),
                        };
                        let new_side = if sides[m] != 0 {
                            0
                        } else if level > 0.0 {
                            1
                        } else {
                            -1
                        };
                        let tau = self.locate(&sides, p, len, &xp, &run, j, r, level);
                        if first.is_none_or(|(t0, ..)| tau < t0) {
                            first = Some((tau, m, new_side));
                        }
                    }
                }
                let (t_end, xe, dxe) = match first {
                    Some((tau, _, _)) if tau < len * (1.0 - 1e-12) => {
                        let (xe, dxe) = self.piece(&sides, p, tau, &xp, dxp.as_deref(), &run, j);
                        stalls = if tau <= 1e-13 { stalls + 1 } else { 0 };
                        (p + tau, xe, dxe)
                    }
                    _ => {
                        k += 1;
                        stalls = 0;
                        (q, xq, dxq)
                    }
                };
                xp = xe;
                dxp = dxe;
                p = t_end;
                let mut switches: Vec<(usize, i8)> =
                    first.map(|(_, m, s)| (m, s)).into_iter().collect();
                if let Some(rep) = replay {
                    while replayed < rep.len() && rep[replayed].t <= p + 1e-13 {
                        let e = rep[replayed];
                        replayed += 1;
                        switches.push((e.joint - 1, e.side));
                    }
                }
                for (m, new_side) in switches {
                    sides[m] = new_side;
                    run.events.push(Event {
                        t: p,
                        joint: m + 1,
                        side: new_side,
                    });
                    run.add_break(p);
                    for d in &delays {
                        run.add_break(p + d);
                    }
                    // A delayed copy inside this step cuts it too.
                    for d in &delays {
                        let t = p + d;
                        if t > p + 1e-13 && t < b - 1e-13 {
                            let at = cuts.partition_point(|&c| c < t);
                            cuts.insert(at, t);
                        }
                    }
                }
                if b - p > 1e-13 {
                    run.knots.push((p, xp.clone(), dxp.clone()));
                }
            }
            debug_assert_eq!(xp.len(), dim);
            run.x.push(xp);
            if let (Some(d), Some(v)) = (run.dx.as_mut(), dxp) {
                d.push(v);
            }
        }
        run
    }

    /// The length σ ∈ (0, len] at which φ′_{k−1} (index `r`) reaches `level` on the piece
    /// from (p, xp): Illinois false position on the propagated solution to 1e-13 s.
    #[allow(clippy::too_many_arguments)]
    fn locate(
        &mut self,
        sides: &[i8],
        p: f64,
        len: f64,
        xp: &[f64],
        run: &Run,
        newest: isize,
        r: usize,
        level: f64,
    ) -> f64 {
        let g0 = xp[r] - level;
        let (xq, _) = self.piece(sides, p, len, xp, None, run, newest);
        let g1 = xq[r] - level;
        if g0 == 0.0 {
            return 0.0;
        }
        if g0.signum() == g1.signum() {
            return len;
        }
        let (mut lo, mut hi, mut glo, mut ghi) = (0.0, len, g0, g1);
        let mut last = 0i8;
        for _ in 0..100 {
            let mut s = (lo * ghi - hi * glo) / (ghi - glo);
            if !(s > lo && s < hi) {
                s = 0.5 * (lo + hi);
            }
            let (xs, _) = self.piece(sides, p, s, xp, None, run, newest);
            let gs = xs[r] - level;
            if gs == 0.0 {
                return s;
            }
            if gs.signum() == glo.signum() {
                lo = s;
                glo = gs;
                if last == -1 {
                    ghi *= 0.5;
                }
                last = -1;
            } else {
                hi = s;
                ghi = gs;
                if last == 1 {
                    glo *= 0.5;
                }
                last = 1;
            }
            if hi - lo <= 1e-13 {
                break;
            }
        }
        // The crossing lies in [lo, hi]; cut at hi so the new side holds from there.
        hi
    }
}
