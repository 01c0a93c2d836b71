//! What the paper reports (listed in docs/paper.md): its controllers and the figures to compare
//! our model with. Kept in one place so every comparison quotes the same numbers.

use crate::control::Pid;

/// The derivative filter assumed for the paper's controllers, which give Kd without one:
/// Simulink's default filter coefficient N = 100, Tf = 1/N s.
pub const ASSUMED_TF: f64 = 0.01;

/// The paper's position controller with proportional gain `kp` (Table 3, Fig. 13):
/// Ki = 1e-9, Kd = 1e-6 (in effect proportional, erratum 12).
pub fn position_pid(kp: f64) -> Pid {
    Pid {
        kp,
        ki: 1e-9,
        kd: 1e-6,
        tf: ASSUMED_TF,
    }
}

/// Table 3's proportional gain for a cylinder; only the L = 100 and L = 80 mm rows survive, so
/// any other cylinder has no paper value (`None`).
pub fn table3_kp(bore_mm: f64, stroke_mm: f64) -> Option<f64> {
    match (bore_mm.round() as i64, stroke_mm.round() as i64) {
        (80, 100) => Some(10.0),
        (80, 80) => Some(8.5),
        (50, 100 | 80) => Some(3.5),
        (32, 100 | 80) => Some(1.5),
        (25, 100 | 80) => Some(0.9),
        _ => None,
    }
}

/// One bore of Fig. 13 (L = 100 mm): the caption's proportional gain and the transition
/// time the paper reads off the figure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fig13 {
    /// Bore D, mm.
    pub bore_mm: f64,
    /// The caption's Kp (with Ki = 1e-9, Kd = 1e-6: [`position_pid`]).
    pub kp: f64,
    /// The transition time, s.
    pub settling_time: f64,
}

/// Fig. 13's caption gains per bore and the transition times the paper reads off it, s.
pub const FIG13: [Fig13; 4] = [
    Fig13 {
        bore_mm: 80.0,
        kp: 5.0,
        settling_time: 4.0,
    },
    Fig13 {
        bore_mm: 50.0,
        kp: 3.0,
        settling_time: 2.5,
    },
    Fig13 {
        bore_mm: 32.0,
        kp: 0.9,
        settling_time: 3.5,
    },
    Fig13 {
        bore_mm: 25.0,
        kp: 0.9,
        settling_time: 2.0,
    },
];

/// Fig. 13's entry for a bore, mm (`None`: the figure has no curve for it, no paper value).
pub fn fig13(bore_mm: f64) -> Option<Fig13> {
    FIG13.iter().copied().find(|f| f.bore_mm == bore_mm)
}

/// The paper's force controller (Fig. 16–17): Kp = 1e-4, Ki = 1e-6, Kd = 1e-6, and for
/// D = 80 mm at L = 50 and 25 mm Kp = 2e-4, Kd = 1e-5.
pub fn force_pid(bore_mm: f64, stroke_mm: f64) -> Pid {
    let big = bore_mm.round() as i64 == 80 && matches!(stroke_mm.round() as i64, 50 | 25);
    Pid {
        kp: if big { 2e-4 } else { 1e-4 },
        ki: 1e-6,
        kd: if big { 1e-5 } else { 1e-6 },
        tf: ASSUMED_TF,
    }
}

/// Position transition times without PID (Fig. 7–8), s, per bore.
pub const POSITION_WITHOUT_PID: [(f64, f64); 4] =
    [(80.0, 20.0), (50.0, 8.0), (32.0, 3.0), (25.0, 1.5)];

/// Force transition times without PID (Fig. 9–10), s, per bore (with impact and oscillation).
pub const FORCE_WITHOUT_PID: [(f64, f64); 2] = [(80.0, 0.3), (50.0, 0.4)];

/// Average steady-state errors of Fig. 19, %: without PID, with PID, with PID and no
/// disturbance.
pub const FIG19_AVERAGE_ERROR: [f64; 3] = [5.95, 0.785, 0.042];
