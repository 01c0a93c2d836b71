//! Simulation speed: the raw lifted ZOH recursion, a step response with exact StepInfo, the
//! full PID evaluation (build the loop, exact metrics, reused workspace), and the cost of a
//! 1M-sample step against its horizon (issue 9: it must not grow with t_final).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;

use pumpgrind::sim::signal::Signal;
use pumpgrind::sim::simulate::{Grid, simulate};
use pumpgrind::sim::ss::{DisturbanceAt, StateSpace, closed_loop};
use pumpgrind::sim::stepinfo::{StepWorkspace, step_metrics};
use pumpgrind::sim::{StepOptions, step_response, step_response_with};
use pumpgrind::{Cylinder, Params, Plant, Tf, Variant};

/// The D=80/L=100 plant's position transfer function.
fn plant_80_100() -> Tf {
    let params = Params::defaults().expect("defaults");
    let c = Cylinder::from_mm(80.0, 25.0, 100.0).expect("cylinder");
    let plant = Plant::build(&params, c, Variant::Paper).expect("plant");
    plant.position.tf.clone()
}

/// The D=80/L=100 position loop with a filtered PID: 3 plant + 2 controller states.
fn five_state_loop() -> (StateSpace, Tf) {
    pid_loop(&plant_80_100())
}

fn pid_loop(g: &Tf) -> (StateSpace, Tf) {
    // C(s) = Kp + Ki/s + Kd·s/(Tf·s + 1), Kp = 5, Ki = 0.05, Kd = 0.02, Tf = 0.01: settles in
    // 3.6 s, inside the 20 s horizon.
    let pid = Tf::from_descending(
        &[5.0 * 0.01 + 0.02, 5.0 + 0.05 * 0.01, 0.05],
        &[0.01, 1.0, 0.0],
    )
    .expect("pid");
    let ss = closed_loop(
        &StateSpace::from_tf(g).expect("plant ss"),
        Some(&StateSpace::from_tf(&pid).expect("pid ss")),
        None,
        DisturbanceAt::Output,
    )
    .expect("loop");
    let channel = g
        .series(&pid)
        .expect("series")
        .unity_feedback()
        .expect("channel");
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
    // The same with the metrics' buffers reused (a tuner's loop).
    let mut ws = StepWorkspace::default();
    c.bench_function("step_stepinfo_5state_10k_workspace", |b| {
        b.iter(|| step_response_with(black_box(&ss), 0, 0, &channel, &opts, &mut ws))
    });
    // The full PID evaluation of a tuner: build the loop from the plant and the controller,
    // exact metrics (no trajectory is kept), workspace reused.
    let g = plant_80_100();
    c.bench_function("pid_evaluation_build_and_exact_metrics", |b| {
        b.iter(|| {
            let (ss, channel) = pid_loop(black_box(&g));
            step_metrics(&ss, 0, 0, &channel, 0.02, &mut ws)
        })
    });
    // A 1M-sample step of the D=80/L=100 closed position loop against its horizon: the cost
    // is that of the samples, whatever t_final (was 10 ms at 100 s, 58 s at 400 s).
    let cl = closed_loop(
        &StateSpace::from_tf(&g).expect("plant ss"),
        None,
        None,
        DisturbanceAt::Output,
    )
    .expect("loop");
    let y_r = g.unity_feedback().expect("channel");
    let mut group = c.benchmark_group("step_80_100_1M_samples");
    group.sample_size(10);
    for t_final in [100.0, 400.0, 2000.0] {
        let opts = StepOptions {
            t_final: Some(t_final),
            samples: Some(1_000_000),
            ..StepOptions::default()
        };
        group.bench_function(format!("t_final_{t_final}s"), |b| {
            b.iter(|| step_response(black_box(&cl), 0, 0, &y_r, &opts))
        });
    }
    group.finish();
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
