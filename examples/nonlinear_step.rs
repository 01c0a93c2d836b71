//! 10 s of the D = 80/L = 100 position loop on the nonlinear plant under the PI the tuner
//! gives the corrected variant, continuous and sampled at 1 kHz: prints the step metrics,
//! the facts of the run and the wall time (`cargo run --release --example nonlinear_step`).

use std::time::Instant;

use ctrlkit::runtime::{AntiWindup, DerivativeOn, Law, Sampled};
use pumpgrind::Cylinder;
use pumpgrind::Params;
use pumpgrind::control::Pid;
use pumpgrind::pneumatic::closed_loop::{Drive, PositionLoop, options, simulate};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let p = Params::defaults()?;
    let c = Cylinder::from_mm(80.0, 25.0, 100.0)?;
    // `pumpgrind tune --bore 80 --stroke 100 --variant corrected`.
    let pid = Pid {
        kp: 2.356870432267965,
        ki: 0.09427481729071861,
        kd: 0.0,
        tf: 0.0,
    };
    let u = p.voltage_limit();
    let law = Law::new(pid, -u, u, AntiWindup::Clamping, DerivativeOn::Measurement)?;
    for (label, step) in [("0.1 mm", 1e-4), ("10 mm", 1e-2), ("60 mm", 6e-2)] {
        for sampled in [false, true] {
            let drive = if sampled {
                Drive::Sampled(Sampled::new(law, 1e-3, [0.0, 0.0])?)
            } else {
                Drive::Continuous(law)
            };
            let start = Instant::now();
            let mut sys = PositionLoop::new(&p, c, drive, step);
            let x0 = sys.initial_state(&p);
            let (r, _) = simulate(&mut sys, &x0, 10.0, &options(1e-8))?;
            let wall = start.elapsed();
            println!(
                "{label:>7} {:<10} settling {:>10} s  saturated {:.4} s  end stop {}  peak P1 {:.4} MPa P2 {:.4} MPa  air {:.4e} kg  steps {} restarts {}  wall {:.1} ms",
                if sampled { "1 kHz" } else { "continuous" },
                r.settling_time
                    .map_or("none".to_string(), |t| format!("{t:.6}")),
                r.saturated_s,
                r.hit_end_stop,
                r.peak_pressure.0 / 1e6,
                r.peak_pressure.1 / 1e6,
                r.air_mass_kg,
                r.stats.steps,
                r.stats.restarts,
                wall.as_secs_f64() * 1e3
            );
        }
    }
    Ok(())
}
