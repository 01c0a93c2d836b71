//! `ctrlkit::ode::integrate` never panics (issue 10, item 4): it is called under
//! `catch_unwind` with edge arguments — t_final ≤ t0, non-finite times and states, empty,
//! zero, negative and non-finite tolerances, a zero step budget, bad output times and step
//! bounds — and with systems that misbehave (a right-hand side or an event function returning
//! NaN or ∞, a time event that is not in the future), for every method. Each must be an
//! error; none may panic. The failures are listed by the call that panicked or succeeded.
#![cfg(feature = "ode")]

use std::panic::{AssertUnwindSafe, catch_unwind};

use ctrlkit::Error;
use ctrlkit::ode::{Method, Options, Output, System, integrate};

const METHODS: [Method; 5] = [
    Method::Bdf,
    Method::Esdirk34,
    Method::TrBdf2,
    Method::Tsit45,
    Method::Auto,
];

/// How a test system misbehaves.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Fault {
    /// dx/dt = −x, one event g = x − 0.5: well behaved.
    None,
    /// f = NaN everywhere.
    RhsNan,
    /// f = NaN once x < 0.5 (after t = ln 2).
    RhsNanLater,
    /// f = +∞ once x < 0.5.
    RhsInfLater,
    /// g = NaN everywhere.
    EventNan,
    /// g = NaN once x < 0.5.
    EventNanLater,
    /// The next time event is `t` itself.
    TimeEventNow,
    /// The next time event is NaN.
    TimeEventNan,
    /// The next time event is before `t`.
    TimeEventPast,
}

/// dx/dt = −x on `dim` states, with the fault.
struct Decay {
    dim: usize,
    fault: Fault,
}

impl System for Decay {
    fn dim(&self) -> usize {
        self.dim
    }

    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        for (d, v) in dx.iter_mut().zip(x) {
            *d = match self.fault {
                Fault::RhsNan => f64::NAN,
                Fault::RhsNanLater if *v < 0.5 => f64::NAN,
                Fault::RhsInfLater if *v < 0.5 => f64::INFINITY,
                _ => -v,
            };
        }
    }

    fn event_count(&self) -> usize {
        1
    }

    fn events(&self, _t: f64, x: &[f64], g: &mut [f64]) {
        g[0] = match self.fault {
            Fault::EventNan => f64::NAN,
            Fault::EventNanLater if x[0] < 0.5 => f64::NAN,
            _ => x[0] - 0.5,
        };
    }

    fn next_time_event(&self, t: f64) -> Option<f64> {
        match self.fault {
            Fault::TimeEventNow => Some(t),
            Fault::TimeEventNan => Some(f64::NAN),
            Fault::TimeEventPast => Some(t - 1.0),
            _ => None,
        }
    }
}

/// One call of `integrate`.
struct Case {
    what: String,
    dim: usize,
    fault: Fault,
    t0: f64,
    x0: Vec<f64>,
    t_final: f64,
    output: Output,
    opts: Options,
}

impl Case {
    /// A well-posed call: x(0) = 1 on [0, 2], one output per state.
    fn base(what: &str, method: Method) -> Case {
        Case {
            what: format!("{what} ({method:?})"),
            dim: 1,
            fault: Fault::None,
            t0: 0.0,
            x0: vec![1.0],
            t_final: 2.0,
            output: Output::Steps,
            opts: Options {
                method,
                ..Options::default()
            },
        }
    }

    /// Runs it: `Some(result)`, or `None` when it panicked.
    fn run(&self) -> Option<Result<(), Error>> {
        let mut sys = Decay {
            dim: self.dim,
            fault: self.fault,
        };
        catch_unwind(AssertUnwindSafe(|| {
            integrate(
                &mut sys,
                self.t0,
                &self.x0,
                self.t_final,
                &self.output,
                &self.opts,
            )
            .map(|_| ())
        }))
        .ok()
    }
}

/// Every bad argument and misbehaving system, for `method`.
fn cases(method: Method) -> Vec<Case> {
    let base = |what: &str| Case::base(what, method);
    let with = |what: &str, f: &dyn Fn(&mut Case)| {
        let mut c = base(what);
        f(&mut c);
        c
    };
    let mut v = vec![
        with("t_final = t0", &|c| c.t_final = c.t0),
        with("t_final < t0", &|c| c.t_final = -1.0),
        with("t_final NaN", &|c| c.t_final = f64::NAN),
        with("t_final inf", &|c| c.t_final = f64::INFINITY),
        with("t0 NaN", &|c| c.t0 = f64::NAN),
        with("t0 -inf", &|c| c.t0 = f64::NEG_INFINITY),
        with("x0 NaN", &|c| c.x0 = vec![f64::NAN]),
        with("x0 inf", &|c| c.x0 = vec![f64::INFINITY]),
        with("x0 empty", &|c| c.x0 = vec![]),
        with("x0 too long", &|c| c.x0 = vec![1.0, 2.0]),
        with("dim 0", &|c| {
            c.dim = 0;
            c.x0 = vec![];
        }),
        with("atol empty", &|c| c.opts.atol = vec![]),
        with("atol 0", &|c| c.opts.atol = vec![0.0]),
        with("atol negative", &|c| c.opts.atol = vec![-1e-9]),
        with("atol NaN", &|c| c.opts.atol = vec![f64::NAN]),
        with("atol inf", &|c| c.opts.atol = vec![f64::INFINITY]),
        with("atol of the wrong length", &|c| {
            c.dim = 2;
            c.x0 = vec![1.0, 1.0];
            c.opts.atol = vec![1e-9; 3];
        }),
        with("rtol 0", &|c| c.opts.rtol = 0.0),
        with("rtol negative", &|c| c.opts.rtol = -1e-6),
        with("rtol NaN", &|c| c.opts.rtol = f64::NAN),
        with("rtol 1", &|c| c.opts.rtol = 1.0),
        with("rtol inf", &|c| c.opts.rtol = f64::INFINITY),
        with("max_steps 0", &|c| c.opts.max_steps = 0),
        with("max_steps 1", &|c| c.opts.max_steps = 1),
        with("max_step 0", &|c| c.opts.max_step = Some(0.0)),
        with("max_step negative", &|c| c.opts.max_step = Some(-1.0)),
        with("max_step NaN", &|c| c.opts.max_step = Some(f64::NAN)),
        with("output times unsorted", &|c| {
            c.output = Output::Times(vec![1.0, 0.5])
        }),
        with("output time NaN", &|c| {
            c.output = Output::Times(vec![f64::NAN])
        }),
        with("output time past t_final", &|c| {
            c.output = Output::Times(vec![3.0])
        }),
        with("output time before t0", &|c| {
            c.output = Output::Times(vec![-1.0])
        }),
    ];
    for fault in [
        Fault::RhsNan,
        Fault::RhsNanLater,
        Fault::RhsInfLater,
        Fault::EventNan,
        Fault::EventNanLater,
        Fault::TimeEventNow,
        Fault::TimeEventNan,
        Fault::TimeEventPast,
    ] {
        v.push(with(&format!("{fault:?}"), &|c| c.fault = fault));
    }
    v
}

/// Every edge case is refused with an error, for every method; nothing panics.
#[test]
fn integrate_refuses_edge_arguments_without_panicking() {
    let mut failures = Vec::new();
    for method in METHODS {
        // The well-posed call succeeds: the faults below are what makes the others fail.
        let ok = Case::base("well posed", method);
        if !matches!(ok.run(), Some(Ok(()))) {
            failures.push(format!("{}: not Ok", ok.what));
        }
        for c in cases(method) {
            match c.run() {
                None => failures.push(format!("{}: panicked", c.what)),
                Some(Ok(())) => failures.push(format!("{}: accepted", c.what)),
                Some(Err(_)) => {}
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
