//! Speed of the nonlinear closed loops (issue 11): 10 s of the D = 80/L = 100 position loop
//! under the PI the tuner gives the corrected variant, on the nonlinear plant (Eq. 2–19),
//! continuous controller, a 10 mm step, rtol 1e-8 and 1e-6 with the loops' method
//! (`closed_loop::options`: `Method::Auto`) and at 1e-8 with ESDIRK3(4) alone (the method
//! before it); the 60 mm step that drives the piston onto its end stop (2 s); and 10 s of the
//! force loop through the contact spring-damper (the contact model: the position loop has
//! none), a 100 N step on the preload under a P controller on the force sensor.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

use ctrlkit::ode::Method;
use ctrlkit::runtime::{AntiWindup, DerivativeOn, Law};
use pumpgrind::control::Pid;
use pumpgrind::pneumatic::closed_loop::force::{self, ForceLoop};
use pumpgrind::pneumatic::closed_loop::{Drive, PositionLoop, options, simulate};
use pumpgrind::{Cylinder, Params};

/// `pumpgrind tune --bore 80 --stroke 100 --variant corrected`.
const TUNED: Pid = Pid {
    kp: 2.356870432267965,
    ki: 0.09427481729071861,
    kd: 0.0,
    tf: 0.0,
};

/// The force loop's P controller on the 1e-3 V/N sensor (settles a small step in ≈ 0.3 s).
const FORCE_P: Pid = Pid {
    kp: 0.1,
    ki: 0.0,
    kd: 0.0,
    tf: 0.0,
};

fn law(p: &Params, pid: Pid) -> Law {
    let u = p.voltage_limit();
    Law::new(pid, -u, u, AntiWindup::Clamping, DerivativeOn::Measurement).expect("law")
}

fn position(rtol: f64, step: f64, t_final: f64, method: Option<Method>) -> usize {
    let p = Params::defaults().expect("defaults");
    let c = Cylinder::from_mm(80.0, 25.0, 100.0).expect("cylinder");
    let mut sys = PositionLoop::new(&p, c, Drive::Continuous(law(&p, TUNED)), step);
    let x0 = sys.initial_state(&p);
    let mut o = options(rtol);
    if let Some(m) = method {
        o.method = m;
    }
    let (r, _) = simulate(&mut sys, &x0, t_final, &o).expect("simulate");
    r.stats.steps
}

fn force_10s(rtol: f64, df: f64) -> usize {
    let p = Params::defaults().expect("defaults");
    let c = Cylinder::from_mm(80.0, 25.0, 100.0).expect("cylinder");
    let f0 = pumpgrind::pneumatic::operating::held_force(&p, &c);
    let drive = Drive::Continuous(law(&p, FORCE_P));
    let mut sys = ForceLoop::new(&p, c, drive, f0 + df);
    let x0 = sys.initial_state(&p);
    let (r, _) = force::simulate(&mut sys, &x0, 10.0, &options(rtol)).expect("simulate");
    r.response.stats.steps
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("nonlinear");
    g.sample_size(10);
    for (name, rtol, method) in [
        ("position_10s_10mm_rtol1e-9_default", 1e-9, None),
        ("position_10s_10mm_rtol1e-8", 1e-8, None),
        ("position_10s_10mm_rtol1e-6", 1e-6, None),
        (
            "position_10s_10mm_rtol1e-8_esdirk34",
            1e-8,
            Some(Method::Esdirk34),
        ),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| black_box(position(black_box(rtol), 1e-2, 10.0, method)))
        });
    }
    g.bench_function("position_2s_60mm_end_stop_rtol1e-7", |b| {
        b.iter(|| black_box(position(black_box(1e-7), 6e-2, 2.0, None)))
    });
    g.bench_function("force_contact_10s_100N_rtol1e-8", |b| {
        b.iter(|| black_box(force_10s(black_box(1e-8), 100.0)))
    });
    g.bench_function("force_contact_10s_100N_rtol1e-9_default", |b| {
        b.iter(|| black_box(force_10s(black_box(1e-9), 100.0)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
