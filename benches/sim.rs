//! Simulation speed: the raw lifted ZOH recursion, and a step response with exact StepInfo.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;

use pumpgrind::sim::signal::Signal;
use pumpgrind::sim::simulate::{Grid, simulate};
use pumpgrind::sim::ss::{DisturbanceAt, StateSpace, closed_loop};
use pumpgrind::sim::{StepOptions, step_response};
use pumpgrind::{Cylinder, Params, Plant, Tf, Variant};

/// The D=80/L=100 position loop with a filtered PID: 3 plant + 2 controller states.
fn five_state_loop() -> (StateSpace, Tf) {
    let params = Params::defaults().expect("defaults");
    let c = Cylinder::from_mm(80.0, 25.0, 100.0).expect("cylinder");
    let plant = Plant::build(&params, c, Variant::Paper).expect("plant");
    let g = plant.position.tf.clone();
    // C(s) = Kp + Ki/s + Kd·s/(Tf·s + 1), Kp = 5, Ki = 0.05, Kd = 0.02, Tf = 0.01: settles in
    // 3.6 s, inside the 20 s horizon.
    let pid = Tf::from_descending(
        &[5.0 * 0.01 + 0.02, 5.0 + 0.05 * 0.01, 0.05],
        &[0.01, 1.0, 0.0],
    )
    .expect("pid");
    let ss = closed_loop(
        &StateSpace::from_tf(&g).expect("plant ss"),
        Some(&StateSpace::from_tf(&pid).expect("pid ss")),
        None,
        DisturbanceAt::Output,
    )
    .expect("loop");
    let channel = g.series(&pid).unity_feedback().expect("channel");
    (ss, channel)
}

fn bench(c: &mut Criterion) {
    let (ss, channel) = five_state_loop();
    assert_eq!(ss.states(), 5);
    let opts = StepOptions {
        t_final: Some(20.0),
        samples: Some(10_000),
        ..StepOptions::default()
    };
    c.bench_function("step_stepinfo_5state_10k", |b| {
        b.iter(|| step_response(black_box(&ss), 0, 0, &channel, &opts))
    });
    let samples = 1_000_000;
    let grid = Grid::new(100.0, samples).expect("grid");
    let inputs = [Signal::step(1.0), Signal::Zero];
    let mut group = c.benchmark_group("raw_sim_5state");
    group.throughput(Throughput::Elements(samples as u64));
    group.bench_function("1M_samples", |b| {
        b.iter(|| simulate(black_box(&ss), &inputs, grid, &[0]))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
