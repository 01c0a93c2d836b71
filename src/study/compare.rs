//! The numbers the paper reports beside ours (docs/paper.md): transition times without PID
//! (Fig. 7–10), with Fig. 13's gains, and Fig. 19's average errors.

use serde::Serialize;

use super::CylinderPlant;
use super::fig19::Fig19;
use crate::paper;

/// One number the paper reports and ours.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Pair {
    /// The bore it is read for, mm (`None`: not per bore).
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub bore_mm: Option<f64>,
    /// The paper's value.
    #[serde(serialize_with = "crate::num::f64")]
    pub paper: f64,
    /// Ours (`None`: no value, e.g. the response does not settle or the cylinder is absent).
    #[serde(serialize_with = "crate::num::opt_f64")]
    pub ours: Option<f64>,
}

/// The paper vs pumpgrind.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PaperVsOurs {
    /// Position transition times without PID at L = 100 mm (Fig. 7), s.
    pub position_without_pid: Vec<Pair>,
    /// Force transition times without PID at L = 100 mm (Fig. 9–10), s.
    pub force_without_pid: Vec<Pair>,
    /// Position transition times with Fig. 13's gains at L = 100 mm, s.
    pub fig13: Vec<Pair>,
    /// Fig. 19's average errors, %, in the order of its cases.
    pub fig19: Vec<Pair>,
}

/// The settling times (s, one per plant, in the order of `plants`) of three studies —
/// position and force without PID, position with Fig. 13's gains — read at L = 100 mm for each
/// bore the paper reports, and Fig. 19's average errors, beside the paper's values
/// ([`paper::POSITION_WITHOUT_PID`], [`paper::FORCE_WITHOUT_PID`], [`paper::FIG13`],
/// [`paper::FIG19_AVERAGE_ERROR`]).
pub fn paper_vs_ours(
    plants: &[CylinderPlant],
    position: &[Option<f64>],
    force: &[Option<f64>],
    fig13: &[Option<f64>],
    fig19: Option<&Fig19>,
) -> PaperVsOurs {
    let at = |ts: &[Option<f64>], d: f64| {
        plants
            .iter()
            .position(|c| c.is(d, 100.0))
            .and_then(|i| ts.get(i).copied().flatten())
    };
    let pairs = |ts: &[Option<f64>], reported: &mut dyn Iterator<Item = (f64, f64)>| {
        reported
            .map(|(d, paper)| Pair {
                bore_mm: Some(d),
                paper,
                ours: at(ts, d),
            })
            .collect()
    };
    PaperVsOurs {
        position_without_pid: pairs(position, &mut paper::POSITION_WITHOUT_PID.into_iter()),
        force_without_pid: pairs(force, &mut paper::FORCE_WITHOUT_PID.into_iter()),
        fig13: pairs(
            fig13,
            &mut paper::FIG13.iter().map(|f| (f.bore_mm, f.settling_time)),
        ),
        fig19: fig19.map_or_else(Vec::new, |f| {
            f.cases
                .iter()
                .zip(paper::FIG19_AVERAGE_ERROR)
                .map(|(c, paper)| Pair {
                    bore_mm: None,
                    paper,
                    ours: Some(c.outcome.average_error_pct),
                })
                .collect()
        }),
    }
}
