//! Speed of the nonlinear closed loops (issue 11): 10 s of the D = 80/L = 100 position loop
//! under the PI the tuner gives the corrected variant, on the nonlinear plant (Eq. 2–19),
//! continuous controller, a 10 mm step, rtol 1e-8 and 1e-6.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

use ctrlkit::runtime::{AntiWindup, DerivativeOn, Law};
use pumpgrind::control::Pid;
use pumpgrind::pneumatic::closed_loop::{Drive, PositionLoop, options, simulate};
use pumpgrind::{Cylinder, Params};

/// `pumpgrind tune --bore 80 --stroke 100 --variant corrected`.
const TUNED: Pid = Pid {
    kp: 2.356870432267965,
    ki: 0.09427481729071861,
    kd: 0.0,
    tf: 0.0,
};

fn position_10s(rtol: f64, step: f64) -> usize {
    let p = Params::defaults().expect("defaults");
    let c = Cylinder::from_mm(80.0, 25.0, 100.0).expect("cylinder");
    let u = p.voltage_limit();
    let law = Law::new(
        TUNED,
        -u,
        u,
        AntiWindup::Clamping,
        DerivativeOn::Measurement,
    )
    .expect("law");
    let mut sys = PositionLoop::new(&p, c, Drive::Continuous(law), step);
    let x0 = sys.initial_state(&p);
    let (r, _) = simulate(&mut sys, &x0, 10.0, &options(rtol)).expect("simulate");
    r.stats.steps
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("nonlinear");
    g.sample_size(10);
    for (name, rtol) in [
        ("position_10s_10mm_rtol1e-8", 1e-8),
        ("position_10s_10mm_rtol1e-6", 1e-6),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| black_box(position_10s(black_box(rtol), 1e-2)))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
