//! State-space realisations, loop interconnection and exact zero-order-hold discretisation.
//!
//! The plant's transfer-function coefficients span 15 orders of magnitude, so a realisation is
//! built in a frequency-scaled variable z = s/α (α a power of two, exact in binary) where the
//! monic denominator has O(1) coefficients, as the controllable canonical form of G(α·z),
//! then mapped back to real time (A = α·Ã, B = α·B̃) and balanced by a diagonal similarity
//! (Parlett–Reinsch, powers of two). Time responses do not depend on the realisation; its
//! conditioning decides how accurately they are computed.

use nalgebra::DMatrix;

use crate::error::{Error, InputError, Matrix, NumericalError, Param, Result};
use crate::tf::Tf;

/// A continuous-time LTI system ẋ = A·x + B·u, y = C·x + D·u (n states, m inputs, p outputs).
///
/// Every value is consistent: A is n×n, B n×m, C p×n, D p×m and every entry is finite
/// (checked by [`StateSpace::new`]; the fields are private so that no later code indexes a
/// matrix of the wrong shape).
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
}

impl StateSpace {
    /// The system ẋ = A·x + B·u, y = C·x + D·u, after checking that A is square (n×n), B has
    /// n rows, C has n columns, D is (rows of C)×(columns of B), and every entry is finite.
    ///
    /// ```
    /// use ctrlkit::sim::ss::StateSpace;
    /// use nalgebra::DMatrix;
    /// // ẋ = −x + u, y = 2x: the transfer function 2/(s + 1).
    /// let one = |v: f64| DMatrix::from_element(1, 1, v);
    /// let g = StateSpace::new(one(-1.0), one(1.0), one(2.0), one(0.0)).unwrap();
    /// assert_eq!((g.states(), g.inputs(), g.outputs()), (1, 1, 1));
    /// // A 1×1 A with a 2-row B is refused, not indexed out of bounds later.
    /// assert!(StateSpace::new(one(-1.0), DMatrix::zeros(2, 1), one(2.0), one(0.0)).is_err());
    /// ```
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
    ) -> Result<StateSpace> {
        let shape = |m: &DMatrix<f64>| format!("{}×{}", m.nrows(), m.ncols());
        let n = a.nrows();
        if a.ncols() != n {
            return Err(Error::invalid(
                Param::Matrix(Matrix::A),
                shape(&a),
                "must be square (n×n)",
            ));
        }
        if b.nrows() != n {
            return Err(Error::invalid(
                Param::Matrix(Matrix::B),
                shape(&b),
                format!("must have {n} row(s), the order of A"),
            ));
        }
        if c.ncols() != n {
            return Err(Error::invalid(
                Param::Matrix(Matrix::C),
                shape(&c),
                format!("must have {n} column(s), the order of A"),
            ));
        }
        if d.nrows() != c.nrows() || d.ncols() != b.ncols() {
            return Err(Error::invalid(
                Param::Matrix(Matrix::D),
                shape(&d),
                format!(
                    "must be {}×{} (rows of C × columns of B)",
                    c.nrows(),
                    b.ncols()
                ),
            ));
        }
        for (name, m) in [
            (Matrix::A, &a),
            (Matrix::B, &b),
            (Matrix::C, &c),
            (Matrix::D, &d),
        ] {
            if let Some(x) = m.iter().find(|x| !x.is_finite()) {
                return Err(Error::invalid(
                    Param::Matrix(name),
                    x,
                    "every entry must be finite",
                ));
            }
        }
        Ok(StateSpace { a, b, c, d })
    }

    /// A (n×n).
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }

    /// ‖A‖∞, the largest absolute row sum of A: the rate, 1/s, that bounds how fast any
    /// state can change relative to the state's size (0 for a system without states).
    pub fn a_norm_inf(&self) -> f64 {
        (0..self.a.nrows())
            .map(|i| self.a.row(i).iter().map(|x| x.abs()).sum::<f64>())
            .fold(0.0, f64::max)
    }
    /// B (n×m).
    pub fn b(&self) -> &DMatrix<f64> {
        &self.b
    }
    /// C (p×n).
    pub fn c(&self) -> &DMatrix<f64> {
        &self.c
    }
    /// D (p×m).
    pub fn d(&self) -> &DMatrix<f64> {
        &self.d
    }

    /// Number of states.
    pub fn states(&self) -> usize {
        self.a.nrows()
    }
    /// Number of inputs.
    pub fn inputs(&self) -> usize {
        self.b.ncols()
    }
    /// Number of outputs.
    pub fn outputs(&self) -> usize {
        self.c.nrows()
    }

    /// `Ok` when `input` and `output` are a channel of this system, an input error naming
    /// both otherwise (so no caller indexes past B or C).
    pub fn check_channel(&self, input: usize, output: usize) -> Result<()> {
        if input < self.inputs() && output < self.outputs() {
            return Ok(());
        }
        Err(Error::invalid(
            Param::Channel,
            format!("input {input}, output {output}"),
            format!(
                "the system has {} input(s) and {} output(s)",
                self.inputs(),
                self.outputs()
            ),
        ))
    }

    /// `Ok` when `output` is an output of this system, an input error otherwise.
    pub fn check_output(&self, output: usize) -> Result<()> {
        if output < self.outputs() {
            return Ok(());
        }
        Err(Error::invalid(
            Param::Output,
            output,
            format!("the system has {} output(s)", self.outputs()),
        ))
    }

    /// A balanced, frequency-scaled controllable-canonical realisation of a proper SISO
    /// transfer function. Improper transfer functions are refused.
    pub fn from_tf(g: &Tf) -> Result<StateSpace> {
        let n = g.den().degree().unwrap_or(0);
        if let Some(m) = g.num().degree()
            && m > n
        {
            return Err(Error::Input(InputError::Improper {
                num_degree: m,
                den_degree: n,
            }));
        }
        let e = g.den().balancing_exponent().clamp(-1000, 1000);
        let alpha = 2f64.powi(e as i32);
        // G(α·z) = Ñ(z)/D̃(z), both divided by the leading coefficient of D(α·z).
        let lead = g.den().leading() * alpha.powi(n as i32);
        let scaled = |c: &[f64], k: usize| -> f64 {
            c.get(k).copied().unwrap_or(0.0) * alpha.powi(k as i32) / lead
        };
        let dc = g.den().coeffs();
        let nc = g.num().coeffs();
        let d0 = scaled(nc, n);
        let mut a = DMatrix::<f64>::zeros(n, n);
        let mut b = DMatrix::<f64>::zeros(n, 1);
        let mut c = DMatrix::<f64>::zeros(1, n);
        if n > 0 {
            // Controllable canonical form: x_{i+1}' = x_{i+2}, x_n' = −Σ d̃_k x_{k+1} + u.
            for i in 0..n - 1 {
                a[(i, i + 1)] = alpha;
            }
            for k in 0..n {
                a[(n - 1, k)] = -alpha * scaled(dc, k);
                c[(0, k)] = scaled(nc, k) - d0 * scaled(dc, k);
            }
            b[(n - 1, 0)] = alpha;
        }
        let d = DMatrix::from_element(1, 1, d0);
        let ss = StateSpace { a, b, c, d };
        if !ss.is_finite() {
            return Err(NumericalError::RealisationOverflow { tf: g.to_string() }.into());
        }
        Ok(ss.balanced())
    }

    /// All entries finite.
    pub fn is_finite(&self) -> bool {
        [&self.a, &self.b, &self.c, &self.d]
            .iter()
            .all(|m| m.iter().all(|x| x.is_finite()))
    }

    /// The same system after a diagonal similarity x = T·x' that balances A.
    pub fn balanced(mut self) -> StateSpace {
        if self.states() == 0 {
            return self;
        }
        let t = balance(&mut self.a);
        for (i, &ti) in t.iter().enumerate() {
            for j in 0..self.inputs() {
                self.b[(i, j)] /= ti;
            }
            for r in 0..self.outputs() {
                self.c[(r, i)] *= ti;
            }
        }
        self
    }

    /// Exact zero-order-hold discretisation with step h: Φ = e^{A·h}, Γ = ∫₀ʰ e^{A·τ} dτ·B,
    /// from one exponential of the augmented matrix [[A, B], [0, 0]]·h.
    pub fn discretize(&self, h: f64) -> Discrete {
        let (n, m) = (self.states(), self.inputs());
        let mut aug = DMatrix::<f64>::zeros(n + m, n + m);
        aug.view_mut((0, 0), (n, n)).copy_from(&(&self.a * h));
        aug.view_mut((0, n), (n, m)).copy_from(&(&self.b * h));
        let e = aug.exp();
        Discrete {
            phi: e.view((0, 0), (n, n)).into_owned(),
            gamma: e.view((0, n), (n, m)).into_owned(),
            c: self.c.clone(),
            d: self.d.clone(),
            h,
        }
    }

    /// The same system with an integrator in front of input `j`: a step into the new input
    /// is a ramp into the old one (exact ramp responses with a zero-order hold). Refuses an
    /// input the system does not have.
    pub fn with_input_integrator(&self, j: usize) -> Result<StateSpace> {
        let (n, m, p) = (self.states(), self.inputs(), self.outputs());
        if j >= m {
            return Err(Error::invalid(
                Param::Input,
                j,
                format!("the system has {m} input(s)"),
            ));
        }
        let mut a = DMatrix::<f64>::zeros(n + 1, n + 1);
        a.view_mut((0, 0), (n, n)).copy_from(&self.a);
        let mut b = DMatrix::<f64>::zeros(n + 1, m);
        let mut c = DMatrix::<f64>::zeros(p, n + 1);
        let mut d = self.d.clone();
        for i in 0..n {
            a[(i, n)] = self.b[(i, j)];
            for k in 0..m {
                if k != j {
                    b[(i, k)] = self.b[(i, k)];
                }
            }
        }
        b[(n, j)] = 1.0;
        for r in 0..p {
            for i in 0..n {
                c[(r, i)] = self.c[(r, i)];
            }
            c[(r, n)] = self.d[(r, j)];
            d[(r, j)] = 0.0;
        }
        Ok(StateSpace { a, b, c, d })
    }

    /// Eigenvalues of A (the poles of the realisation, hidden modes included).
    ///
    /// nalgebra's Schur iteration has no exceptional shifts: on orthogonal-like matrices
    /// (the companion of s⁴ + 1, of (s² + 1)²) its Francis shifts stall. Then A is replaced by
    /// the similar T·A·T⁻¹, T = I + τ·e_{r+1}·e_rᵀ (T⁻¹ = I − τ·e_{r+1}·e_rᵀ: the same
    /// eigenvalues, to the rounding ε·‖A‖ of one row and one column operation), which is no
    /// longer orthogonal.
    pub fn poles(&self) -> Result<Vec<crate::C64>> {
        let n = self.states();
        if n == 0 {
            return Ok(Vec::new());
        }
        let tries = [None, Some((0, 0.5)), Some((n / 2, -0.75))];
        for t in tries {
            let mut a = self.a.clone();
            if let Some((r, tau)) = t {
                if n < 2 {
                    break;
                }
                let r = r.min(n - 2);
                for j in 0..n {
                    let v = a[(r, j)];
                    a[(r + 1, j)] += tau * v;
                }
                for i in 0..n {
                    let v = a[(i, r + 1)];
                    a[(i, r)] -= tau * v;
                }
            }
            if let Some(schur) = nalgebra::linalg::Schur::try_new(a, f64::EPSILON, 100 * n + 100) {
                return Ok(schur.complex_eigenvalues().iter().copied().collect());
            }
        }
        Err(Error::Numerical(NumericalError::RootsDidNotConverge {
            degree: n,
        }))
    }
}

/// Parlett–Reinsch balancing by powers of two: D⁻¹·A·D with the off-diagonal 1-norms of each
/// row and column made about equal; returns the diagonal of D. Written out (instead of
/// nalgebra's) because the norms here are taken without squaring, so entries near the ends
/// of the f64 range neither overflow nor loop forever, and the sweeps are bounded.
pub(crate) fn balance(a: &mut DMatrix<f64>) -> Vec<f64> {
    let n = a.nrows();
    let mut d = vec![1.0; n];
    for _ in 0..128 {
        let mut changed = false;
        for i in 0..n {
            let (mut c, mut r) = (0.0_f64, 0.0_f64);
            for j in 0..n {
                if j != i {
                    c += a[(j, i)].abs();
                    r += a[(i, j)].abs();
                }
            }
            if !(c > 0.0 && r > 0.0 && c.is_finite() && r.is_finite()) {
                continue;
            }
            // f = 2^e with c·f ≈ r/f; applied only when it reduces c + r by 5 % or more.
            let e = ((r.log2() - c.log2()) / 2.0).round().clamp(-256.0, 256.0) as i32;
            if e == 0 {
                continue;
            }
            let f = 2f64.powi(e);
            if c * f + r / f >= 0.95 * (c + r) {
                continue;
            }
            changed = true;
            d[i] *= f;
            for j in 0..n {
                a[(j, i)] *= f;
                a[(i, j)] /= f;
            }
        }
        if !changed {
            break;
        }
    }
    d
}

/// Where a disturbance enters the loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DisturbanceAt {
    /// Added to the controller output, at the plant input.
    Input,
    /// Added to the plant output (e.g. a load pulse on the measured output).
    #[default]
    Output,
}

/// Outputs of a closed-loop realisation, in this order.
pub const LOOP_OUTPUTS: [&str; 3] = ["y", "e", "u"];

/// The feedback loop r → e → C → u → G → y (H in the feedback path) as one state-space
/// system with inputs [r, d] and outputs [y, e, u]: e = r − H·y, u = C·e (controller output), the plant driven by u (+ d
/// at the input) and y = plant output (+ d at the output). `controller = None` is a unit
/// gain, `feedback = None` unity feedback. Hidden modes of the parts are kept (the
/// interconnection is done on realisations, not on transfer functions).
pub fn closed_loop(
    plant: &StateSpace,
    controller: Option<&StateSpace>,
    feedback: Option<&StateSpace>,
    at: DisturbanceAt,
) -> Result<StateSpace> {
    let unit = StateSpace {
        a: DMatrix::zeros(0, 0),
        b: DMatrix::zeros(0, 1),
        c: DMatrix::zeros(1, 0),
        d: DMatrix::from_element(1, 1, 1.0),
    };
    let (p, c, h) = (
        plant,
        controller.unwrap_or(&unit),
        feedback.unwrap_or(&unit),
    );
    for (name, part) in [
        (Param::Plant, p),
        (Param::Controller, c),
        (Param::Feedback, h),
    ] {
        if (part.inputs(), part.outputs()) != (1, 1) {
            return Err(Error::invalid(
                name,
                format!("{} input(s), {} output(s)", part.inputs(), part.outputs()),
                "a loop part must have one input and one output",
            ));
        }
    }
    let s = LoopSignals::of(p, c, h, at)?;
    let (a, b) = loop_dynamics(p, c, h, &s);
    let mut cm = DMatrix::<f64>::zeros(3, a.nrows());
    cm.row_mut(0).copy_from(&s.y_x);
    cm.row_mut(1).copy_from(&s.e_x);
    cm.row_mut(2).copy_from(&s.u_x);
    let (y_w, e_w, u_w) = (s.y_w, s.e_w, s.u_w);
    let d = DMatrix::from_row_slice(3, 2, &[y_w[0], y_w[1], e_w[0], e_w[1], u_w[0], u_w[1]]);
    let cl = StateSpace { a, b, c: cm, d }.balanced();
    if !cl.is_finite() {
        return Err(NumericalError::LoopRealisationOverflow.into());
    }
    Ok(cl)
}

/// The loop's signals as row vectors over the stacked state [xp; xc; xh] (`_x`) plus
/// coefficients of the inputs [r, d] (`_w`), the algebraic loop through the feed-throughs
/// solved: e (error), u (controller output), the plant input u + d_in, y (output).
struct LoopSignals {
    e_x: DMatrix<f64>,
    e_w: [f64; 2],
    u_x: DMatrix<f64>,
    u_w: [f64; 2],
    up_w: [f64; 2],
    y_x: DMatrix<f64>,
    y_w: [f64; 2],
}

impl LoopSignals {
    /// Refuses an ill-posed loop (1 + D_h·D_p·D_c = 0).
    fn of(p: &StateSpace, c: &StateSpace, h: &StateSpace, at: DisturbanceAt) -> Result<Self> {
        let (np, nc, nh) = (p.states(), c.states(), h.states());
        let n = np + nc + nh;
        let (dp, dc, dh) = (p.d[(0, 0)], c.d[(0, 0)], h.d[(0, 0)]);
        let den = 1.0 + dh * dp * dc;
        if den.abs() <= 1e-12 * (1.0 + (dh * dp * dc).abs()) {
            return Err(Error::Input(InputError::IllPosedFeedback));
        }
        let k = 1.0 / den;
        let (d_in, d_out) = match at {
            DisturbanceAt::Input => (1.0, 0.0),
            DisturbanceAt::Output => (0.0, 1.0),
        };
        let mut e_x = DMatrix::<f64>::zeros(1, n);
        for i in 0..np {
            e_x[(0, i)] = -k * dh * p.c[(0, i)];
        }
        for i in 0..nc {
            e_x[(0, np + i)] = -k * dh * dp * c.c[(0, i)];
        }
        for i in 0..nh {
            e_x[(0, np + nc + i)] = -k * h.c[(0, i)];
        }
        let e_w = [k, -k * dh * (dp * d_in + d_out)];
        let mut u_x = &e_x * dc;
        for i in 0..nc {
            u_x[(0, np + i)] += c.c[(0, i)];
        }
        let u_w = [dc * e_w[0], dc * e_w[1]];
        let up_w = [u_w[0], u_w[1] + d_in];
        let mut y_x = &u_x * dp;
        for i in 0..np {
            y_x[(0, i)] += p.c[(0, i)];
        }
        let y_w = [dp * up_w[0], dp * up_w[1] + d_out];
        Ok(LoopSignals {
            e_x,
            e_w,
            u_x,
            u_w,
            up_w,
            y_x,
            y_w,
        })
    }
}

/// A and B of the loop: the parts' own dynamics on the block diagonal, each part driven by
/// its input signal (the plant by u + d_in, the controller by e, the feedback path by y).
fn loop_dynamics(
    p: &StateSpace,
    c: &StateSpace,
    h: &StateSpace,
    s: &LoopSignals,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let (np, nc, nh) = (p.states(), c.states(), h.states());
    let n = np + nc + nh;
    let mut a = DMatrix::<f64>::zeros(n, n);
    let mut b = DMatrix::<f64>::zeros(n, 2);
    a.view_mut((0, 0), (np, np)).copy_from(&p.a);
    a.view_mut((np, np), (nc, nc)).copy_from(&c.a);
    a.view_mut((np + nc, np + nc), (nh, nh)).copy_from(&h.a);
    let parts = [
        (0, p, &s.u_x, s.up_w),
        (np, c, &s.e_x, s.e_w),
        (np + nc, h, &s.y_x, s.y_w),
    ];
    for (offset, part, drive_x, drive_w) in parts {
        for i in 0..part.states() {
            let bi = part.b[(i, 0)];
            for j in 0..n {
                a[(offset + i, j)] += bi * drive_x[(0, j)];
            }
            b[(offset + i, 0)] = bi * drive_w[0];
            b[(offset + i, 1)] = bi * drive_w[1];
        }
    }
    (a, b)
}

/// A discretised system x_{k+1} = Φ·x_k + Γ·u_k, y_k = C·x_k + D·u_k with step h.
#[derive(Debug, Clone, PartialEq)]
pub struct Discrete {
    /// Φ = e^{A·h}.
    pub phi: DMatrix<f64>,
    /// Γ = ∫₀ʰ e^{A·τ} dτ·B.
    pub gamma: DMatrix<f64>,
    /// C.
    pub c: DMatrix<f64>,
    /// D.
    pub d: DMatrix<f64>,
    /// Step, s.
    pub h: f64,
}
