//! The forcing F of a chain run's regime and the jets [X, X′, X″, X‴] it gives, the delayed
//! part read from the history or from the aligned block of the piece being taken.

use super::*;

impl ChainSimulation<'_> {
    /// F and, when `order` is 3, F′ and F″ at `t` (branches and history pieces by
    /// `reference`), for `regime`, into `out` (3 slices of dim).
    ///
    /// `given`: u(t) and u(t − τ_1) when the caller has them (order 1 only).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn forcing(
        &self,
        t: f64,
        reference: f64,
        regime: usize,
        order: usize,
        out: &mut [f64],
        given: Option<(f64, f64)>,
        source: DelayedSource,
    ) {
        let dim = self.maps.dim;
        out.iter_mut().for_each(|v| *v = 0.0);
        let (f0, rest) = out.split_at_mut(dim);
        f0.copy_from_slice(&self.regimes[regime].c);
        let (u, band) = if order == 1 {
            if reference < self.t_start {
                ([0.0; 3], [0.0; 3])
            } else {
                let u = given.map_or_else(|| self.input.value(t), |g| g.0);
                (
                    [u, 0.0, 0.0],
                    [dead_band(u, self.maps.first_dead_band), 0.0, 0.0],
                )
            }
        } else {
            self.input_jets(t, reference, Line::Now)
        };
        let maps = &self.maps;
        let mut parts: [&mut [f64]; 3] = if order == 1 {
            [f0, &mut [], &mut []]
        } else {
            let (f1, f2) = rest.split_at_mut(dim);
            [f0, f1, &mut f2[..dim]]
        };
        for j in 0..order {
            axpy(u[j], &maps.b_u, parts[j]);
            axpy(band[j], &maps.b_rho, parts[j]);
        }
        if maps.input_delay > 0.0 {
            let d = maps.input_delay;
            let (u, band) = if order == 1 {
                if reference - d < self.t_start {
                    ([0.0; 3], [0.0; 3])
                } else {
                    let u = given.map_or_else(|| self.input.value(t - d), |g| g.1);
                    (
                        [u, 0.0, 0.0],
                        [dead_band(u, maps.first_dead_band), 0.0, 0.0],
                    )
                }
            } else {
                self.input_jets(t - d, reference - d, Line::Delayed)
            };
            for j in 0..order {
                axpy(u[j], &maps.b1_u, parts[j]);
                axpy(band[j], &maps.b1_rho, parts[j]);
            }
        }
        if maps.delays.is_empty() {
            return;
        }
        if !matches!(source, DelayedSource::History) {
            let aligned = self.aligned.borrow();
            let mut offset = 0;
            for rows in &self.delayed_rows {
                let r = rows.len();
                let block = &aligned[offset..offset + BLOCK * r];
                offset += BLOCK * r;
                for (j, part) in parts.iter_mut().enumerate().take(order) {
                    let slot = match source {
                        DelayedSource::Node(i) => i,
                        DelayedSource::Start => 7 + j,
                        _ => 4 + j,
                    };
                    for (a, &row) in rows.iter().enumerate() {
                        part[row] += block[a * BLOCK + slot];
                    }
                }
            }
            return;
        }
        let mut past_buffer = self.scratch_past.borrow_mut();
        let past = &mut past_buffer[..3 * dim];
        for ((delay, _), a) in maps.delayed.iter().zip(&self.delayed_sparse) {
            let (tp, rp) = (t - delay, reference - delay);
            let regime_then = self.past_into(tp, rp, order, past);
            for j in 0..order {
                a.mul_add(&past[j * dim..(j + 1) * dim], parts[j]);
            }
            let sides = &self.regimes[regime_then].sides;
            for (m, &s) in maps.upper.iter().zip(sides) {
                if m.delay != *delay {
                    continue;
                }
                let open = f64::from(s.abs());
                for j in 0..order {
                    let mut z = open * past[j * dim + m.support_rate];
                    if j == 0 {
                        z -= f64::from(s) * m.dead_band;
                    }
                    axpy(z, &m.torque, parts[j]);
                }
            }
        }
    }

    /// [`Self::forcing`] of order 3 at the end of the piece [`Self::fill_aligned`] prepared,
    /// in one pass over the rows.
    pub(super) fn end_forcing(&self, t: f64, reference: f64, regime: usize, out: &mut [f64]) {
        let dim = self.maps.dim;
        let maps = &self.maps;
        let (u, band) = self.input_jets(t, reference, Line::Now);
        let (ud, band_d) = if maps.input_delay > 0.0 {
            self.input_jets(
                t - maps.input_delay,
                reference - maps.input_delay,
                Line::Delayed,
            )
        } else {
            ([0.0; 3], [0.0; 3])
        };
        let c = &self.regimes[regime].c;
        for (j, part) in out.chunks_exact_mut(dim).enumerate() {
            let constant = if j == 0 { 1.0 } else { 0.0 };
            for r in 0..dim {
                part[r] = constant * c[r]
                    + u[j] * maps.b_u[r]
                    + band[j] * maps.b_rho[r]
                    + ud[j] * maps.b1_u[r]
                    + band_d[j] * maps.b1_rho[r];
            }
        }
        let aligned = self.aligned.borrow();
        let mut offset = 0;
        for rows in &self.delayed_rows {
            let r = rows.len();
            let block = &aligned[offset..offset + BLOCK * r];
            offset += BLOCK * r;
            for (j, part) in out.chunks_exact_mut(dim).enumerate() {
                for (a, &row) in rows.iter().enumerate() {
                    part[row] += block[a * BLOCK + 4 + j];
                }
            }
        }
    }

    /// X (and X′, X″ if `order` is 3) at the past instant `t` (piece by `reference`) into
    /// `out`; returns the regime that held there.
    pub(super) fn past_into(&self, t: f64, reference: f64, order: usize, out: &mut [f64]) -> usize {
        let dim = self.maps.dim;
        match self.history.at(reference) {
            Past::Before => {
                out[..dim].copy_from_slice(&self.x0);
                out[dim..].iter_mut().for_each(|v| *v = 0.0);
                self.initial_regime
            }
            Past::In(piece) => {
                if order == 1 {
                    piece.value_into(&self.unit, t, &mut out[..dim]);
                } else {
                    let (v, rest) = out.split_at_mut(dim);
                    let (d1, d2) = rest.split_at_mut(dim);
                    piece.jets_into(&self.unit, t, v, d1, &mut d2[..dim]);
                }
                piece.regime
            }
        }
    }

    /// [X, X′, X″, X‴] at `t` for state `x` in `regime` (one-sided by `reference`).
    pub(super) fn jets_at(&self, t: f64, x: &[f64], regime: usize, reference: f64) -> Jets {
        let mut jets = vec![0.0; 4 * self.maps.dim];
        self.jets_into(t, x, regime, reference, &mut jets, DelayedSource::History);
        jets
    }

    /// [`Self::jets_at`] into `jets` (4 dim), the delayed forcing from `source`.
    pub(super) fn jets_into(
        &self,
        t: f64,
        x: &[f64],
        regime: usize,
        reference: f64,
        jets: &mut [f64],
        source: DelayedSource,
    ) {
        let dim = self.maps.dim;
        if matches!(source, DelayedSource::End) {
            match dim {
                4 => return self.end_jets_fixed::<4, 4>(t, x, regime, reference, jets),
                7 => return self.end_jets_fixed::<7, 8>(t, x, regime, reference, jets),
                10 => return self.end_jets_fixed::<10, 12>(t, x, regime, reference, jets),
                _ => {}
            }
        }
        let mut f_buffer = self.scratch_jets.borrow_mut();
        let f = &mut f_buffer[..3 * dim];
        if matches!(source, DelayedSource::End) {
            self.end_forcing(t, reference, regime, f);
        } else {
            self.forcing(t, reference, regime, 3, f, None, source);
        }
        let a = &self.regimes[regime].a_columns;
        // By derivative first (each X⁽ʲ⁺¹⁾ = A_s X⁽ʲ⁾ + F⁽ʲ⁾ a column sum), then by component.
        let mut by_derivative = [0.0; 4 * MAX_DIM];
        let by_derivative = &mut by_derivative[..4 * dim];
        by_derivative[..dim].copy_from_slice(x);
        for j in 0..3 {
            let (lower, upper) = by_derivative.split_at_mut((j + 1) * dim);
            let prev = &lower[j * dim..];
            let next = &mut upper[..dim];
            next.copy_from_slice(&f[j * dim..(j + 1) * dim]);
            add_columns(a, prev, next);
        }
        for (i, component) in jets.chunks_exact_mut(4).enumerate() {
            for (k, v) in component.iter_mut().enumerate() {
                *v = by_derivative[k * dim + i];
            }
        }
    }

    /// [`Self::jets_into`] at the end of the piece [`Self::fill_aligned`] prepared
    /// ([`Self::end_forcing`], then X⁽ʲ⁺¹⁾ = A_s X⁽ʲ⁾ + F⁽ʲ⁾) for a state of `D` entries, the
    /// same sums in the same order on arrays of compile-time length `P` = [`padded`]`(D)`
    /// whose padding lanes stay exactly zero.
    pub(super) fn end_jets_fixed<const D: usize, const P: usize>(
        &self,
        t: f64,
        x: &[f64],
        regime: usize,
        reference: f64,
        jets: &mut [f64],
    ) {
        let mut prev = [0.0; P];
        prev[..D].copy_from_slice(&x[..D]);
        let derivatives = with_avx!(self.end_jets_body::<D, P>(t, &prev, regime, reference));
        let (jets, _) = jets.as_chunks_mut::<4>();
        let jets: &mut [[f64; 4]; D] = jets.try_into().expect("D components");
        for (i, component) in jets.iter_mut().enumerate() {
            *component = [
                x[i],
                derivatives[0][i],
                derivatives[1][i],
                derivatives[2][i],
            ];
        }
    }

    /// X′, X″, X‴ on all `P` lanes (returned whole, so that LLVM keeps each column whole
    /// vectors), from X padded.
    #[inline(always)]
    pub(super) fn end_jets_body<const D: usize, const P: usize>(
        &self,
        t: f64,
        x: &[f64; P],
        regime: usize,
        reference: f64,
    ) -> [[f64; P]; 3] {
        let maps = &self.maps;
        let (u, band) = self.input_jets(t, reference, Line::Now);
        let (ud, band_d) = if maps.input_delay > 0.0 {
            self.input_jets(
                t - maps.input_delay,
                reference - maps.input_delay,
                Line::Delayed,
            )
        } else {
            ([0.0; 3], [0.0; 3])
        };
        let r = &self.regimes[regime];
        let c: &[f64; P] = r.c_padded[..].try_into().expect("P entries");
        let (inputs, _) = self.inputs_padded.as_chunks::<P>();
        let [b_u, b_rho, b1_u, b1_rho]: &[[f64; P]; 4] =
            inputs.try_into().expect("four input columns");
        let (a, _) = r.a_padded.as_chunks::<P>();
        let a: &[[f64; P]; D] = a.try_into().expect("D columns");
        let aligned = self.aligned.borrow();
        let mut prev = *x;
        let mut out = [[0.0; P]; 3];
        for (j, out) in out.iter_mut().enumerate() {
            let constant = if j == 0 { 1.0 } else { 0.0 };
            let mut next: [f64; P] = std::array::from_fn(|i| {
                constant * c[i]
                    + u[j] * b_u[i]
                    + band[j] * b_rho[i]
                    + ud[j] * b1_u[i]
                    + band_d[j] * b1_rho[i]
            });
            for (&row, block) in self
                .delayed_rows_flat
                .iter()
                .zip(aligned.chunks_exact(BLOCK))
            {
                next[row] += block[4 + j];
            }
            for c in 0..D {
                for i in 0..P {
                    next[i] += prev[c] * a[c][i];
                }
            }
            *out = next;
            prev = next;
        }
        out
    }
}
