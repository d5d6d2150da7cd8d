//! One piece of a chain run: the variation-of-constants step by Gauss–Legendre, whole
//! substeps by their cached or folded maps, shorter pieces by one Taylor series.

use super::*;

/// e^{A s} row-major (nalgebra's scaling and squaring).
pub(super) fn expm(a: &[f64], dim: usize, s: f64) -> Vec<f64> {
    let m = DMatrix::from_row_slice(dim, dim, a) * s;
    let e = m.exp();
    let mut out = vec![0.0; dim * dim];
    for r in 0..dim {
        for c in 0..dim {
            out[r * dim + c] = e[(r, c)];
        }
    }
    out
}

/// The maps of one piece length: e^{A L} and L w_i e^{A L (1 − c_i)}.
pub(super) fn piece_maps(
    a: &[f64],
    dim: usize,
    len: f64,
    nodes: &[f64; NODES],
    weights: &[f64; NODES],
) -> WholeStep {
    let transition = expm(a, dim, len);
    let nodes = std::array::from_fn(|i| {
        let mut e = expm(a, dim, len * (1.0 - nodes[i]));
        for v in &mut e {
            *v *= len * weights[i];
        }
        e
    });
    WholeStep { transition, nodes }
}

impl ChainSimulation<'_> {
    /// X(p + len) from X(p) = `x` in `regime` (the piece's branches by its midpoint).
    pub(super) fn propagate(&self, x: &[f64], p: f64, len: f64, regime: usize) -> Vec<f64> {
        let mut out = vec![0.0; self.maps.dim];
        self.propagate_into(x, p, len, regime, &mut out, false);
        out
    }

    /// [`Self::propagate`] into `out` (dim); `aligned`: the delayed forcing at the nodes is
    /// the one [`Self::fill_aligned`] prepared for this piece.
    pub(super) fn propagate_into(
        &self,
        x: &[f64],
        p: f64,
        len: f64,
        regime: usize,
        out: &mut [f64],
        aligned: bool,
    ) {
        let dim = self.maps.dim;
        let maps_owned;
        let r = &self.regimes[regime];
        let whole = self.is_whole(len);
        if let (true, true, Some(folded)) = (aligned, whole, &r.folded) {
            self.folded_step(folded, x, p, len, out);
            return;
        }
        let step: &WholeStep = match (&r.whole, &r.power_sizes) {
            (Some(w), _) if whole => w,
            (_, Some(sizes)) => {
                self.propagate_series(x, p, len, regime, sizes, out, aligned);
                return;
            }
            _ => {
                maps_owned = piece_maps(&r.a, dim, len, &self.nodes, &self.weights);
                &maps_owned
            }
        };
        out.iter_mut().for_each(|v| *v = 0.0);
        mat_vec_add(&step.transition, x, out);
        let mid = p + 0.5 * len;
        let mut f_buffer = [0.0; MAX_DIM];
        let f = &mut f_buffer[..dim];
        let given = self.node_inputs(p, len, whole);
        for i in 0..NODES {
            let at_node = given.map(|(now, then)| (now[i], then[i]));
            let source = if aligned {
                DelayedSource::Node(i)
            } else {
                DelayedSource::History
            };
            self.forcing(p + self.nodes[i] * len, mid, regime, 1, f, at_node, source);
            mat_vec_add(&step.nodes[i], f, out);
        }
    }

    /// [`Self::propagate_into`] on a piece of a cached regime shorter than a substep, with
    /// the transition and the node maps summed as one Taylor series:
    /// e^{A L} x + Σ_i L w_i e^{A L (1 − c_i)} F_i = Σ_k (L^k / k!) A^k v_k with
    /// v_k = x + Σ_i L w_i (1 − c_i)^k F_i, by Horner's rule
    /// (w_K = v_K, w_{k−1} = v_{k−1} + (L / k) A w_k), K + 1 the terms [`taylor_terms`]
    /// keeps: K products A w instead of the five maps' matrices.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn propagate_series(
        &self,
        x: &[f64],
        p: f64,
        len: f64,
        regime: usize,
        sizes: &[f64],
        out: &mut [f64],
        aligned: bool,
    ) {
        let dim = self.maps.dim;
        let mid = p + 0.5 * len;
        let mut f_buffer = [[0.0; MAX_DIM]; NODES];
        let given = self.node_inputs(p, len, false);
        for (i, f) in f_buffer.iter_mut().enumerate() {
            let at_node = given.map(|(now, then)| (now[i], then[i]));
            let source = if aligned {
                DelayedSource::Node(i)
            } else {
                DelayedSource::History
            };
            self.forcing(
                p + self.nodes[i] * len,
                mid,
                regime,
                1,
                &mut f[..dim],
                at_node,
                source,
            );
        }
        let terms = taylor_terms(sizes, dim, len);
        // scales[k][i] = L w_i (1 − c_i)^k.
        let mut scales = [[0.0; NODES]; TAYLOR_DEGREE + 1];
        scales[0] = std::array::from_fn(|i| len * self.weights[i]);
        for k in 1..terms {
            scales[k] = std::array::from_fn(|i| scales[k - 1][i] * (1.0 - self.nodes[i]));
        }
        let a = &self.regimes[regime].a_columns;
        let mut buffers = [[0.0; MAX_DIM]; 3];
        let [w, v, scaled] = &mut buffers;
        let (mut w, mut v, scaled) = (&mut w[..dim], &mut v[..dim], &mut scaled[..dim]);
        for k in (0..terms).rev() {
            v.copy_from_slice(x);
            for (f, &s) in f_buffer.iter().zip(&scales[k]) {
                axpy(s, &f[..dim], v);
            }
            if k + 1 < terms {
                let step = len / (k + 1) as f64;
                for (o, wi) in scaled.iter_mut().zip(w.iter()) {
                    *o = step * wi;
                }
                add_columns(a, scaled, v);
            }
            std::mem::swap(&mut w, &mut v);
        }
        out.copy_from_slice(w);
    }

    /// X(p + h) = G k for a whole aligned substep ([`FoldedStep`]).
    pub(super) fn folded_step(
        &self,
        folded: &FoldedStep,
        x: &[f64],
        p: f64,
        len: f64,
        out: &mut [f64],
    ) {
        let mut k_buffer = self.scratch_fold.borrow_mut();
        let k = &mut *k_buffer;
        let dim = x.len();
        k.resize(folded.columns.len() / padded(dim), 0.0);
        k[..dim].copy_from_slice(x);
        k[dim] = 1.0;
        let mid = p + 0.5 * len;
        let maps = &self.maps;
        let delay = maps.input_delay;
        let theta = maps.first_dead_band;
        // The input now and τ_1 back at the nodes (zero before the run).
        let (now, then) = self.node_inputs(p, len, true).unwrap_or_else(|| {
            let at = |t: f64| std::array::from_fn(|i| self.input.value(t + self.nodes[i] * len));
            (
                at(p),
                if delay > 0.0 {
                    at(p - delay)
                } else {
                    [0.0; NODES]
                },
            )
        });
        let now_on = mid >= self.t_start;
        let then_on = delay > 0.0 && mid - delay >= self.t_start;
        let (inputs, rest) = k[dim + 1..].split_at_mut(4 * NODES);
        for ((slot, &now), &then) in inputs.chunks_exact_mut(4).zip(&now).zip(&then) {
            let now = if now_on { now } else { 0.0 };
            let then = if then_on { then } else { 0.0 };
            slot.copy_from_slice(&[now, dead_band(now, theta), then, dead_band(then, theta)]);
        }
        let aligned = self.aligned.borrow();
        for (slot, block) in rest
            .chunks_exact_mut(NODES)
            .zip(aligned.chunks_exact(BLOCK))
        {
            slot.copy_from_slice(&block[..NODES]);
        }
        padded_columns_product(&folded.columns, k, out);
    }
}
