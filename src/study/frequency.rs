//! Frequency response and margins of an open loop C·G (gain and phase margins, delay margin),
//! and whether the loop is stable when closed with unity feedback.

use serde::Serialize;

use super::CylinderPlant;
use super::metrics::MarginSummary;
use crate::control::Pid;
use crate::error::Result;
use crate::freq::{self, Margins};
use crate::pneumatic::loops::{Loop, open_with};
use crate::stability::{analyze, characteristic};
use crate::tf::Tf;

/// One point of a frequency response.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FreqPoint {
    /// ω, rad/s.
    #[serde(serialize_with = "crate::num::f64")]
    pub w: f64,
    /// |L(jω)|, dB.
    #[serde(serialize_with = "crate::num::f64")]
    pub magnitude_db: f64,
    /// ∠L(jω), degrees.
    #[serde(serialize_with = "crate::num::f64")]
    pub phase_deg: f64,
}

/// The frequency response of an open loop L and its margins.
#[derive(Debug, Clone, Serialize)]
pub struct FrequencyResponse {
    /// Numerator of L, descending powers.
    #[serde(serialize_with = "crate::num::vec_f64")]
    pub num: Vec<f64>,
    /// Denominator of L, descending powers.
    #[serde(serialize_with = "crate::num::vec_f64")]
    pub den: Vec<f64>,
    /// Its margins.
    pub margins: MarginSummary,
    /// The verdict of the unity-feedback loop (the margins describe a stable loop only).
    pub closed_loop: &'static str,
    /// The response, log-spaced over the range that shows the crossovers.
    pub frequency: Vec<FreqPoint>,
    /// L itself.
    #[serde(skip)]
    pub open_loop: Tf,
    /// The margins as the core computes them.
    #[serde(skip)]
    pub raw_margins: Margins,
}

/// The frequency response of `l` at `points` frequencies over [`freq::default_range`] (its
/// lower end raised to `w_floor` when given), its margins and the closed-loop verdict.
pub fn frequency_response(
    l: &Tf,
    points: usize,
    w_floor: Option<f64>,
) -> Result<FrequencyResponse> {
    let m = freq::margins(l)?;
    let closed = analyze(&characteristic(&super::closable(l)?, &Tf::one()))?;
    let (w0, w1) = freq::default_range(l, &m)?;
    let w0 = w_floor.map_or(w0, |f| w0.max(f));
    let frequency = freq::bode(l, w0, w1, points)?
        .iter()
        .map(|p| FreqPoint {
            w: p.w,
            magnitude_db: p.magnitude_db,
            phase_deg: p.phase_deg,
        })
        .collect();
    Ok(FrequencyResponse {
        num: l.num().descending(),
        den: l.den().descending(),
        margins: MarginSummary::from(&m),
        closed_loop: closed.verdict.name(),
        frequency,
        open_loop: l.clone(),
        raw_margins: m,
    })
}

/// The frequency response of loop `l` of one cylinder with controller `c`
/// ([`open_with`]: C·G of the simulated transfer function).
pub fn loop_response(
    p: &CylinderPlant,
    l: Loop,
    c: Option<&Pid>,
    points: usize,
    w_floor: Option<f64>,
) -> Result<FrequencyResponse> {
    frequency_response(&open_with(&p.plant, l, c)?, points, w_floor)
}

/// The margins of loop `l` of one cylinder with controller `c`, without the response.
pub fn loop_margins(p: &CylinderPlant, l: Loop, c: Option<&Pid>) -> Result<Margins> {
    Ok(freq::margins(&open_with(&p.plant, l, c)?)?)
}
