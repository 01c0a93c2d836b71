//! No public function of ctrlkit panics (issue 10, item 4): every one is called with edge
//! arguments — the zero polynomial, degree 0, NaN and infinite coefficients, huge and tiny
//! coefficients, zero samples, negative and non-finite times, mismatched dimensions, indices
//! out of range — under `catch_unwind`. A Result-returning function must answer Ok or Err;
//! the others must return. Each failure is listed by the call that panicked.

use std::cell::RefCell;
use std::panic::{AssertUnwindSafe, catch_unwind};

use ctrlkit::control::{Form, Pid};
use ctrlkit::error::{Error, number};
use ctrlkit::freq::{bode, default_range, margins, margins_counted, response};
use ctrlkit::poly::exact;
use ctrlkit::sim::signal::Signal;
use ctrlkit::sim::simulate::{Grid, simulate};
use ctrlkit::sim::ss::{DisturbanceAt, StateSpace, closed_loop};
use ctrlkit::sim::stepinfo::{StepWorkspace, step_metrics};
use ctrlkit::sim::{Modes, StepOptions, scale_info, step_response, unity_loop};
use ctrlkit::stability::{
    analyze, characteristic, critical_gain, hurwitz_matrix, leading_minors, leading_minors_split,
    normalize, root_check, routh, steady_state,
};
use ctrlkit::tune::{Evaluator, Target, tune};
use ctrlkit::{C64, Poly, Tf};
use nalgebra::DMatrix;

/// Calls that panicked, with the panic's message.
struct Failures(RefCell<Vec<String>>);

impl Failures {
    fn new() -> Failures {
        Failures(RefCell::new(Vec::new()))
    }

    /// Run `f`; record `what` if it panics.
    fn run<T>(&self, what: impl Into<String>, f: impl FnOnce() -> T) {
        let what = what.into();
        let trace = std::env::var_os("NO_PANIC_TRACE").is_some();
        if trace {
            eprintln!("> {what}");
        }
        let start = std::time::Instant::now();
        let result = catch_unwind(AssertUnwindSafe(|| {
            let _ = f();
        }));
        if trace && start.elapsed().as_secs_f64() > 0.5 {
            eprintln!("SLOW {:.1} s: {what}", start.elapsed().as_secs_f64());
        }
        if let Err(e) = result {
            let msg = e
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            self.0.borrow_mut().push(format!("{what}: {msg}"));
        }
    }

    fn assert_none(self) {
        let f = self.0.into_inner();
        assert!(
            f.is_empty(),
            "{} call(s) panicked:\n{}",
            f.len(),
            f.join("\n")
        );
    }
}

const EDGE: [f64; 12] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::MAX,
    f64::MIN_POSITIVE,
    5e-324,
    1e300,
    -1e-300,
];

/// Coefficient lists (ascending): empty, zeros, degree 0, NaN/inf, huge/tiny, high degree.
fn coefficient_lists() -> Vec<Vec<f64>> {
    let v = vec![
        vec![],
        vec![0.0],
        vec![0.0, 0.0, 0.0],
        vec![5.0],
        vec![1.0, 1.0],
        vec![0.0, 1.0],
        vec![0.0, 0.0, 1.0],
        vec![1.0, 0.0, 1.0],
        vec![f64::NAN, 1.0],
        vec![1.0, f64::INFINITY],
        vec![f64::MAX, f64::MAX, f64::MAX],
        vec![5e-324, 1.0],
        vec![1.0, 5e-324],
        vec![1e-300, 1e300],
        vec![1e300, 1e-300, 1e300],
        vec![-1.0, 2.0, -3.0, 4.0],
        vec![1.0; 25],
        vec![1e150, 1e-150, 1e150, 1e-150, 1e150, 1e-150],
    ];
    v
}

/// Polynomials, including the non-finite ones the infallible constructors can hold.
fn polys() -> Vec<Poly> {
    let mut v: Vec<Poly> = coefficient_lists()
        .into_iter()
        .filter_map(|c| Poly::from_ascending(c).ok())
        .collect();
    v.push(Poly::zero());
    v.extend(EDGE.iter().map(|&x| Poly::constant(x)));
    v.push(Poly::monomial(f64::NAN, 3));
    v.push(Poly::monomial(1.0, 64));
    v.push(Poly::from_real_roots(&[f64::NAN, 1.0], 1.0));
    v.push(Poly::from_real_roots(&[1e200, -1e200, 1e200], 1e200));
    v.push(Poly::from_roots(&[C64::new(0.0, f64::INFINITY)], 1.0));
    v.push(Poly::constant(1e300).scale(1e300));
    v
}

/// Transfer functions: valid ones of every kind, and the non-finite ones that scaling and
/// products can make.
fn tfs() -> Vec<Tf> {
    let ps = polys();
    let mut v = Vec::new();
    // Each polynomial over 1 and over (s + 1)³, and 1 over each.
    let cube = Poly::from_descending(&[1.0, 3.0, 3.0, 1.0]).unwrap();
    for p in &ps {
        for (n, d) in [
            (p.clone(), Poly::constant(1.0)),
            (p.clone(), cube.clone()),
            (Poly::constant(1.0), p.clone()),
        ] {
            if let Ok(g) = Tf::new(n, d) {
                v.push(g);
            }
        }
    }
    let g = Tf::from_descending(&[1.0], &[1.0, 2.0, 1.0]).unwrap();
    v.push(Tf::one());
    v.push(Tf::integrator());
    v.push(Tf::from_descending(&[1.0, 0.0, 0.0], &[1.0]).unwrap());
    v.push(Tf::from_descending(&[1.0], &[1.0, 0.0, 1.0]).unwrap());
    v.push(Tf::from_descending(&[1.0], &[1.0, 0.0, 0.0, 0.0]).unwrap());
    v.push(Tf::from_descending(&[1.0], &[1.0, -1.0]).unwrap());
    // Non-finite gains and overflowing products are refused at construction; what can be
    // built is an input.
    let big = g.scale(1e300).unwrap();
    let built = [
        g.scale(f64::NAN),
        g.scale(f64::INFINITY),
        g.scale(0.0),
        big.series(&big),
        g.scale(5e-324),
    ];
    v.extend(built.into_iter().flatten());
    v
}

fn matrices() -> Vec<DMatrix<f64>> {
    vec![
        DMatrix::zeros(0, 0),
        DMatrix::zeros(0, 1),
        DMatrix::zeros(1, 0),
        DMatrix::from_element(1, 1, -1.0),
        DMatrix::from_element(1, 1, f64::NAN),
        DMatrix::from_element(2, 2, 1.0),
        DMatrix::from_element(2, 1, 1.0),
        DMatrix::from_element(1, 2, 1.0),
        DMatrix::from_element(3, 2, f64::MAX),
    ]
}

#[test]
fn poly_functions_never_panic() {
    let f = Failures::new();
    for c in coefficient_lists() {
        f.run(format!("Poly::from_ascending({c:?})"), || {
            Poly::from_ascending(c.clone())
        });
        f.run(format!("Poly::from_descending({c:?})"), || {
            Poly::from_descending(&c)
        });
    }
    for &x in &EDGE {
        for power in [0, 1, 5, 1000] {
            f.run(format!("Poly::monomial({x}, {power})"), || {
                Poly::monomial(x, power)
            });
        }
        f.run(format!("Poly::from_real_roots([{x}])"), || {
            Poly::from_real_roots(&[x, x], x)
        });
        f.run(format!("Poly::from_roots([{x}])"), || {
            Poly::from_roots(&[C64::new(x, x)], x)
        });
    }
    let ps = polys();
    for p in &ps {
        let w = format!("{p:?}");
        f.run(format!("coeffs etc. of {w}"), || {
            (
                p.coeffs().len(),
                p.descending(),
                p.degree(),
                p.is_zero(),
                p.leading(),
                p.coeff(0),
                p.coeff(usize::MAX),
                p.term_count(),
                p.zero_roots(),
            )
        });
        for &x in &EDGE {
            f.run(format!("eval({x}) of {w}"), || p.eval(x));
            f.run(format!("eval_complex({x}) of {w}"), || {
                p.eval_complex(C64::new(x, x))
            });
            f.run(format!("scale({x}) of {w}"), || p.scale(x));
        }
        f.run(format!("derivative of {w}"), || p.derivative());
        f.run(format!("deflate_zero_roots of {w}"), || {
            p.deflate_zero_roots()
        });
        f.run(format!("roots of {w}"), || p.roots());
        f.run(format!("format_with of {w}"), || p.format_with("s"));
        f.run(format!("Display of {w}"), || p.to_string());
        f.run(format!("balancing_exponent of {w}"), || {
            p.balancing_exponent()
        });
        for e in [0, 1, -1, 1100, -1100, i64::MAX, i64::MIN] {
            f.run(format!("monic_scaled({e}) of {w}"), || p.monic_scaled(e));
        }
        f.run(format!("neg of {w}"), || -p);
        for q in ps.iter().step_by(4) {
            let wq = format!("{q:?}");
            f.run(format!("{w} + {wq}"), || p + q);
            f.run(format!("{w} - {wq}"), || p - q);
            f.run(format!("{w} * {wq}"), || p * q);
            f.run(format!("{w} div_rem {wq}"), || p.div_rem(q));
        }
    }
    f.assert_none();
}

#[test]
fn exact_arithmetic_never_panics() {
    let f = Failures::new();
    for n in [0usize, 1, usize::MAX] {
        for bits in [0u64, 1, u64::MAX] {
            f.run(format!("exact::cost({n}, {bits})"), || exact::cost(n, bits));
        }
    }
    let lists = coefficient_lists();
    for c in &lists {
        f.run(format!("exact::from_f64({c:?})"), || {
            exact::from_f64(c).map(|p| (exact::max_bits(&p), p.degree(), p.coeffs().len()))
        });
        f.run(format!("exact::root_counts({c:?})"), || {
            exact::root_counts(c)
        });
        f.run(format!("exact::distinct_positive_roots({c:?})"), || {
            exact::distinct_positive_roots(c)
        });
        if let Some(p) = exact::from_f64(c) {
            f.run(format!("exact::distinct_positive({c:?})"), || {
                (exact::distinct_positive(&p), exact::is_zero(&p))
            });
        }
        for d in lists.iter().step_by(3) {
            f.run(format!("exact::crossing_polys({c:?}, {d:?})"), || {
                exact::crossing_polys(c, d).map(|x| {
                    (
                        exact::distinct_positive(&x.gain),
                        exact::distinct_positive_not_in(&x.phase, &x.singular),
                    )
                })
            });
            f.run(
                format!("exact::float_crossing_counts({c:?}, {d:?})"),
                || exact::float_crossing_counts(c, d),
            );
        }
    }
    f.assert_none();
}

#[test]
fn tf_functions_never_panic() {
    let f = Failures::new();
    for &k in &EDGE {
        f.run(format!("Tf::gain({k})"), || Tf::gain(k));
    }
    assert!(Tf::gain(f64::NAN).is_err() && Tf::gain(f64::NEG_INFINITY).is_err());
    for c in coefficient_lists() {
        f.run(format!("Tf::from_descending({c:?}, {c:?})"), || {
            Tf::from_descending(&c, &c)
        });
    }
    let gs = tfs();
    for g in &gs {
        let w = format!("{g:?}");
        f.run(format!("inspect {w}"), || {
            (
                g.num().degree(),
                g.den().degree(),
                g.relative_degree(),
                g.is_proper(),
                g.is_strictly_proper(),
                g.dc_gain().value(),
                g.to_string(),
            )
        });
        f.run(format!("neg/normalize_monic_den/inverse of {w}"), || {
            (g.neg(), g.normalize_monic_den(), g.inverse())
        });
        f.run(format!("unity_feedback of {w}"), || g.unity_feedback());
        f.run(format!("poles/zeros of {w}"), || (g.poles(), g.zeros()));
        for &x in &EDGE {
            f.run(format!("eval({x}) of {w}"), || g.eval(C64::new(x, x)));
            f.run(format!("scale({x}) of {w}"), || g.scale(x));
            f.run(format!("minreal({x}) of {w}"), || g.minreal(x));
        }
        f.run(format!("normalized of {w}"), || {
            g.normalized()
                .map(|n| (n.to_string(), n.eval(C64::new(0.0, 1.0))))
        });
        for h in gs.iter().step_by(13) {
            let wh = format!("{h:?}");
            f.run(format!("{w} series/parallel {wh}"), || {
                (g.series(h), g.parallel(h))
            });
            f.run(format!("{w} feedback {wh}"), || g.feedback(h));
        }
    }
    f.assert_none();
}

#[test]
fn stability_functions_never_panic() {
    let f = Failures::new();
    for p in polys() {
        let w = format!("{p:?}");
        f.run(format!("normalize {w}"), || normalize(&p));
        f.run(format!("hurwitz/minors {w}"), || {
            let h = hurwitz_matrix(&p);
            let (m, r) = leading_minors(&h);
            let (s, _) = leading_minors_split(&h);
            let s: Vec<_> = s
                .iter()
                .map(|x| (x.value(), x.in_range(), x.decimal()))
                .collect();
            (m, r, s)
        });
        f.run(format!("routh {w}"), || routh(&p));
        f.run(format!("analyze {w}"), || {
            analyze(&p).map(|s| {
                (
                    s.reason().to_string(),
                    s.verdict.name(),
                    s.method.name(),
                    root_check(&s),
                )
            })
        });
    }
    let bad_rows = [
        vec![],
        vec![vec![]],
        vec![vec![1.0, 2.0], vec![3.0]],
        vec![vec![f64::NAN; 3]; 3],
        vec![vec![0.0, 1.0, 2.0], vec![1.0], vec![2.0, 3.0]],
        vec![vec![1.0, 0.0], vec![0.0, 0.0], vec![0.0, 0.0]],
    ];
    for h in &bad_rows {
        f.run(format!("leading_minors({h:?})"), || {
            (leading_minors(h), leading_minors_split(h).1)
        });
    }
    let gs = tfs();
    for g in gs.iter().step_by(2) {
        let w = format!("{g:?}");
        f.run(format!("critical_gain {w}"), || critical_gain(g));
        for h in gs.iter().step_by(23) {
            f.run(format!("characteristic {w} / {h:?}"), || {
                characteristic(g, h)
            });
            for &a in &[1.0, 0.0, f64::NAN, f64::INFINITY] {
                f.run(format!("steady_state {w} / {h:?} ({a})"), || {
                    steady_state(g, h, a)
                });
            }
        }
    }
    f.assert_none();
}

#[test]
fn frequency_functions_never_panic() {
    let f = Failures::new();
    for g in tfs() {
        let g = &g;
        let w = format!("{g:?}");
        for &x in &EDGE {
            f.run(format!("response({x}) {w}"), || response(g, x));
        }
        f.run(format!("margins {w}"), || {
            margins(g).map(|m| default_range(g, &m))
        });
        f.run(format!("margins_counted {w}"), || margins_counted(g));
        for (lo, hi) in [
            (1e-2, 1e2),
            (0.0, 1.0),
            (-1.0, 1.0),
            (1e2, 1e-2),
            (f64::NAN, 1.0),
            (1.0, f64::INFINITY),
            (5e-324, f64::MAX),
        ] {
            for points in [0, 1, 100] {
                f.run(format!("bode({lo}, {hi}, {points}) {w}"), || {
                    bode(g, lo, hi, points)
                });
            }
        }
    }
    let g = Tf::from_descending(&[1.0], &[1.0, 1.0]).unwrap();
    f.run("bode(usize::MAX points)", || {
        bode(&g, 1.0, 10.0, usize::MAX)
    });
    f.assert_none();
}

#[test]
fn pid_functions_never_panic() {
    let f = Failures::new();
    for form in [Form::P, Form::Pi, Form::Pd, Form::Pid] {
        f.run(format!("{form:?} names"), || {
            (form.name(), form.has_integral(), form.has_derivative())
        });
    }
    for &kp in &EDGE {
        for &ki in &[0.0, 1.0, f64::NAN] {
            for &kd in &[0.0, 1.0, f64::INFINITY] {
                for &tf in &[0.0, -1.0, 1e-300, f64::NAN] {
                    let pid = Pid { kp, ki, kd, tf };
                    f.run(format!("{pid:?}"), || {
                        (pid.form(), pid.validate(), pid.tf())
                    });
                }
            }
        }
        f.run(format!("Pid::p({kp})"), || Pid::p(kp).tf());
    }
    f.assert_none();
}

#[test]
fn state_space_functions_never_panic() {
    let f = Failures::new();
    let ms = matrices();
    for a in &ms {
        for b in &ms {
            for c in &ms {
                for d in &ms {
                    f.run(format!("StateSpace::new({a}, {b}, {c}, {d})"), || {
                        StateSpace::new(a.clone(), b.clone(), c.clone(), d.clone())
                    });
                }
            }
        }
    }
    let one = |v: f64| DMatrix::from_element(1, 1, v);
    // Mismatched shapes and non-finite entries are refused up front.
    assert!(StateSpace::new(ms[5].clone(), ms[3].clone(), ms[3].clone(), ms[3].clone()).is_err());
    assert!(StateSpace::new(one(-1.0), one(1.0), one(1.0), DMatrix::zeros(1, 2)).is_err());
    assert!(StateSpace::new(one(f64::NAN), one(1.0), one(1.0), one(0.0)).is_err());
    let static_gain = StateSpace::new(
        DMatrix::zeros(0, 0),
        DMatrix::zeros(0, 1),
        DMatrix::zeros(1, 0),
        one(2.0),
    )
    .unwrap();
    let mimo = StateSpace::new(
        DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, -2.0]),
        DMatrix::identity(2, 2),
        DMatrix::identity(2, 2),
        DMatrix::zeros(2, 2),
    )
    .unwrap();
    let no_io = StateSpace::new(
        one(-1.0),
        DMatrix::zeros(1, 0),
        DMatrix::zeros(0, 1),
        DMatrix::zeros(0, 0),
    )
    .unwrap();
    let mut systems = vec![static_gain, mimo, no_io];
    for g in tfs() {
        let w = format!("{g:?}");
        f.run(format!("StateSpace::from_tf {w}"), || {
            if let Ok(s) = StateSpace::from_tf(&g) {
                systems.push(s);
            }
        });
    }
    for s in &systems {
        let w = format!("{s:?}");
        f.run(format!("inspect {w}"), || {
            (
                s.states(),
                s.inputs(),
                s.outputs(),
                s.a().len() + s.b().len() + s.c().len() + s.d().len(),
                s.is_finite(),
                s.clone().balanced(),
                s.poles(),
            )
        });
        for h in [1e-3, 0.0, -1.0, f64::NAN, f64::INFINITY, 1e300] {
            f.run(format!("discretize({h}) {w}"), || s.discretize(h));
        }
        for j in [0, 1, 5, usize::MAX] {
            f.run(format!("with_input_integrator({j}) {w}"), || {
                s.with_input_integrator(j)
            });
        }
    }
    for p in systems.iter().step_by(5) {
        for c in systems.iter().step_by(11) {
            for at in [DisturbanceAt::Input, DisturbanceAt::Output] {
                f.run(format!("closed_loop {p:?} {c:?} {at:?}"), || {
                    closed_loop(p, Some(c), Some(c), at)
                });
            }
        }
    }
    f.assert_none();
}

fn signals() -> Vec<Signal> {
    let mut v = vec![
        Signal::Zero,
        Signal::Samples(vec![]),
        Signal::Samples(vec![1.0, f64::NAN]),
        Signal::Samples(vec![1.0, 2.0, 3.0]),
    ];
    for &x in &EDGE {
        v.push(Signal::Step {
            amplitude: x,
            delay: x,
        });
        v.push(Signal::Ramp { slope: x, delay: x });
        v.push(Signal::Pulse {
            amplitude: 1.0,
            period: x,
            width: 0.5,
            delay: 0.0,
        });
        v.push(Signal::Pulse {
            amplitude: x,
            period: 1.0,
            width: x,
            delay: x,
        });
    }
    v
}

#[test]
fn signal_and_simulation_functions_never_panic() {
    let f = Failures::new();
    for s in signals() {
        let w = format!("{s:?}");
        f.run(format!("validate/is_ramp {w}"), || {
            (s.validate("u"), s.is_ramp())
        });
        for &t in &EDGE {
            for h in [0.1, 0.0, -1.0, f64::NAN] {
                f.run(format!("value/drive({t}, {h}) {w}"), || {
                    (s.value(t, h), s.drive(t, h))
                });
            }
            f.run(format!("pulse_count({t}) {w}"), || s.pulse_count(t));
            f.run(format!("breakpoints({t}) {w}"), || {
                s.validate("u").and_then(|_| s.breakpoints(t))
            });
        }
    }
    for &t in &EDGE {
        for n in [0, 1, 2, 10, usize::MAX] {
            f.run(format!("Grid::new({t}, {n})"), || {
                Grid::new(t, n).map(|g| {
                    (
                        g.step(),
                        g.time(0),
                        g.time(usize::MAX),
                        g.t_final(),
                        g.samples(),
                    )
                })
            });
        }
    }
    let g = Tf::from_descending(&[1.0], &[1.0, 2.0, 1.0]).unwrap();
    let ss = StateSpace::from_tf(&g).unwrap();
    let grid = Grid::new(1.0, 11).unwrap();
    for s in signals() {
        for inputs in [vec![], vec![s.clone()], vec![s.clone(), s.clone()]] {
            for outputs in [vec![], vec![0], vec![1], vec![0, 0], vec![usize::MAX]] {
                f.run(format!("simulate({inputs:?}, {outputs:?})"), || {
                    simulate(&ss, &inputs, grid, &outputs).map(|mut tr| {
                        let _ = (tr.times(), tr.time(usize::MAX), tr.grid(), tr.y().len());
                        let _ = (tr.inputs().len(), tr.system().states());
                        let _ = (tr.input_values(0), tr.input_values(usize::MAX));
                        let _ = (tr.state(0), tr.state(usize::MAX));
                        assert!(tr.scale(usize::MAX, 2.0).is_err());
                        let _ = tr.scale(0, f64::NAN);
                    })
                });
            }
        }
    }
    f.assert_none();
}

#[test]
fn step_functions_never_panic() {
    let f = Failures::new();
    let g = Tf::from_descending(&[1.0], &[1.0, 2.0, 1.0]).unwrap();
    let ss = StateSpace::from_tf(&g).unwrap();
    let mut options = vec![StepOptions::default()];
    for &x in &EDGE {
        let d = StepOptions::default();
        options.push(StepOptions { amplitude: x, ..d });
        options.push(StepOptions { band: x, ..d });
        options.push(StepOptions {
            t_final: Some(x),
            ..d
        });
        options.push(StepOptions {
            resolve: Some(x),
            ..d
        });
    }
    for n in [0, 1, 2, usize::MAX] {
        options.push(StepOptions {
            samples: Some(n),
            ..StepOptions::default()
        });
    }
    for o in &options {
        f.run(format!("step_response {o:?}"), || {
            o.validate()?;
            step_response(&ss, 0, 0, &g, o)
        });
    }
    for (input, output) in [(1, 0), (0, 1), (usize::MAX, usize::MAX)] {
        f.run(
            format!("step_response(input {input}, output {output})"),
            || step_response(&ss, input, output, &g, &StepOptions::default()),
        );
        // The windowed path (`resolve`) reads the trajectory by index too.
        let windowed = StepOptions {
            resolve: Some(1.0),
            ..StepOptions::default()
        };
        f.run(
            format!("step_response(input {input}, output {output}, resolve 1)"),
            || step_response(&ss, input, output, &g, &windowed),
        );
        f.run(
            format!("step_metrics(input {input}, output {output})"),
            || step_metrics(&ss, input, output, &g, 0.02, &mut StepWorkspace::default()),
        );
    }
    for band in EDGE {
        f.run(format!("step_metrics(band {band})"), || {
            step_metrics(&ss, 0, 0, &g, band, &mut StepWorkspace::default())
        });
    }
    for h in tfs().iter().step_by(7) {
        let w = format!("{h:?}");
        f.run(format!("unity_loop + step_response {w}"), || {
            let lp = unity_loop(h, None, DisturbanceAt::Output)?;
            let r = step_response(&lp.system, 0, 0, &lp.y_over_r, &StepOptions::default())?;
            let _ = scale_info(&r.info, f64::NAN);
            Ok::<_, Error>(())
        });
        f.run(format!("Modes {w}"), || {
            h.poles()
                .map(|p| Modes::of(&p))
                .map(|m| (m.horizon(0.02), m.horizon(f64::NAN), m.horizon(0.0)))
        });
    }
    let poles = [C64::new(f64::NAN, 0.0), C64::new(f64::INFINITY, 1.0)];
    f.run("Modes::of(non-finite)", || Modes::of(&poles).horizon(0.02));
    f.assert_none();
}

#[test]
fn tuner_functions_never_panic() {
    let f = Failures::new();
    let g = Tf::from_descending(&[1.0], &[1.0, 3.0, 3.0, 1.0]).unwrap();
    let mut targets = vec![Target::default()];
    for &x in &[f64::NAN, 0.0, -1.0, f64::INFINITY] {
        let d = Target::default();
        targets.push(Target {
            settling_time: x,
            ..d
        });
        targets.push(Target { overshoot: x, ..d });
        targets.push(Target {
            phase_margin: x,
            ..d
        });
        targets.push(Target {
            gain_margin_db: x,
            ..d
        });
        targets.push(Target { band: x, ..d });
    }
    for t in &targets {
        f.run(format!("Target::validate {t:?}"), || t.validate());
        if t.validate().is_ok() && *t != Target::default() {
            continue; // valid targets are no edge case, and each evaluator costs seconds
        }
        f.run(format!("Evaluator::new {t:?}"), || {
            Evaluator::new(&g, *t).map(|e| {
                for pid in [Pid::p(1.0), Pid::p(-1.0)] {
                    let _ = (e.closed_loop(&pid), e.evaluate(&pid));
                    let _ = (e.peak_control(&pid, 1.0), e.peak_control(&pid, f64::NAN));
                }
                e.evaluations()
            })
        });
    }
    for h in [
        Tf::from_descending(&[1.0], &[1.0, 1.0]).unwrap(),
        Tf::from_descending(&[1.0], &[1.0, -1.0]).unwrap(),
        Tf::from_descending(&[1.0, 0.0, 0.0], &[1.0]).unwrap(),
        Tf::one(),
        Tf::gain(0.0).unwrap(),
    ] {
        for form in [Form::P, Form::Pi] {
            f.run(format!("tune {h:?} {form:?}"), || {
                tune(&h, form, Target::default()).map(|t| t.best.pid)
            });
        }
    }
    f.assert_none();
}

/// Pins a panic found by this file: the tuner's sample count (`samples_for`) overflowed
/// `n as usize + 1` when the horizon times the fastest mode was huge but finite
/// (Kp = −1e300).
#[test]
fn evaluator_with_huge_or_nan_gains_does_not_panic() {
    let f = Failures::new();
    let g = Tf::from_descending(&[1.0], &[1.0, 3.0, 3.0, 1.0]).unwrap();
    let e = Evaluator::new(&g, Target::default()).unwrap();
    for pid in [Pid::p(f64::NAN), Pid::p(-1e300), Pid::p(1e300)] {
        f.run(format!("evaluate {pid:?}"), || {
            (e.closed_loop(&pid), e.evaluate(&pid))
        });
        f.run(format!("peak_control {pid:?}"), || {
            e.peak_control(&pid, 1.0)
        });
    }
    f.assert_none();
}

#[test]
fn error_functions_never_panic() {
    let f = Failures::new();
    for &x in &EDGE {
        f.run(format!("number({x})"), || number(x));
        f.run(format!("Error::invalid({x})"), || {
            let e = Error::invalid(ctrlkit::Param::Kp, x, "finite");
            (e.to_string(), e.is_bad_input())
        });
    }
    f.assert_none();
}
