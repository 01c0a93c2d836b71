//! Exact simulation on a uniform grid: zero-order-hold steps between input changes, split
//! exactly at input edges that fall between grid points.
//!
//! The hot loop is *lifted*: over a run of constant input it computes eight outputs at a
//! time from one state, y_{k+j} = C·Φ^j·x_k + c_j (j = 0..7), and advances the state by
//! x_{k+8} = Φ^8·x_k + g_8. The eight dot products are independent, so the loop is limited by
//! arithmetic throughput instead of the latency of the recursion; the state is kept every
//! eight samples (a checkpoint) and any x_k is recovered from the checkpoint before it.

// Index loops over small fixed-size arrays are the clearest form of these kernels.
#![allow(clippy::needless_range_loop)]

use nalgebra::DMatrix;

use super::signal::Signal;
use super::ss::{Discrete, StateSpace};
use crate::error::{Error, Param, Result, SignalName};

/// Refuse grids above this many samples (≈ 12 bytes each with the checkpoints of a
/// five-state system: 240 MB): the caller asked for something absurd.
pub const MAX_SAMPLES: usize = 20_000_000;

/// The most samples of all the trajectories of one run together (e.g. `step --all`): the
/// same 20,000,000 (≈ 240 MB), checked before anything is allocated.
pub const RUN_SAMPLE_BUDGET: usize = MAX_SAMPLES;

/// Samples computed per lifted block.
const LIFT: usize = 8;

/// Blocks between two checkpoints of the state.
const CHECK_EVERY: usize = 2;

/// A uniform time grid t_k = k·h, k = 0..samples−1, h = t_final/(samples − 1), with
/// t_final finite and > 0 and 2 ≤ samples ≤ [`MAX_SAMPLES`] (built only by [`Grid::new`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    t_final: f64,
    samples: usize,
}

impl Grid {
    /// A validated grid.
    pub fn new(t_final: f64, samples: usize) -> Result<Grid> {
        if !(t_final.is_finite() && t_final > 0.0) {
            return Err(Error::invalid(
                Param::TFinal,
                t_final,
                "must be a finite duration > 0",
            ));
        }
        if !(2..=MAX_SAMPLES).contains(&samples) {
            return Err(Error::invalid(
                Param::Samples,
                samples,
                format!("must be in [2, {MAX_SAMPLES}]"),
            ));
        }
        // The step must be a normal float, or the sample times collapse onto 0
        // (5e-324 s over 1000 samples: every row at t = 0).
        let h = t_final / (samples - 1) as f64;
        if h.is_nan() || h < f64::MIN_POSITIVE {
            return Err(Error::invalid(
                Param::TFinal,
                format!("{t_final:e} s"),
                format!(
                    "at least {:e} s with {samples} samples (a sample step of at least the smallest normal float, {:e} s)",
                    f64::MIN_POSITIVE * (samples - 1) as f64,
                    f64::MIN_POSITIVE
                ),
            ));
        }
        Ok(Grid { t_final, samples })
    }

    /// Last time, s.
    pub fn t_final(&self) -> f64 {
        self.t_final
    }

    /// Number of samples (≥ 2).
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// The step h.
    pub fn step(&self) -> f64 {
        self.t_final / (self.samples - 1) as f64
    }

    /// Time of sample k.
    pub fn time(&self, k: usize) -> f64 {
        // samples ≥ 2 (Grid::new): no overflow, unlike k + 1 at k = usize::MAX.
        if k == self.samples - 1 {
            self.t_final
        } else {
            k as f64 * self.step()
        }
    }
}

/// States kept along the trajectory: at sample `k[i]` the state was `x[i·n..(i+1)·n]` and
/// the input `inputs[u[i]]` was held from there to the next checkpoint.
#[derive(Debug, Clone, PartialEq, Default)]
struct Checkpoints {
    n: usize,
    k: Vec<usize>,
    x: Vec<f64>,
    u: Vec<u32>,
    inputs: Vec<Vec<f64>>,
}

impl Checkpoints {
    /// Start a run of constant input `u`; returns its index.
    fn input(&mut self, u: &[f64]) -> u32 {
        if self.inputs.last().is_none_or(|last| last.as_slice() != u) {
            self.inputs.push(u.to_vec());
        }
        (self.inputs.len() - 1) as u32
    }

    fn push(&mut self, k: usize, x: &[f64], u: u32) {
        self.k.push(k);
        self.x.extend_from_slice(x);
        self.u.push(u);
    }
}

/// A simulated trajectory (built only by [`simulate`], so its grid, outputs, inputs and
/// states always agree).
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    grid: Grid,
    y: Vec<Vec<f64>>,
    inputs: Vec<Signal>,
    system: StateSpace,
    discrete: Discrete,
    checkpoints: Checkpoints,
}

impl Trajectory {
    /// The grid.
    pub fn grid(&self) -> Grid {
        self.grid
    }

    /// The requested outputs, one vector per output (in the order asked), each
    /// `grid().samples()` long.
    pub fn y(&self) -> &[Vec<f64>] {
        &self.y
    }

    /// The input signals.
    pub fn inputs(&self) -> &[Signal] {
        &self.inputs
    }

    /// The realisation that was simulated (ramp integrators added), for continuous-time
    /// evaluation between samples.
    pub fn system(&self) -> &StateSpace {
        &self.system
    }

    /// Sample times.
    pub fn times(&self) -> Vec<f64> {
        (0..self.grid.samples).map(|k| self.grid.time(k)).collect()
    }

    /// Time of sample k.
    pub fn time(&self, k: usize) -> f64 {
        self.grid.time(k)
    }

    /// The trajectory of the same system with input `input` (a step or zero) multiplied by
    /// `a`: exact for a linear system from rest (outputs, states and inputs scale by `a`).
    /// Refuses an input the system does not have, leaving the trajectory unchanged.
    pub fn scale(&mut self, input: usize, a: f64) -> Result<()> {
        if input >= self.inputs.len() {
            return Err(Error::invalid(
                Param::Input,
                input,
                format!("the system has {} input(s)", self.inputs.len()),
            ));
        }
        if a == 1.0 {
            return Ok(());
        }
        for y in &mut self.y {
            y.iter_mut().for_each(|v| *v *= a);
        }
        self.checkpoints.x.iter_mut().for_each(|v| *v *= a);
        for u in &mut self.checkpoints.inputs {
            u.iter_mut().for_each(|v| *v *= a);
        }
        if let Some(Signal::Step { amplitude, .. }) = self.inputs.get_mut(input) {
            *amplitude *= a;
        }
        Ok(())
    }

    /// The values of input `i` at the sample times, as held from each sample on (ramps as
    /// ramps). Refuses an input the system does not have.
    pub fn input_values(&self, i: usize) -> Result<Vec<f64>> {
        let h = self.grid.step();
        let Some(s) = self.inputs.get(i) else {
            return Err(Error::invalid(
                Param::Input,
                i,
                format!("the system has {} input(s)", self.inputs.len()),
            ));
        };
        Ok((0..self.grid.samples)
            .map(|k| {
                let t = self.grid.time(k);
                if s.is_ramp() {
                    s.value(t, h)
                } else {
                    s.value(t + 0.5 * h, h)
                }
            })
            .collect())
    }

    /// The state x_k and the (driving) input held over [t_k, t_{k+1}) (for a step with an
    /// input edge inside, the input held at its midpoint). A `k` past the last sample is
    /// read as the last sample (the trajectory holds no state beyond its grid).
    pub fn state(&self, k: usize) -> (Vec<f64>, Vec<f64>) {
        let k = k.min(self.grid.samples - 1);
        let cp = &self.checkpoints;
        let i = cp.k.partition_point(|&c| c <= k).saturating_sub(1);
        let n = cp.n;
        let u = &cp.inputs[cp.u[i] as usize];
        let mut x = cp.x[i * n..(i + 1) * n].to_vec();
        if cp.k[i] < k {
            let phi: Vec<f64> = (0..n * n)
                .map(|e| self.discrete.phi[(e / n, e % n)])
                .collect();
            let g: Vec<f64> = (0..n)
                .map(|r| {
                    u.iter()
                        .enumerate()
                        .map(|(j, uj)| self.discrete.gamma[(r, j)] * uj)
                        .sum()
                })
                .collect();
            let mut nx = vec![0.0; n];
            for _ in cp.k[i]..k {
                for ((v, row), gr) in nx.iter_mut().zip(phi.chunks_exact(n)).zip(&g) {
                    *v = gr + row.iter().zip(&x).map(|(a, b)| a * b).sum::<f64>();
                }
                x.copy_from_slice(&nx);
            }
        }
        (x, u.clone())
    }
}

/// Simulate `ss` from rest for the inputs (one signal per input), recording `outputs`
/// (indices into the outputs of `ss`).
pub fn simulate(
    ss: &StateSpace,
    inputs: &[Signal],
    grid: Grid,
    outputs: &[usize],
) -> Result<Trajectory> {
    check_simulation(ss, inputs, outputs)?;
    // Ramps enter through integrators: a step of the slope into the integrator is exact.
    let mut sys = ss.clone();
    for (j, s) in inputs.iter().enumerate() {
        if s.is_ramp() {
            sys = sys.with_input_integrator(j)?;
        }
    }
    let h = grid.step();
    let disc = sys.discretize(h);
    let lifted = Lifted::new(&disc, outputs);
    let mut breaks: Vec<f64> = Vec::new();
    for s in inputs {
        breaks.extend(s.breakpoints(grid.t_final)?);
    }
    breaks.sort_by(f64::total_cmp);
    breaks.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * h.max(a.abs()));
    let mut run = Run {
        sys: &sys,
        inputs,
        grid,
        h,
        tol: 1e-9 * h,
        breaks: &breaks,
        next_break: 0,
        x: vec![0.0; sys.states()],
        y: outputs.iter().map(|_| vec![0.0; grid.samples]).collect(),
        checkpoints: Checkpoints {
            n: sys.states(),
            ..Checkpoints::default()
        },
    };
    run.all(&lifted);
    let Run { y, checkpoints, .. } = run;
    Ok(Trajectory {
        grid,
        y,
        inputs: inputs.to_vec(),
        system: sys,
        discrete: disc,
        checkpoints,
    })
}

/// One signal per input, every output recorded one the system has, every signal valid.
fn check_simulation(ss: &StateSpace, inputs: &[Signal], outputs: &[usize]) -> Result<()> {
    if inputs.len() != ss.inputs() {
        return Err(Error::invalid(
            Param::Inputs,
            inputs.len(),
            format!("the system has {} input(s)", ss.inputs()),
        ));
    }
    if let Some(&o) = outputs.iter().find(|&&o| o >= ss.outputs()) {
        return Err(Error::invalid(
            Param::Output,
            o,
            format!("the system has {} output(s)", ss.outputs()),
        ));
    }
    for (i, s) in inputs.iter().enumerate() {
        s.validate(SignalName::Input(i))?;
    }
    Ok(())
}

/// A simulation in progress: the state, the recorded outputs and checkpoints so far, and the
/// next input edge.
struct Run<'a> {
    /// The system simulated (ramp integrators added).
    sys: &'a StateSpace,
    inputs: &'a [Signal],
    grid: Grid,
    h: f64,
    /// Edges within this of a grid time are on it.
    tol: f64,
    /// The input edges, sorted and deduplicated.
    breaks: &'a [f64],
    next_break: usize,
    x: Vec<f64>,
    y: Vec<Vec<f64>>,
    checkpoints: Checkpoints,
}

impl Run<'_> {
    fn t(&self, k: usize) -> f64 {
        self.grid.time(k)
    }

    fn drive(&self, tk: f64) -> Vec<f64> {
        self.inputs.iter().map(|s| s.drive(tk, self.h)).collect()
    }

    /// The input held over [a, b) is read at its midpoint, so that an edge at a (computed in
    /// floating point, never exactly on a grid time) is always in effect.
    fn held_over(&self, a: f64, b: f64) -> Vec<f64> {
        self.drive(0.5 * (a + b))
    }

    /// The whole grid: runs of plain steps at once, steps with an edge inside split at it.
    fn all(&mut self, lifted: &Lifted<'_>) {
        let samples = self.grid.samples;
        let held = self.inputs.iter().any(|s| matches!(s, Signal::Samples(_)));
        let mut k = 0usize;
        while k + 1 < samples {
            let uk = self.held_over(self.t(k), self.t(k + 1));
            // Edges at or before t_k are in effect through right-continuity.
            while self.next_break < self.breaks.len()
                && self.breaks[self.next_break] <= self.t(k) + self.tol
            {
                self.next_break += 1;
            }
            let end = self.plain_end(k, &uk, held);
            if end > k {
                let Run {
                    x, y, checkpoints, ..
                } = self;
                lifted.run(&uk, x, y, checkpoints, k, end - k);
                k = end;
                continue;
            }
            self.split_step(lifted, k, &uk);
            k += 1;
        }
        let last = self.drive(self.t(samples - 1) + 0.5 * self.h);
        let ui = self.checkpoints.input(&last);
        self.checkpoints.push(samples - 1, &self.x, ui);
        lifted.record(&last, &self.x, &mut self.y, samples - 1);
    }

    /// The last sample of the run of plain steps from k: step j (t_j → t_{j+1}) is plain when
    /// no edge lies strictly inside it and the input at t_j is still `uk`.
    fn plain_end(&self, k: usize, uk: &[f64], held: bool) -> usize {
        let (samples, tol, h) = (self.grid.samples, self.tol, self.h);
        let edge = self.breaks.get(self.next_break).copied();
        if !held {
            // Without held samples the input changes only at edges.
            return match edge {
                None => samples - 1,
                Some(e) => (((e + tol) / h).floor() as usize).clamp(k, samples - 1),
            };
        }
        let mut end = k;
        while end + 1 < samples
            && edge.is_none_or(|e| e >= self.t(end + 1) - tol)
            && self
                .inputs
                .iter()
                .zip(uk)
                .all(|(s, &v)| s.drive(self.t(end), h) == v)
        {
            end += 1;
        }
        end
    }

    /// Step k with an edge inside (t_k, t_{k+1}): split exactly at every edge.
    fn split_step(&mut self, lifted: &Lifted<'_>, k: usize, uk: &[f64]) {
        let m = self.sys.inputs();
        let ui = self.checkpoints.input(uk);
        self.checkpoints.push(k, &self.x, ui);
        // y_k uses the input right after t_k (before the first edge inside the step).
        let first_edge = self
            .breaks
            .get(self.next_break)
            .copied()
            .unwrap_or(self.t(k + 1))
            .min(self.t(k + 1));
        let u0 = self.held_over(self.t(k), first_edge);
        lifted.record(&u0, &self.x, &mut self.y, k);
        let mut t0 = self.t(k);
        while let Some(&e) = self.breaks.get(self.next_break) {
            if e >= self.t(k + 1) - self.tol {
                break;
            }
            let u = self.held_over(t0, e);
            advance(self.sys, &mut self.x, &u, e - t0, m);
            t0 = e;
            self.next_break += 1;
        }
        let u = self.held_over(t0, self.t(k + 1));
        let last = self.t(k + 1) - t0;
        advance(self.sys, &mut self.x, &u, last, m);
    }
}

/// Exact step of length τ with constant input u (one augmented exponential).
fn advance(sys: &StateSpace, x: &mut [f64], u: &[f64], tau: f64, m: usize) {
    if tau <= 0.0 {
        return;
    }
    let d = sys.discretize(tau);
    let n = x.len();
    let mut nx = vec![0.0; n];
    for (i, v) in nx.iter_mut().enumerate() {
        let mut s = 0.0;
        for j in 0..n {
            s += d.phi[(i, j)] * x[j];
        }
        for j in 0..m {
            s += d.gamma[(i, j)] * u[j];
        }
        *v = s;
    }
    x.copy_from_slice(&nx);
}

/// The discretised system with the powers Φ^j it needs for lifted blocks.
struct Lifted<'a> {
    disc: &'a Discrete,
    outputs: Vec<usize>,
    /// C_out·Φ^j for j = 0..LIFT−1, one p×n matrix each.
    c_pow: Vec<DMatrix<f64>>,
    /// Φ^LIFT.
    phi_l: DMatrix<f64>,
}

impl<'a> Lifted<'a> {
    fn new(disc: &'a Discrete, outputs: &[usize]) -> Lifted<'a> {
        let n = disc.phi.nrows();
        let p = outputs.len();
        let mut c_out = DMatrix::<f64>::zeros(p, n);
        for (slot, &o) in outputs.iter().enumerate() {
            c_out.row_mut(slot).copy_from(&disc.c.row(o));
        }
        let mut c_pow = Vec::with_capacity(LIFT);
        let mut power = DMatrix::<f64>::identity(n, n);
        for _ in 0..LIFT {
            c_pow.push(&c_out * &power);
            power = &disc.phi * &power;
        }
        Lifted {
            disc,
            outputs: outputs.to_vec(),
            c_pow,
            phi_l: power,
        }
    }

    fn record(&self, u: &[f64], x: &[f64], y: &mut [Vec<f64>], k: usize) {
        for (slot, &o) in self.outputs.iter().enumerate() {
            let mut s = 0.0;
            for (j, xj) in x.iter().enumerate() {
                s += self.disc.c[(o, j)] * xj;
            }
            for (j, uj) in u.iter().enumerate() {
                s += self.disc.d[(o, j)] * uj;
            }
            y[slot][k] = s;
        }
    }

    /// Record samples k..k+steps−1 and advance x by `steps` steps with constant input u.
    fn run(
        &self,
        u: &[f64],
        x: &mut [f64],
        y: &mut [Vec<f64>],
        checkpoints: &mut Checkpoints,
        k: usize,
        steps: usize,
    ) {
        let n = x.len();
        let d = self.disc;
        // g = Γ·u; g_j = Σ_{i<j} Φ^i·g is the forced part after j steps.
        let g: Vec<f64> = (0..n)
            .map(|i| {
                u.iter()
                    .enumerate()
                    .map(|(j, uj)| d.gamma[(i, j)] * uj)
                    .sum()
            })
            .collect();
        let mut g_j = vec![vec![0.0; n]; LIFT + 1];
        for j in 1..=LIFT {
            for i in 0..n {
                let mut s = g[i];
                for (l, gl) in g_j[j - 1].iter().enumerate() {
                    s += d.phi[(i, l)] * gl;
                }
                g_j[j][i] = s;
            }
        }
        let p = self.outputs.len();
        // Output offsets c_j = C·g_j + D·u for each output and j < LIFT.
        let mut c_off = vec![[0.0; LIFT]; p];
        for (slot, &o) in self.outputs.iter().enumerate() {
            let du: f64 = u.iter().enumerate().map(|(j, uj)| d.d[(o, j)] * uj).sum();
            for (j, off) in c_off[slot].iter_mut().enumerate() {
                *off = du + (0..n).map(|i| d.c[(o, i)] * g_j[j][i]).sum::<f64>();
            }
        }
        let ui = checkpoints.input(u);
        macro_rules! fixed {
            ($($n:literal),*) => {
                match n {
                    $($n => self.run_fixed::<$n>(&g, &g_j[LIFT], &c_off, x, y, checkpoints, ui, k, steps),)*
                    _ => self.run_dynamic(&g, &c_off, x, y, checkpoints, ui, k, steps),
                }
            };
        }
        fixed!(1, 2, 3, 4, 5, 6, 7, 8);
    }

    #[allow(clippy::too_many_arguments)]
    fn run_fixed<const N: usize>(
        &self,
        g: &[f64],
        g_l: &[f64],
        c_off: &[[f64; LIFT]],
        x: &mut [f64],
        y: &mut [Vec<f64>],
        checkpoints: &mut Checkpoints,
        ui: u32,
        k: usize,
        steps: usize,
    ) {
        let p = self.outputs.len();
        let d = self.disc;
        let load = |m: &DMatrix<f64>| -> [[f64; N]; N] {
            let mut a = [[0.0; N]; N];
            for (i, row) in a.iter_mut().enumerate() {
                for (j, v) in row.iter_mut().enumerate() {
                    *v = m[(i, j)];
                }
            }
            a
        };
        let phi = load(&d.phi);
        let phi_l = load(&self.phi_l);
        let mut gv = [0.0; N];
        gv.copy_from_slice(g);
        let mut glv = [0.0; N];
        glv.copy_from_slice(g_l);
        // cpt[slot][i][j] = entry i of row `slot` of C·Φ^j: eight outputs at once are a sum
        // of N vectors of length 8, which vectorises.
        let mut cpt = vec![[[0.0; LIFT]; N]; p];
        for (slot, cols) in cpt.iter_mut().enumerate() {
            for (i, col) in cols.iter_mut().enumerate() {
                for (j, v) in col.iter_mut().enumerate() {
                    *v = self.c_pow[j][(slot, i)];
                }
            }
        }
        // Columns of Φ^8: x' = g_8 + Σ_i x_i·Φ^8[:, i].
        let mut phi_lc = [[0.0; N]; N];
        for (i, col) in phi_lc.iter_mut().enumerate() {
            for (r, v) in col.iter_mut().enumerate() {
                *v = phi_l[r][i];
            }
        }
        let mut xv = [0.0; N];
        xv.copy_from_slice(x);
        let matvec = |a: &[[f64; N]; N], v: &[f64; N], add: &[f64; N]| -> [f64; N] {
            let mut out = *add;
            for (o, row) in out.iter_mut().zip(a) {
                let mut s = 0.0;
                for j in 0..N {
                    s += row[j] * v[j];
                }
                *o += s;
            }
            out
        };
        let blocks = steps / LIFT;
        let first = checkpoints.x.len();
        checkpoints
            .x
            .resize(first + blocks.div_ceil(CHECK_EVERY) * N, 0.0);
        let kernel = Kernel {
            cpt: &cpt,
            c_off,
            phi_lc: &phi_lc,
            g_l: &glv,
        };
        kernel.run(&mut xv, y, &mut checkpoints.x[first..], k, blocks);
        for b in (0..blocks).step_by(CHECK_EVERY) {
            checkpoints.k.push(k + b * LIFT);
            checkpoints.u.push(ui);
        }
        let rest = steps - blocks * LIFT;
        if rest > 0 {
            let base = k + blocks * LIFT;
            checkpoints.push(base, &xv, ui);
            for j in 0..rest {
                for slot in 0..p {
                    let mut s = c_off[slot][0];
                    for i in 0..N {
                        s += cpt[slot][i][0] * xv[i];
                    }
                    y[slot][base + j] = s;
                }
                xv = matvec(&phi, &xv, &gv);
            }
        }
        x.copy_from_slice(&xv);
    }

    #[allow(clippy::too_many_arguments)]
    fn run_dynamic(
        &self,
        g: &[f64],
        c_off: &[[f64; LIFT]],
        x: &mut [f64],
        y: &mut [Vec<f64>],
        checkpoints: &mut Checkpoints,
        ui: u32,
        k: usize,
        steps: usize,
    ) {
        let n = x.len();
        let d = self.disc;
        let mut nx = vec![0.0; n];
        for step in 0..steps {
            let idx = k + step;
            if step % LIFT == 0 {
                checkpoints.push(idx, x, ui);
            }
            for (slot, &o) in self.outputs.iter().enumerate() {
                let mut s = c_off[slot][0];
                for j in 0..n {
                    s += d.c[(o, j)] * x[j];
                }
                y[slot][idx] = s;
            }
            nx.copy_from_slice(g);
            for j in 0..n {
                let xj = x[j];
                for i in 0..n {
                    nx[i] += d.phi[(i, j)] * xj;
                }
            }
            x.copy_from_slice(&nx);
        }
    }
}

/// The lifted block loop: for each block of eight samples, y[j] = c_off[j] + Σ_i x_i·cpt[i][j]
/// and x ← g_8 + Σ_i x_i·Φ^8[:, i]. On x86-64 with AVX2 and FMA (checked at run time) it is
/// compiled for those instructions; elsewhere it is the same code for the baseline target.
struct Kernel<'a, const N: usize> {
    cpt: &'a [[[f64; LIFT]; N]],
    c_off: &'a [[f64; LIFT]],
    phi_lc: &'a [[f64; N]; N],
    g_l: &'a [f64; N],
}

impl<const N: usize> Kernel<'_, N> {
    fn run(
        &self,
        x: &mut [f64; N],
        y: &mut [Vec<f64>],
        states: &mut [f64],
        k: usize,
        blocks: usize,
    ) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                // SAFETY: the CPU supports AVX2 and FMA, checked just above.
                unsafe { self.run_avx2(x, y, states, k, blocks) };
                return;
            }
        }
        self.body(x, y, states, k, blocks, |a, b, c| a * b + c);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn run_avx2(
        &self,
        x: &mut [f64; N],
        y: &mut [Vec<f64>],
        states: &mut [f64],
        k: usize,
        blocks: usize,
    ) {
        self.body(x, y, states, k, blocks, f64::mul_add);
    }

    #[inline(always)]
    fn body(
        &self,
        x: &mut [f64; N],
        y: &mut [Vec<f64>],
        states: &mut [f64],
        k: usize,
        blocks: usize,
        madd: impl Fn(f64, f64, f64) -> f64 + Copy,
    ) {
        let mut xv = *x;
        for b in 0..blocks {
            let base = k + b * LIFT;
            if b % CHECK_EVERY == 0 {
                let c = b / CHECK_EVERY;
                states[c * N..(c + 1) * N].copy_from_slice(&xv);
            }
            for (slot, cols) in self.cpt.iter().enumerate() {
                let mut acc = self.c_off[slot];
                for (i, col) in cols.iter().enumerate() {
                    for j in 0..LIFT {
                        acc[j] = madd(xv[i], col[j], acc[j]);
                    }
                }
                y[slot][base..base + LIFT].copy_from_slice(&acc);
            }
            let mut nx = *self.g_l;
            for (i, col) in self.phi_lc.iter().enumerate() {
                for r in 0..N {
                    nx[r] = madd(xv[i], col[r], nx[r]);
                }
            }
            xv = nx;
        }
        *x = xv;
    }
}
