//! Building the plant: one cylinder, and all 16 of Table 2 (the core of `pumpgrind tf --all`).

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

use pumpgrind::{Cylinder, ParamSet, Params, Plant, Variant, pneumatic};

fn bench(c: &mut Criterion) {
    let params = Params::defaults().expect("defaults are valid");
    let cyl = Cylinder::from_mm(80.0, 25.0, 100.0).expect("valid cylinder");
    c.bench_function("plant_build_one", |b| {
        b.iter(|| Plant::build(black_box(&params), black_box(cyl), Variant::Paper))
    });
    let set = ParamSet::defaults();
    c.bench_function("plant_build_table2_16", |b| {
        b.iter(|| {
            pneumatic::table2(black_box(&set))
                .expect("valid table")
                .into_iter()
                .map(|c| Plant::build(&params, c, Variant::Paper))
                .collect::<Vec<_>>()
        })
    });
    c.bench_function("params_defaults_resolve", |b| {
        b.iter(|| ParamSet::defaults().resolve())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
