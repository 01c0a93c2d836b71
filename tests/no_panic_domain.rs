//! No public function of the domain library panics (issue 10, item 4), the counterpart of
//! ctrlkit's `no_panic` test for the pneumatic side: every parameter at both ends of its
//! accepted range (and just outside, and non-finite), cylinders at the corners of their
//! ranges, the valve law at any pressure ratio, the grinding force and the disturbance
//! scenario at edge values, and the study functions on the plants these make — all under
//! `catch_unwind`. A Result-returning function must answer Ok or Err; an Ok must carry finite
//! numbers where the type promises them.

use std::cell::RefCell;
use std::collections::HashSet;
use std::panic::{AssertUnwindSafe, catch_unwind};

use pumpgrind::disturbance::{Scenario, simulate_scenario};
use pumpgrind::grinding::{self, Conditions};
use pumpgrind::paper;
use pumpgrind::pneumatic::loops::{self, Contact, Loop};
use pumpgrind::pneumatic::params::{Origin, SPECS};
use pumpgrind::pneumatic::valve::{self, Orifice, Regime};
use pumpgrind::pneumatic::{Cylinder, check_dimension, max_rod_mm};
use pumpgrind::pneumatic::{catalogue, iso6358};
use pumpgrind::sim::StepOptions;
use pumpgrind::study::plants::CylinderPlant;
use pumpgrind::study::{frequency, stability, steps};
use pumpgrind::{ParamSet, Params, Plant, Variant};

/// Calls that panicked (with the panic's message) or answered a non-finite number, and the
/// plants already analysed.
struct Failures(RefCell<Vec<String>>, RefCell<HashSet<String>>);

impl Failures {
    fn new() -> Failures {
        Failures(RefCell::new(Vec::new()), RefCell::new(HashSet::new()))
    }

    /// `true` the first time `key` is seen. The analyses of [`analyse`] are deterministic
    /// functions of the plant (same inputs, same outputs: a panic or a non-finite number
    /// would recur), so a plant equal in every field to one already analysed — many values
    /// of a parameter the linear plant does not depend on give the default plant — is
    /// built and checked again but not analysed again.
    fn first(&self, key: String) -> bool {
        self.1.borrow_mut().insert(key)
    }

    /// Run `f`; record `what` if it panics.
    fn run<T>(&self, what: impl Into<String>, f: impl FnOnce() -> T) -> Option<T> {
        let what = what.into();
        let start = std::time::Instant::now();
        let r = catch_unwind(AssertUnwindSafe(f));
        if std::env::var_os("NO_PANIC_TRACE").is_some() && start.elapsed().as_secs_f64() > 0.2 {
            eprintln!("SLOW {:.2} s: {what}", start.elapsed().as_secs_f64());
        }
        match r {
            Ok(v) => Some(v),
            Err(e) => {
                let msg = e
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                self.0.borrow_mut().push(format!("{what}: panicked: {msg}"));
                None
            }
        }
    }

    fn check(&self, what: &str, ok: bool) {
        if !ok {
            self.0
                .borrow_mut()
                .push(format!("{what}: non-finite result"));
        }
    }

    fn assert_none(self) {
        let f = self.0.into_inner();
        assert!(f.is_empty(), "{} failure(s):\n{}", f.len(), f.join("\n"));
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

/// Values to try for a parameter whose accepted range is `spec.accepted`: the ends of the
/// range, just outside them, and the edge values.
fn values_for(lo: f64, hi: f64) -> Vec<f64> {
    let mut v = vec![
        lo,
        hi,
        lo * (1.0 - 1e-12),
        hi * (1.0 + 1e-12),
        (lo + hi) / 2.0,
    ];
    v.extend(EDGE);
    v
}

fn range_of(a: pumpgrind::pneumatic::params::Accepted) -> (f64, f64) {
    use pumpgrind::pneumatic::params::Accepted;
    match a {
        Accepted::Positive => (f64::MIN_POSITIVE, 1e300),
        Accepted::NonNegative => (0.0, 1e300),
        Accepted::LeftOpen(lo, hi) | Accepted::Open(lo, hi) | Accepted::Closed(lo, hi) => (lo, hi),
    }
}

/// Every analysis of the study layer that is cheap enough to run hundreds of times, on one
/// cylinder and variant of a parameter set (the closed-loop steps only when `steps`). Errors are answers; panics and non-finite Ok
/// values are failures.
fn analyse(f: &Failures, tag: &str, params: &Params, c: Cylinder, v: Variant, steps: bool) {
    let Some(Ok(cp)) = f.run(format!("{tag}: CylinderPlant::build"), || {
        CylinderPlant::build(params, c, v)
    }) else {
        return;
    };
    if let Some(Ok(plant)) = f.run(format!("{tag}: Plant::build"), || {
        Plant::build(params, c, v)
    }) {
        let co = plant.coefficients();
        f.check(
            &format!("{tag}: coefficients"),
            [co.a1, co.a2, co.a3, co.b0].iter().all(|x| x.is_finite()),
        );
        f.run(format!("{tag}: eq24"), || plant.eq24());
    }
    // The key: the plant's `Debug` form, every field (f64s as their shortest round-trip
    // text, so -0.0 and 0.0 differ) — equal keys are bit-identical plants.
    if !f.first(format!("{cp:?} steps={steps}")) {
        return;
    }
    for l in [
        Loop::Position,
        Loop::Force(Contact::None),
        Loop::Force(Contact::SpringDamper),
    ] {
        let t = format!("{tag} {}", l.name());
        f.run(format!("{t}: margins"), || loops::margins(&cp.plant, l));
        f.run(format!("{t}: critical gain"), || {
            loops::numeric_critical_gain(&cp.plant, l)
        });
        for k in [0.0, 1.0, -1.0, f64::NAN, 1e300] {
            f.run(format!("{t}: characteristic k={k}"), || {
                loops::characteristic(&cp.plant, l, k)
            });
        }
        f.run(format!("{t}: loop_margins"), || {
            frequency::loop_margins(&cp, l, None)
        });
        f.run(format!("{t}: stability"), || {
            stability::stability(std::slice::from_ref(&cp), l)
        });
        let pid = match l {
            Loop::Position => paper::position_pid(1.0),
            Loop::Force(_) => paper::force_pid(cp.dims.bore_mm, cp.dims.stroke_mm),
        };
        if !steps {
            continue;
        }
        let opts = StepOptions::default();
        if let Some(Ok(r)) = f.run(format!("{t}: closed_step"), || {
            steps::closed_step(&cp, l, Some(&pid), &opts)
        }) {
            f.check(
                &format!("{t}: closed_step samples"),
                r.trajectory.y().iter().flatten().all(|y| y.is_finite()),
            );
        }
    }
}

/// Each scalar parameter at the ends of its range, just outside, and at edge values: `set`
/// refuses or accepts, `resolve` refuses or resolves, and the plants of the corner cylinders
/// build or refuse — none panics.
#[test]
fn every_parameter_at_its_edges_answers_without_panic() {
    let f = Failures::new();
    let corners = [
        Cylinder::from_mm(25.0, 10.0, 25.0).unwrap(),
        Cylinder::from_mm(80.0, 25.0, 100.0).unwrap(),
    ];
    for spec in SPECS {
        let (lo, hi) = range_of(spec.accepted);
        for x in values_for(lo, hi) {
            let tag = format!("{} = {x:e}", spec.key);
            let mut set = ParamSet::defaults();
            let accepted = f
                .run(format!("{tag}: set"), || {
                    set.set(spec.key, Some(x), Origin::Override("test".into()))
                })
                .is_some_and(|r| r.is_ok());
            if !accepted {
                continue;
            }
            let Some(Ok(params)) = f.run(format!("{tag}: resolve"), || set.resolve()) else {
                continue;
            };
            for c in corners {
                for v in [Variant::Paper, Variant::Corrected] {
                    analyse(
                        &f,
                        &format!("{tag} D={}", c.bore() * 1e3),
                        &params,
                        c,
                        v,
                        true,
                    );
                }
            }
        }
        // null for a required key is refused, never a panic.
        let mut set = ParamSet::defaults();
        f.run(format!("{}: set null", spec.key), || {
            set.set(spec.key, None, Origin::Default)
        });
    }
    let mut set = ParamSet::defaults();
    f.run("set unknown key", || {
        set.set("no_such_key", Some(1.0), Origin::Default)
    });
    f.run("get unknown key", || set.get(""));
    f.assert_none();
}

/// Cylinders at and beyond the corners of their ranges, with the default parameters.
#[test]
fn cylinders_at_their_corners_answer_without_panic() {
    let f = Failures::new();
    let params = Params::defaults().unwrap();
    let (b_lo, b_hi) = pumpgrind::pneumatic::BORE_RANGE_MM;
    let (s_lo, s_hi) = pumpgrind::pneumatic::STROKE_RANGE_MM;
    let mut bores = vec![b_lo, b_hi, 50.0];
    bores.extend(EDGE);
    let mut strokes = vec![s_lo, s_hi, 100.0];
    strokes.extend(EDGE);
    for &d in &bores {
        let max_rod = f.run(format!("max_rod_mm({d})"), || max_rod_mm(d));
        let mut rods = vec![pumpgrind::pneumatic::ROD_MIN_MM, d / 2.0];
        if let Some(m) = max_rod {
            rods.push(m);
        }
        rods.extend(EDGE);
        for &rod in &rods {
            for &l in &strokes {
                let tag = format!("D={d:e} d={rod:e} L={l:e}");
                let Some(Ok(c)) = f.run(format!("{tag}: from_mm"), || Cylinder::from_mm(d, rod, l))
                else {
                    continue;
                };
                f.check(
                    &format!("{tag}: areas and volumes"),
                    [c.a1(), c.a2(), c.v1(), c.v2()]
                        .iter()
                        .all(|x| x.is_finite() && *x > 0.0),
                );
                // The exact step metrics of a 1 m bore on a 1 mm stroke take seconds each
                // (a lightly damped mode; bounded by the metric budget, see issue 9's
                // speed notes): steps only up to the paper's largest bore.
                for v in [Variant::Paper, Variant::Corrected] {
                    analyse(&f, &tag, &params, c, v, d <= 100.0);
                }
            }
        }
    }
    for x in EDGE {
        f.run(format!("check_dimension({x})"), || {
            check_dimension(
                pumpgrind::error::Param::Cylinder(pumpgrind::error::Dimension::Bore),
                x,
                (10.0, 100.0),
            )
        });
    }
    f.assert_none();
}

/// The valve law at any pressures and voltage, and the paper's lookups at any dimension.
#[test]
fn valve_law_and_paper_lookups_answer_without_panic() {
    let f = Failures::new();
    let params = Params::defaults().unwrap();
    let orifice = Orifice::of(&params);
    let mut xs = EDGE.to_vec();
    xs.extend([0.5, 0.528, 0.99, 1.0, 1.01, 2.0, 0.1e6, 0.7e6]);
    for &k in &[1.4, 1.0, 5.0 / 3.0, f64::NAN, 0.0, -1.0] {
        f.run(format!("critical_ratio({k})"), || valve::critical_ratio(k));
        for &r in &xs {
            f.run(format!("phi({r}, {k})"), || valve::phi(r, k));
            f.run(format!("dphi_dr({r}, {k})"), || valve::dphi_dr(r, k));
            f.run(format!("Regime::at({r}, {k})"), || Regime::at(r, k));
        }
    }
    for &u in &xs {
        for &p_up in &xs {
            for &p_down in &xs {
                f.run(format!("mass_flow({u}, {p_up}, {p_down})"), || {
                    orifice.mass_flow(u, p_up, p_down)
                });
                f.run(format!("jacobian({u}, {p_up}, {p_down})"), || {
                    orifice.jacobian(u, p_up, p_down)
                });
            }
        }
    }
    f.run("linearize(defaults)", || valve::linearize(&params));
    // The ISO 6358 law, its conversions and the catalogue at any number.
    let iso = Orifice::of(&params.with_valve_model(valve::ValveModel::Iso6358));
    for &u in &xs {
        for &p_up in &xs {
            for &p_down in &xs {
                f.run(format!("iso mass_flow({u}, {p_up}, {p_down})"), || {
                    iso.mass_flow(u, p_up, p_down)
                });
                f.run(format!("iso jacobian({u}, {p_up}, {p_down})"), || {
                    iso.jacobian(u, p_up, p_down)
                });
            }
        }
    }
    for &b in &xs {
        for &m in &xs {
            let s = iso6358::IsoShape { b, m };
            for &r in &xs {
                f.run(format!("psi({r}; {b}, {m})"), || {
                    (s.psi(r), s.dpsi_dr(r), s.regime(r))
                });
            }
            f.run(format!("conductance_from_nominal_flow({m}; {b})"), || {
                iso6358::conductance_from_nominal_flow(m, s)
            });
        }
    }
    let cat = catalogue::default().unwrap();
    let cyl = pumpgrind::Cylinder::from_mm(80.0, 25.0, 100.0).unwrap();
    for &p1 in &xs {
        for &p2 in &xs {
            for &v in &xs {
                f.run(format!("smallest_for_speed({p1}, {p2}, {v})"), || {
                    catalogue::smallest_for_speed(&cat, &params, &cyl, p1, p2, v).map(|x| x.1)
                });
            }
        }
    }
    for text in [
        "",
        "{",
        "[]",
        "{\"valves\": 1}",
        "{\"valves\": [{}]}",
        "\u{0}",
    ] {
        f.run(format!("catalogue::parse({text:?})"), || {
            catalogue::parse(text).is_err()
        });
    }
    for &d in &xs {
        f.run(format!("fig13({d})"), || paper::fig13(d));
        f.run(format!("position_pid({d})"), || paper::position_pid(d));
        for &l in &xs {
            f.run(format!("table3_kp({d}, {l})"), || paper::table3_kp(d, l));
            f.run(format!("force_pid({d}, {l})"), || paper::force_pid(d, l));
        }
    }
    f.assert_none();
}

/// Eq. 1 and the Fig. 19 scenario at edge values: refused or answered, finite when answered.
#[test]
fn grinding_force_and_scenario_answer_without_panic() {
    let f = Failures::new();
    let mut xs = EDGE.to_vec();
    xs.extend([0.02, 1.5, 30.0]);
    for &depth_mm in &xs {
        for &feed_m_min in &xs {
            for &speed_m_min in &xs {
                let c = Conditions {
                    depth_mm,
                    feed_m_min,
                    speed_m_min,
                };
                let tag = format!("Conditions({depth_mm}, {feed_m_min}, {speed_m_min})");
                if let Some(Ok(ft)) = f.run(format!("{tag}: tangential_force"), || {
                    grinding::tangential_force(&c)
                }) {
                    f.check(&tag, ft.is_finite());
                }
                for ratio in [None, Some(2.0), Some(f64::NAN), Some(0.0), Some(1e300)] {
                    f.run(format!("{tag}: setpoint({ratio:?})"), || {
                        grinding::setpoint(&c, ratio)
                    });
                }
            }
        }
    }
    let plant = Plant::build(
        &Params::defaults().unwrap(),
        Cylinder::from_mm(80.0, 25.0, 100.0).unwrap(),
        Variant::Paper,
    )
    .unwrap();
    let pid = paper::force_pid(80.0, 100.0);
    for (contact, x) in [Contact::None, Contact::SpringDamper]
        .into_iter()
        .flat_map(|c| EDGE.into_iter().map(move |x| (c, x)))
    {
        let g = Loop::Force(contact).simulated(&plant);
        let variants = [
            Scenario {
                reference: x,
                ..Scenario::default()
            },
            Scenario {
                amplitude: x,
                ..Scenario::default()
            },
            Scenario {
                period: x,
                ..Scenario::default()
            },
            Scenario {
                width: x,
                ..Scenario::default()
            },
            Scenario {
                delay: x,
                ..Scenario::default()
            },
            Scenario {
                t_final: x,
                ..Scenario::default()
            },
            Scenario {
                step: x,
                ..Scenario::default()
            },
            Scenario {
                band: x,
                ..Scenario::default()
            },
        ];
        for (i, s) in variants.iter().enumerate() {
            for pulses in [false, true] {
                if let Some(Ok(o)) = f.run(format!("scenario field {i} = {x}, {pulses}"), || {
                    simulate_scenario(g, Some(&pid), s, pulses)
                }) {
                    f.check(
                        &format!("scenario field {i} = {x}: outcome"),
                        !o.stable
                            || (o.y.iter().all(|y| y.is_finite())
                                && o.average_error_pct.is_finite()),
                    );
                }
            }
        }
    }
    f.assert_none();
}
