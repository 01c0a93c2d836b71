//! Benchmarks of the polynomial / transfer-function core.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use pumpgrind::C64;
use pumpgrind::poly::Poly;
use pumpgrind::tf::{MINREAL_REL_TOL, Tf};

fn benches(c: &mut Criterion) {
    let plant = Poly::from_descending(&[2.8498e-7, 1.1399e-6, 1.0910e-2, 0.0])
        .unwrap_or_else(|_| Poly::zero());
    c.bench_function("roots_deg3_plant", |b| b.iter(|| black_box(&plant).roots()));

    let r10: Vec<C64> = vec![
        C64::new(-1e-3, 0.0),
        C64::new(-0.05, 0.0),
        C64::new(-2.0, 195.6),
        C64::new(-2.0, -195.6),
        C64::new(-30.0, 0.0),
        C64::new(-400.0, 900.0),
        C64::new(-400.0, -900.0),
        C64::new(-2500.0, 0.0),
        C64::new(-5.0, 12.0),
        C64::new(-5.0, -12.0),
    ];
    let p10 = Poly::from_roots(&r10, 3.0e-7);
    c.bench_function("roots_deg10", |b| b.iter(|| black_box(&p10).roots()));

    let (m, f, kp, v1v2, b0) = (5.0, 20.0, 1.9141e5, 5.6997e-8, 2.1341e-3);
    let q = Poly::from_descending(&[m, f, kp]).unwrap_or_else(|_| Poly::zero());
    let g = Tf::new(q.scale(b0), &Poly::monomial(v1v2, 1) * &q).unwrap_or_else(|_| Tf::one());
    c.bench_function("minreal_pneumatic", |b| {
        b.iter(|| black_box(&g).minreal(MINREAL_REL_TOL))
    });
}

criterion_group!(core, benches);
criterion_main!(core);
