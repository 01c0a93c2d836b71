//! The stepping methods as the driver sees them ([`Stepper`]): one diffsol solver
//! ([`Single`]), or the explicit and the implicit one-step methods switched on stiffness
//! ([`Switching`], [`super::Method::Auto`]).

use std::cell::RefCell;
use std::marker::PhantomData;

use diffsol::{
    DiffsolError, FaerContext, FaerMat, FaerVec, OdeEquations, OdeSolverMethod,
    OdeSolverStopReason, Vector,
};

use super::{Stats, System};

type R<T> = std::result::Result<T, DiffsolError>;

/// What the driver needs of a stepping method.
pub(super) trait Stepper {
    /// The current time.
    fn t(&self) -> f64;
    /// The current state.
    fn y(&self) -> Vec<f64>;
    /// The solution at `t` inside the last step (by its interpolant).
    fn interpolate(&self, t: f64) -> R<Vec<f64>>;
    /// Land exactly on `t` (a stop time).
    fn set_stop_time(&mut self, t: f64) -> R<()>;
    /// One accepted step; `true` when it ended on the stop time.
    fn step(&mut self) -> R<bool>;
    /// Move the current state back to `t` inside the last step (its interpolant).
    fn move_back(&mut self, t: f64) -> R<()>;
    /// Restart from (t, y) with dy = f(t, y), as from a new initial condition.
    fn restart(&mut self, t: f64, y: &[f64], dy: &[f64]);
    /// The work done so far.
    fn stats(&self) -> Stats;
}

/// One diffsol solver.
pub(super) struct Single<'a, Eqn, S> {
    solver: S,
    _eqn: PhantomData<&'a Eqn>,
}

/// Wraps `solver`.
pub(super) fn single<'a, Eqn, S>(solver: S) -> Single<'a, Eqn, S> {
    Single {
        solver,
        _eqn: PhantomData,
    }
}

impl<'a, Eqn, S> Single<'a, Eqn, S>
where
    Eqn: OdeEquations<M = FaerMat<f64>, V = FaerVec<f64>, T = f64, C = FaerContext> + 'a,
    S: OdeSolverMethod<'a, Eqn>,
{
    fn h(&self) -> f64 {
        self.solver.state().h
    }

    fn restart_with_step(&mut self, t: f64, y: &[f64], dy: &[f64], h: f64) {
        self.restart(t, y, dy);
        *self.solver.state_mut().h = h;
    }
}

impl<'a, Eqn, S> Stepper for Single<'a, Eqn, S>
where
    Eqn: OdeEquations<M = FaerMat<f64>, V = FaerVec<f64>, T = f64, C = FaerContext> + 'a,
    S: OdeSolverMethod<'a, Eqn>,
{
    fn t(&self) -> f64 {
        self.solver.state().t
    }

    fn y(&self) -> Vec<f64> {
        self.solver.state().y.clone_as_vec()
    }

    fn interpolate(&self, t: f64) -> R<Vec<f64>> {
        Ok(self.solver.interpolate(t)?.clone_as_vec())
    }

    fn set_stop_time(&mut self, t: f64) -> R<()> {
        self.solver.set_stop_time(t)
    }

    fn step(&mut self) -> R<bool> {
        let reason = self.solver.step()?;
        Ok(matches!(reason, OdeSolverStopReason::TstopReached))
    }

    fn move_back(&mut self, t: f64) -> R<()> {
        self.solver.state_mut_back(t)
    }

    fn restart(&mut self, t: f64, y: &[f64], dy: &[f64]) {
        // Writing through state_mut marks the state modified: the solver restarts from it
        // (BDF at order 1), so a mode change at an event is not stepped over.
        let st = self.solver.state_mut();
        for (i, (&a, &d)) in y.iter().zip(dy).enumerate() {
            st.y.set_index(i, a);
            st.dy.set_index(i, d);
        }
        *st.t = t;
    }

    fn stats(&self) -> Stats {
        let s = self.solver.get_statistics();
        Stats {
            steps: s.number_of_steps,
            rejected: s.number_of_error_test_failures,
            jacobians: s.number_of_linear_solver_setups,
            newton_iterations: s.number_of_nonlinear_solver_iterations,
            ..Stats::default()
        }
    }
}

/// The last two right-hand side evaluations diffsol asked for, (x, f(x)) each: after an
/// accepted Tsitouras 5(4) step they are its last two stages, both at the step's end time
/// (c₆ = c₇ = 1), from which the stiffness of the step is estimated.
#[derive(Debug, Clone)]
pub(super) struct StageProbe {
    x: [Vec<f64>; 2],
    f: [Vec<f64>; 2],
    last: usize,
}

impl StageProbe {
    /// For a system of `n` states.
    pub(super) fn new(n: usize) -> StageProbe {
        StageProbe {
            x: [vec![0.0; n], vec![0.0; n]],
            f: [vec![0.0; n], vec![0.0; n]],
            last: 0,
        }
    }

    /// Records the evaluation f(x).
    pub(super) fn record(&mut self, x: &[f64], f: &[f64]) {
        self.last ^= 1;
        self.x[self.last].copy_from_slice(x);
        self.f[self.last].copy_from_slice(f);
    }

    /// ‖f₂ − f₁‖/‖x₂ − x₁‖ of the last two evaluations, in the norm weighted by `w`
    /// (`None` when the two states coincide).
    fn ratio(&self, w: &[f64]) -> Option<f64> {
        let (a, b) = (self.last ^ 1, self.last);
        let (mut num, mut den) = (0.0, 0.0);
        for (i, wi) in w.iter().enumerate() {
            num += ((self.f[b][i] - self.f[a][i]) / wi).powi(2);
            den += ((self.x[b][i] - self.x[a][i]) / wi).powi(2);
        }
        (den > 0.0 && num.is_finite()).then(|| (num / den).sqrt())
    }
}

/// The explicit method's stability limit on the negative real axis, |h·λ| (Tsitouras 5(4)'s
/// is ≈ 3.5; Hairer's DOPRI5 uses 3.25 for its own, ≈ 3.3, in the same test).
const STABILITY_LIMIT: f64 = 3.25;

/// Steps with h·ρ beyond [`STABILITY_LIMIT`] (a non-stiff step in between resets the count
/// only after [`CALM_STEPS`]) before the explicit method hands over: Hairer and Wanner's
/// DOPRI5 test (Solving ODE II, §IV.2), 15 and 6.
const STIFF_STEPS: usize = 15;
/// See [`STIFF_STEPS`].
const CALM_STEPS: usize = 6;

/// Implicit steps between two looks at whether the explicit method could take over again.
const IMPLICIT_CHECK_EVERY: usize = 10;

/// Power iterations on J·v that estimate the spectral radius ρ of the Jacobian for that look.
const POWER_ITERATIONS: usize = 6;

/// Tsitouras 5(4) while the system is not stiff, ESDIRK3(4) while it is ([`super::Method::Auto`]).
///
/// - Explicit → implicit: after each explicit step, h·ρ with ρ = ‖f(x₇) − f(x₆)‖/‖x₇ − x₆‖ over
///   its last two stages (both at t + h: an estimate of the Jacobian's dominant eigenvalue
///   along the step, free of charge); when it exceeds the stability limit on
///   [`STIFF_STEPS`] steps not separated by [`CALM_STEPS`] calm ones, the step size is held
///   by stability, not accuracy, and the implicit method takes over.
/// - Implicit → explicit: every [`IMPLICIT_CHECK_EVERY`] implicit steps ρ is estimated by
///   power iteration on the system's J·v; when the implicit method's own step h satisfies
///   h·ρ < half the explicit stability limit, the explicit method could take at least that
///   step stably, and takes over.
///
/// A switch happens between two accepted steps, at the current state (t, x, dx/dt, h), as a
/// restart of the other method; the accepted steps of either method pass its own error test,
/// so the switch changes the cost, not the error control.
pub(super) struct Switching<'p, 'c, 's, 'a, Eqn, A, B, S: System> {
    explicit: Single<'a, Eqn, A>,
    implicit: Single<'a, Eqn, B>,
    cell: &'c RefCell<&'s mut S>,
    probe: &'p RefCell<StageProbe>,
    atol: Vec<f64>,
    rtol: f64,
    stiff: bool,
    hinted: bool,
    pending: bool,
    stiff_count: usize,
    calm_count: usize,
    implicit_count: usize,
    stop: Option<f64>,
    switches: usize,
}

impl<'p, 'c, 's, 'a, Eqn, A, B, S> Switching<'p, 'c, 's, 'a, Eqn, A, B, S>
where
    Eqn: OdeEquations<M = FaerMat<f64>, V = FaerVec<f64>, T = f64, C = FaerContext> + 'a,
    A: OdeSolverMethod<'a, Eqn>,
    B: OdeSolverMethod<'a, Eqn>,
    S: System,
{
    /// Starts on the explicit method; `probe` must be fed every evaluation diffsol asks for.
    pub(super) fn new(
        explicit: A,
        implicit: B,
        cell: &'c RefCell<&'s mut S>,
        probe: &'p RefCell<StageProbe>,
        atol: Vec<f64>,
        rtol: f64,
    ) -> Self {
        let hinted = {
            let st = explicit.state();
            let y = st.y.clone_as_vec();
            cell.borrow().stiff(st.t, &y)
        };
        Switching {
            explicit: single(explicit),
            implicit: single(implicit),
            cell,
            probe,
            atol,
            rtol,
            stiff: false,
            hinted,
            pending: hinted,
            stiff_count: 0,
            calm_count: 0,
            implicit_count: 0,
            stop: None,
            switches: 0,
        }
    }

    /// The error weights atol_i + rtol·|x_i| at `x`.
    fn weights(&self, x: &[f64]) -> Vec<f64> {
        self.atol
            .iter()
            .zip(x)
            .map(|(a, v)| a + self.rtol * v.abs())
            .collect()
    }

    /// Hands the current state to the other method.
    fn switch(&mut self) -> R<()> {
        self.pending = false;
        self.stiff_count = 0;
        self.calm_count = 0;
        self.implicit_count = 0;
        self.switches += 1;
        let (t, y, h) = if self.stiff {
            (self.implicit.t(), self.implicit.y(), self.implicit.h())
        } else {
            (self.explicit.t(), self.explicit.y(), self.explicit.h())
        };
        let mut dy = vec![0.0; y.len()];
        self.cell.borrow().rhs(t, &y, &mut dy);
        self.stiff = !self.stiff;
        if self.stiff {
            self.implicit.restart_with_step(t, &y, &dy, h);
        } else {
            self.explicit.restart_with_step(t, &y, &dy, h);
        }
        if let Some(stop) = self.stop.filter(|&s| s > t) {
            self.set_stop_time(stop)?;
        }
        Ok(())
    }

    /// The explicit step (t0, t0 + h) just taken: counts it as stiff or calm.
    fn judge_explicit(&mut self, h: f64) {
        let w = self.weights(&self.explicit.y());
        let Some(rho) = self.probe.borrow().ratio(&w) else {
            return;
        };
        if h * rho > STABILITY_LIMIT {
            self.calm_count = 0;
            self.stiff_count += 1;
            if self.stiff_count >= STIFF_STEPS {
                self.pending = true;
            }
        } else {
            self.calm_count += 1;
            if self.calm_count >= CALM_STEPS {
                self.stiff_count = 0;
            }
        }
    }

    /// After an implicit step: every [`IMPLICIT_CHECK_EVERY`] steps, whether the explicit
    /// method would be stable at the implicit method's step.
    fn judge_implicit(&mut self) {
        self.implicit_count += 1;
        if self.hinted || !self.implicit_count.is_multiple_of(IMPLICIT_CHECK_EVERY) {
            return;
        }
        let (t, x, h) = (self.implicit.t(), self.implicit.y(), self.implicit.h());
        if let Some(rho) = self.spectral_radius(t, &x)
            && h.abs() * rho < 0.5 * STABILITY_LIMIT
        {
            self.pending = true;
        }
    }

    /// ρ(J(t, x)) by power iteration on the system's J·v, in the error-weighted norm.
    fn spectral_radius(&self, t: f64, x: &[f64]) -> Option<f64> {
        let w = self.weights(x);
        let n = x.len();
        // A start with every component (alternating signs, so no mode is missed by symmetry).
        let mut v: Vec<f64> = (0..n)
            .map(|i| if i % 2 == 0 { w[i] } else { -w[i] })
            .collect();
        let mut jv = vec![0.0; n];
        let norm = |v: &[f64]| {
            v.iter()
                .zip(&w)
                .map(|(a, b)| (a / b).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        let mut rho = 0.0;
        let sys = self.cell.borrow();
        for _ in 0..POWER_ITERATIONS {
            let nv = norm(&v);
            if !(nv > 0.0 && nv.is_finite()) {
                return None;
            }
            v.iter_mut().for_each(|a| *a /= nv);
            sys.jacobian_times(t, x, &v, &mut jv);
            rho = norm(&jv);
            std::mem::swap(&mut v, &mut jv);
        }
        rho.is_finite().then_some(rho)
    }
}

impl<'a, Eqn, A, B, S> Stepper for Switching<'_, '_, '_, 'a, Eqn, A, B, S>
where
    Eqn: OdeEquations<M = FaerMat<f64>, V = FaerVec<f64>, T = f64, C = FaerContext> + 'a,
    A: OdeSolverMethod<'a, Eqn>,
    B: OdeSolverMethod<'a, Eqn>,
    S: System,
{
    fn t(&self) -> f64 {
        if self.stiff {
            self.implicit.t()
        } else {
            self.explicit.t()
        }
    }

    fn y(&self) -> Vec<f64> {
        if self.stiff {
            self.implicit.y()
        } else {
            self.explicit.y()
        }
    }

    fn interpolate(&self, t: f64) -> R<Vec<f64>> {
        if self.stiff {
            self.implicit.interpolate(t)
        } else {
            self.explicit.interpolate(t)
        }
    }

    /// On both methods: the idle one's time is never after the active one's, so the stop
    /// is ahead of both, and a switch finds it set.
    fn set_stop_time(&mut self, t: f64) -> R<()> {
        self.stop = Some(t);
        if self.stiff {
            self.implicit.set_stop_time(t)?;
            if self.explicit.t() < t {
                self.explicit.set_stop_time(t)?;
            }
        } else {
            self.explicit.set_stop_time(t)?;
            if self.implicit.t() < t {
                self.implicit.set_stop_time(t)?;
            }
        }
        Ok(())
    }

    fn step(&mut self) -> R<bool> {
        if self.pending {
            self.switch()?;
        }
        let t0 = self.t();
        let at_stop = if self.stiff {
            let r = self.implicit.step()?;
            self.judge_implicit();
            r
        } else {
            let r = self.explicit.step()?;
            let h = self.explicit.t() - t0;
            self.judge_explicit(h);
            r
        };
        if at_stop {
            self.stop = None;
        }
        Ok(at_stop)
    }

    fn move_back(&mut self, t: f64) -> R<()> {
        if self.stiff {
            self.implicit.move_back(t)
        } else {
            self.explicit.move_back(t)
        }
    }

    /// Also asks the system's [`System::stiff`] hint: a change of it switches the method
    /// before the next step.
    fn restart(&mut self, t: f64, y: &[f64], dy: &[f64]) {
        if self.stiff {
            self.implicit.restart(t, y, dy);
        } else {
            self.explicit.restart(t, y, dy);
        }
        self.hinted = self.cell.borrow().stiff(t, y);
        self.pending = self.hinted != self.stiff;
    }

    fn stats(&self) -> Stats {
        let (a, b) = (self.explicit.stats(), self.implicit.stats());
        Stats {
            steps: a.steps + b.steps,
            rejected: a.rejected + b.rejected,
            jacobians: b.jacobians,
            newton_iterations: b.newton_iterations,
            switches: self.switches,
            implicit_steps: b.steps,
            ..Stats::default()
        }
    }
}
