//! `pumpgrind force`: the grinding-force setpoint of Eq. 1.

use std::fmt::Write as _;

use pumpgrind::grinding::Setpoint;
use pumpgrind::grinding::{Conditions, RATIO_RANGE, setpoint};
use serde::Serialize;

use super::cli::ForceArgs;
use super::fmt::{newtons, num};
use super::{params_file, render};

pub fn run(a: &ForceArgs) -> anyhow::Result<String> {
    // The setpoint does not depend on the parameter set, but a bad --params file is still an
    // error, as on every subcommand.
    params_file::load(a.common.params.as_deref())?;
    let c = Conditions {
        depth_mm: a.depth_mm,
        feed_m_min: a.feed_m_min,
        speed_m_min: a.speed_m_min,
    };
    let s = setpoint(&c, a.ratio)?;
    if a.common.json {
        return render::json(&Shown {
            conditions: &c,
            setpoint: &s,
        });
    }
    let mut out = String::new();
    writeln!(
        out,
        "Grinding force (Eq. 1): f_r = {} mm, f_av = {} m/min, v_w = {} m/min",
        num(c.depth_mm),
        num(c.feed_m_min),
        num(c.speed_m_min)
    )?;
    writeln!(
        out,
        "  F_t = 169·f_r^0.62·f_av^0.44·v_w^0.69 = {} N",
        newtons(s.tangential_n)
    )?;
    if s.ratio.0 == s.ratio.1 {
        writeln!(
            out,
            "  F_n = ratio·F_t = {}·F_t = {} N   (force setpoint)",
            num(s.ratio.0),
            newtons(s.normal_n.0)
        )?;
    } else {
        writeln!(
            out,
            "  F_n = ratio·F_t, ratio {}–{} (paper §2): {} – {} N   (give --ratio for one setpoint)",
            RATIO_RANGE.0,
            RATIO_RANGE.1,
            newtons(s.normal_n.0),
            newtons(s.normal_n.1)
        )?;
    }
    Ok(out)
}

/// `force --json`: the conditions, then the setpoint's fields (docs/json.md).
#[derive(Serialize)]
struct Shown<'a> {
    conditions: &'a Conditions,
    #[serde(flatten)]
    setpoint: &'a Setpoint,
}
