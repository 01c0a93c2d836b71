//! Hurwitz minors + Routh array (`stability::analyze`) of a degree-10 polynomial and of the
//! plant's closed position loop; stability margins of the open position loop (counted in
//! floating point) and of a loop whose count falls back to the exact path.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

use pumpgrind::stability::{analyze, hurwitz_matrix, leading_minors, normalize, routh};
use pumpgrind::{C64, Poly};

fn bench(c: &mut Criterion) {
    // Degree 10, stable, roots spread over two decades.
    let roots: Vec<C64> = [
        C64::new(-0.5, 0.0),
        C64::new(-1.0, 3.0),
        C64::new(-1.0, -3.0),
        C64::new(-2.0, 0.0),
        C64::new(-0.3, 7.0),
        C64::new(-0.3, -7.0),
        C64::new(-5.0, 0.0),
        C64::new(-4.0, 12.0),
        C64::new(-4.0, -12.0),
        C64::new(-20.0, 0.0),
    ]
    .to_vec();
    let p10 = Poly::from_roots(&roots, 1.0);
    c.bench_function("analyze_deg10", |b| b.iter(|| analyze(black_box(&p10))));
    c.bench_function("hurwitz_minors_deg10", |b| {
        b.iter(|| leading_minors(&hurwitz_matrix(black_box(&p10))))
    });
    c.bench_function("routh_deg10", |b| b.iter(|| routh(black_box(&p10))));
    c.bench_function("normalize_deg10", |b| b.iter(|| normalize(black_box(&p10))));
    c.bench_function("balancing_exponent_deg10", |b| {
        b.iter(|| black_box(&p10).balancing_exponent())
    });
    let plant = Poly::from_descending(&[2.8498e-7, 1.1399e-6, 1.0910e-2, 2.1341e-3])
        .expect("finite coefficients");
    c.bench_function("analyze_plant_position_loop", |b| {
        b.iter(|| analyze(black_box(&plant)))
    });
    // The exact path: a false zero row in the float array (issue 9).
    let pz = Poly::from_descending(&[3.0, 2.0, 0.0, 0.0, 3.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0])
        .expect("finite coefficients");
    c.bench_function("analyze_exact_deg10", |b| {
        b.iter(|| analyze(black_box(&pz)))
    });
    // Margins of the plant's open position loop with K = 3 (verified, exactly counted).
    let l =
        pumpgrind::Tf::from_descending(&[3.0 * 2.1341e-3], &[2.8498e-7, 1.1399e-6, 1.0910e-2, 0.0])
            .expect("finite coefficients");
    c.bench_function("margins_plant_position_loop", |b| {
        b.iter(|| pumpgrind::freq::margins(black_box(&l)))
    });
    // A gain polynomial with a double root (|L| touches 1): the float count cannot decide,
    // the exact path counts.
    let tangent =
        pumpgrind::Tf::from_descending(&[2.0], &[1.0, 1.0, 4.25]).expect("finite coefficients");
    c.bench_function("margins_tangent_exact_fallback", |b| {
        b.iter(|| pumpgrind::freq::margins(black_box(&tangent)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
