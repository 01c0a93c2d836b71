use super::*;
use crate::control::Pid;
use crate::pneumatic::closed_loop::{P1, P2, last_crossing, options};
use crate::pneumatic::operating::params_for_load;
use crate::pneumatic::params::ParamSet;
use ctrlkit::ode::{self, Output, System};
use ctrlkit::runtime::{AntiWindup, DerivativeOn, Law};

/// A preload a grinding cell uses (the issue's `--load 373N`): δ0 = 373 N / Ke = 3.73 mm.
const PRELOAD: f64 = 373.0;

/// A proportional force controller (the plant integrates: at u = 0 the closed chambers hold
/// the force). On the sensor's 1e-3 V/N, Kp = 0.1 settles a 1 N step in 0.32 s without
/// overshoot; Kp = 0.3 excites the ≈ 180 rad/s mode (the piston on Ke and the air springs,
/// ζ ≈ 0.08 from Ce) until u changes sign, and the valve's 4.2× asymmetry then pumps a
/// growing limit cycle.
const FORCE_PID: Pid = Pid {
    kp: 0.1,
    ki: 0.0,
    kd: 0.0,
    tf: 0.0,
};

fn setup(preload: f64) -> (Params, Cylinder) {
    let c = Cylinder::from_mm(80.0, 25.0, 100.0).unwrap();
    let p = params_for_load(&ParamSet::defaults(), &c, preload, "test").unwrap();
    (p, c)
}

fn law(p: &Params, pid: Pid) -> Law {
    let u = p.voltage_limit();
    Law::new(pid, -u, u, AntiWindup::Clamping, DerivativeOn::Measurement).unwrap()
}

fn run_loop(
    mut sys: ForceLoop,
    p: &Params,
    t_final: f64,
    rtol: f64,
) -> (ForceLoop, ForceResponse, Solution) {
    let x0 = sys.initial_state(p);
    let (r, sol) = simulate(&mut sys, &x0, t_final, &options(rtol)).unwrap();
    (sys, r, sol)
}

fn step(df: f64, t_final: f64, rtol: f64) -> (ForceLoop, ForceResponse, Solution) {
    let (p, c) = setup(PRELOAD);
    let sys = ForceLoop::new(&p, c, Drive::Continuous(law(&p, FORCE_PID)), PRELOAD + df);
    run_loop(sys, &p, t_final, rtol)
}

#[test]
fn at_rest_in_contact_under_the_preload() {
    let (p, c) = setup(PRELOAD);
    let mut sys = ForceLoop::new(&p, c, Drive::Continuous(law(&p, FORCE_PID)), PRELOAD);
    let x0 = sys.initial_state(&p);
    // The contact holds the balance pressures' force (to the rounding of Ke·(F0/Ke)).
    assert!(
        (sys.start - PRELOAD).abs() < 1e-9 * PRELOAD,
        "{}",
        sys.start
    );
    sys.setpoint = sys.start;
    assert!(
        (sys.measured.contact.penetration(0.0) - PRELOAD / p.contact_stiffness()).abs() < 1e-15
    );
    let mut dx = [1.0; STATES];
    sys.rhs(0.0, &x0, &mut dx);
    assert_eq!(sys.voltage(0.0, &x0), (0.0, 0.0));
    for (i, d) in dx.iter().enumerate() {
        if i != V {
            assert_eq!(*d, 0.0, "state {i}");
        }
    }
    assert!(dx[V].abs() < 1e-12 * PRELOAD / sys.plant.mass, "{}", dx[V]);
}

#[test]
fn no_contact_force_while_the_gap_is_open() {
    let (p, c) = setup(PRELOAD);
    let gap = p.approach_gap();
    let sys = ForceLoop::new(&p, c, Drive::Continuous(law(&p, FORCE_PID)), PRELOAD).with_gap(gap);
    let (sys, r, sol) = run_loop(sys, &p, 0.5, 1e-8);
    let t1 = r.first_contact.expect("the head reaches the part");
    assert!(t1 > 0.0);
    for (k, t) in sol.t.iter().enumerate() {
        if *t < t1 {
            assert_eq!(r.force[k], 0.0, "t {t}");
            assert!(sol.x[k][Y] <= gap + 1e-12, "t {t}: y {}", sol.x[k][Y]);
        }
    }
    // The approach under the preload's net force F0 (plus the opening valve) from rest
    // covers the gap no later than free acceleration by F0 alone: t1 ≤ √(2·M·gap/F0).
    let t_free = (2.0 * sys.plant.mass * gap / PRELOAD).sqrt();
    assert!(t1 <= t_free * (1.0 + 1e-6), "{t1} vs {t_free}");
    // The first contact is a located event at δ = 0.
    let touch = sol
        .events
        .iter()
        .find(|e| {
            matches!(
                e.event.kind,
                EventKind::State {
                    index: EV_TOUCH,
                    rising: true
                }
            )
        })
        .expect("touch event");
    assert!(
        (touch.event.t - t1).abs() < 1e-12,
        "{} vs {t1}",
        touch.event.t
    );
    assert!(r.peak_force > 0.0 && r.time_in_contact > 0.0);
}

#[test]
fn piston_stays_inside_the_stroke() {
    // The part out of reach (10 mm beyond the end of the stroke): the controller sees no
    // force, opens the valve fully and drives the piston into its end stop.
    let (p, c) = setup(PRELOAD);
    let h = c.stroke() / 2.0;
    let sys =
        ForceLoop::new(&p, c, Drive::Continuous(law(&p, FORCE_PID)), PRELOAD).with_gap(h + 0.01);
    let (_, r, _) = run_loop(sys, &p, 1.0, 1e-7);
    assert!(r.response.hit_end_stop);
    assert!(r.first_contact.is_none() && r.peak_force == 0.0);
    let reach = r.response.y.iter().fold(0.0f64, |m, y| m.max(y.abs()));
    assert!(reach > h && reach - h < 1e-3, "{reach}");
}

#[test]
fn closed_valve_under_the_contact_force_is_adiabatic() {
    // Valve closed (u = 0): the part moved 2 mm away from the rest position, so the contact
    // first pushes less than the balance force and the piston follows the part out, rings on
    // the contact spring and settles. Each chamber is closed: P·V^n stays constant.
    let (p, c) = setup(PRELOAD);
    let mut sys = ForceLoop::new(&p, c, Drive::Voltage(|_| 0.0), PRELOAD);
    sys.measured.contact.surface += 2e-3;
    let x0 = sys.initial_state(&p);
    let (r, sol) = simulate(&mut sys, &x0, 0.2, &options(1e-11)).unwrap();
    let n = sys.plant.n;
    let (v10, v20) = sys.plant.volumes(x0[Y]);
    let inv = |x: &[f64]| {
        let (v1, v2) = sys.plant.volumes(x[Y]);
        (
            x[P1] * v1.powf(n) / (x0[P1] * v10.powf(n)) - 1.0,
            x[P2] * v2.powf(n) / (x0[P2] * v20.powf(n)) - 1.0,
        )
    };
    let travel = r.response.y.iter().fold(0.0f64, |m, y| m.max(*y));
    assert!(travel > 1e-3, "the piston must move: {travel}");
    for x in &sol.x {
        let (a, b) = inv(x);
        assert!(a.abs() < 1e-9 && b.abs() < 1e-9, "{a:e} {b:e}");
    }
    assert_eq!(r.response.air_mass_kg, 0.0);
}

/// The in-contact plant linearised by finite differences of [`NonlinearPlant::rhs`] at the
/// rest state (the contact force as the load), u → 0⁺: ẋ = A·x + B·u on x = (y, v, P1, P2)
/// as deviations. Central differences in x (the rhs is smooth there: δ0 > 0, F_c > 0, u = 0
/// with one valve direction per side), a one-sided difference in u (the flow is linear in
/// the opening for u > 0, so exact up to rounding).
fn linearise(sys: &ForceLoop, x0: &[f64; STATES]) -> ([[f64; 4]; 4], [f64; 4]) {
    let f = |x: [f64; 4], u: f64| {
        let s = crate::pneumatic::nonlinear::State::from_array(x);
        let fc = sys.measured.contact.force(x[0], x[1]);
        sys.plant.rhs(&s, u, fc).unwrap().to_array()
    };
    let base = [x0[Y], x0[V], x0[P1], x0[P2]];
    let scale = [1e-3, 1e-2, 1e5, 1e5];
    let mut a = [[0.0; 4]; 4];
    for j in 0..4 {
        let h = 1e-6 * scale[j];
        let (mut xp, mut xm) = (base, base);
        xp[j] += h;
        xm[j] -= h;
        let (fp, fm) = (f(xp, 0.0), f(xm, 0.0));
        for (row, (p, m)) in a.iter_mut().zip(fp.iter().zip(&fm)) {
            row[j] = (p - m) / (2.0 * h);
        }
    }
    let (f1, f0) = (f(base, 1e-3), f(base, 0.0));
    let b = [0, 1, 2, 3].map(|i| (f1[i] - f0[i]) / 1e-3);
    (a, b)
}

/// The linear force loop: the linearised plant, the contact force F0 + Ke·y + Ce·v, the
/// same controller law (never saturated in a small step), the settling band observed.
struct LinearForce {
    a: [[f64; 4]; 4],
    b: [f64; 4],
    law: Law,
    ks: f64,
    ke: f64,
    ce: f64,
    f0: f64,
    fref: f64,
    band: f64,
}

impl LinearForce {
    fn force(&self, x: &[f64]) -> f64 {
        self.f0 + self.ke * x[0] + self.ce * x[1]
    }
}

impl System for LinearForce {
    fn dim(&self) -> usize {
        6
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        let (r, m) = (self.ks * self.fref, self.ks * self.force(x));
        let u = self.law.output(&[x[4], x[5]], r, m).u;
        for ((d, row), b) in dx.iter_mut().zip(&self.a).zip(&self.b) {
            *d = row.iter().zip(x).map(|(a, xj)| a * xj).sum::<f64>() + b * u;
        }
        let [di, dz] = self.law.rhs(&[x[4], x[5]], r, m);
        dx[4] = di;
        dx[5] = dz;
    }
    fn event_count(&self) -> usize {
        2
    }
    fn events(&self, _t: f64, x: &[f64], g: &mut [f64]) {
        let e = self.force(x) - self.fref;
        let b = self.band * (self.fref - self.f0).abs();
        g[0] = b - e;
        g[1] = e + b;
    }
    fn observe_only(&self, _index: usize) -> bool {
        true
    }
}

fn linear_settling(sys: &ForceLoop, x0: &[f64; STATES], law: Law, t_final: f64) -> f64 {
    let (a, b) = linearise(sys, x0);
    let mut lin = LinearForce {
        a,
        b,
        law,
        ks: sys.measured.sensor_gain,
        ke: sys.measured.contact.stiffness,
        ce: sys.measured.contact.damping,
        f0: sys.start,
        fref: sys.setpoint,
        band: sys.band,
    };
    let z = law.initial_state(0.0, lin.ks * lin.fref, lin.ks * lin.f0);
    let opts = ode::Options {
        rtol: 1e-10,
        atol: vec![1e-13, 1e-12, 1e-5, 1e-5, 1e-10, 1e-10],
        method: ode::Method::Esdirk34,
        max_steps: 1_000_000,
        max_step: None,
    };
    let sol = ode::integrate(
        &mut lin,
        0.0,
        &[0.0, 0.0, 0.0, 0.0, z[0], z[1]],
        t_final,
        &Output::Steps,
        &opts,
    )
    .unwrap();
    let end = lin.force(&sol.x_end);
    assert!(
        (end - lin.fref).abs() < lin.band * (lin.fref - lin.f0).abs(),
        "linear unsettled"
    );
    last_crossing(&sol, &[0, 1])
}

#[test]
fn small_force_step_settles_as_its_linearisation() {
    let df = 1.0;
    let (sys, r, _) = step(df, 2.0, 1e-9);
    let ts = r.response.settling_time.expect("settles");
    // One valve direction only (the one-sided linearisation's): u never goes below rounding
    // of its initial Kp·K_s·ΔF = 1e-4 V.
    let u0 = r.response.u[0];
    assert!(
        r.response.u.iter().all(|u| *u >= -1e-6 * u0),
        "one valve direction only"
    );
    assert!(!r.contact_opened && r.response.saturated_s == 0.0);
    let (p, _) = setup(PRELOAD);
    let mut s2 = sys.clone();
    let x0 = s2.initial_state(&p);
    let tl = linear_settling(&s2, &x0, law(&p, FORCE_PID), 2.0);
    let rel = (ts - tl) / tl;
    assert!(rel.abs() < 0.01, "nonlinear {ts} vs linear {tl}: {rel}");
}

#[test]
fn halving_the_tolerances_changes_the_force_metrics_by_less_than_1e_6() {
    let (_, a, _) = step(20.0, 1.0, 1e-10);
    let (_, b, _) = step(20.0, 1.0, 5e-11);
    let (ta, tb) = (
        a.response.settling_time.unwrap(),
        b.response.settling_time.unwrap(),
    );
    assert!(((ta - tb) / tb).abs() < 1e-6, "settling {ta} vs {tb}");
    assert!(((a.peak_force - b.peak_force) / b.peak_force).abs() < 1e-6);
    let (fa, fb) = (a.force[a.force.len() - 1], b.force[b.force.len() - 1]);
    assert!(((fa - fb) / fb).abs() < 1e-6, "final force {fa} vs {fb}");
}

#[test]
fn a_fast_approach_bounces_off_the_part() {
    // 10 mm before the part the preload alone accelerates the head to ≥ √(2·F0·g/M) =
    // 1.22 m/s; on Ke = 1e5 N/m (ω = √(Ke/M) = 141 rad/s) that swings δ by ≈ v/ω = 8.6 mm
    // about the static δ0 = F0/Ke = 3.7 mm: more than δ0, so the head leaves the part.
    let (p, c) = setup(PRELOAD);
    let gap = 0.01;
    let sys = ForceLoop::new(&p, c, Drive::Continuous(law(&p, FORCE_PID)), PRELOAD).with_gap(gap);
    let (sys, r, sol) = run_loop(sys, &p, 0.5, 1e-8);
    let t1 = r.first_contact.expect("reaches the part");
    assert!(r.contact_opened, "bounces");
    // Contact time plus the time off the part after t1 is the time after t1; off the part
    // no force, on it none that pulls.
    assert!(r.time_in_contact > 0.0 && r.time_in_contact < 0.5 - t1 - 1e-3);
    assert!(r.force.iter().all(|f| *f >= 0.0));
    // The impact's peak exceeds the preload.
    assert!(r.peak_force > PRELOAD, "{}", r.peak_force);
    // The opening is a located event: the head leaves at δ = 0 or where the damper would pull.
    let opened = sol.events.iter().any(|e| {
        matches!(
            e.event.kind,
            EventKind::State {
                index: EV_TOUCH,
                rising: false
            } | EventKind::State {
                index: EV_PULL,
                rising: false
            }
        ) && e.event.t > t1
    });
    assert!(opened);
    assert!(
        r.response
            .y
            .iter()
            .all(|y| *y < sys.measured.contact.surface + 0.02)
    );
}

/// An observer that only counts the points it is handed.
struct Count(usize);
impl ode::Observer<ForceLoop> for Count {
    fn point(&mut self, _sys: &ForceLoop, _t: f64, _x: &[f64]) {
        self.0 += 1;
    }
}

/// The live fold ([`simulate_observed`]) gives the stored run's facts, exactly: a bounce off
/// the part (the first contact a located event, then an opening) and a small step that
/// stays in contact, with every point handed over and no trace kept.
#[test]
fn observed_run_folds_the_stored_facts() {
    let (p, c) = setup(PRELOAD);
    let make = |gap: Option<f64>, df: f64| {
        let sys = ForceLoop::new(&p, c, Drive::Continuous(law(&p, FORCE_PID)), PRELOAD + df);
        gap.map_or(sys.clone(), |g| sys.with_gap(g))
    };
    for (gap, df, opens) in [(Some(0.01), 0.0, true), (None, 1.0, false)] {
        let (_, stored, sol) = run_loop(make(gap, df), &p, 0.5, 1e-8);
        let mut sys = make(gap, df);
        let x0 = sys.initial_state(&p);
        let mut n = Count(0);
        let (live, opened) = simulate_observed(&mut sys, &x0, 0.5, &options(1e-8), &mut n).unwrap();
        assert_eq!(opened, opens);
        assert_eq!(opened, stored.contact_opened);
        assert_eq!(n.0, sol.t.len());
        assert!(live.t.is_empty() && live.u.is_empty());
        let s = &stored.response;
        assert_eq!(live.settling_time, s.settling_time);
        assert_eq!(live.saturated_s, s.saturated_s);
        assert_eq!(live.peak_pressure, s.peak_pressure);
        assert_eq!(live.hit_end_stop, s.hit_end_stop);
        assert_eq!(live.air_mass_kg, s.air_mass_kg);
        assert_eq!(live.stats, s.stats);
    }
}
