//! The nonlinear force loop with contact (issue 11, item 3): the plant of
//! [`crate::pneumatic::nonlinear`] pressing the grinding head on the workpiece through a
//! contact spring–damper, under the PID of [`ctrlkit::runtime`] acting on the measured force.
//!
//! # Model
//!
//! The workpiece surface is at y_w (m from mid-stroke); the penetration is δ = y − y_w and the
//! contact force (positive pushing the piston back, i.e. the load F_L of Eq. 19)
//!
//! ```text
//! F_c = max(0, Ke·δ + Ce·δ̇)   for δ > 0,      F_c = 0   for δ ≤ 0
//! ```
//!
//! never pulls: the contact opens either when the head leaves the surface (δ = 0) or when the
//! damper would pull (Ke·δ + Ce·δ̇ = 0 with δ > 0) — both located as events, as is the
//! closing at δ = 0, where F_c jumps from 0 to Ce·δ̇ (an impact). The sensor measures
//! K_s·F_c (V); the setpoint F_ref (N) enters the controller as r_V = K_s·F_ref, so the
//! controller error is K_s·(F_ref − F_c) in V, and the valve voltage
//! u = clamp(Kp·e + I + D, ±u_max) as in the position loop.
//!
//! # Initial state: in contact, at rest
//!
//! A grinding cell runs with the head on the part: the force loop acts on a preloaded
//! contact. The rest state with the valve closed (u = 0) is the balance point of the
//! parameter set (mid-stroke, P10, P20) with the contact holding the static force those
//! pressures produce, F0 = [`held_force`] (2.82 kN for D = 80 at the paper's Δp; choose the
//! preload with [`crate::pneumatic::operating::params_for_load`]): the contact force
//! *replaces* the load of the position loop. So the surface sits at y_w = −F0/Ke (the spring
//! compressed by δ0 = F0/Ke at y = 0), the controller's integral and error are zero at
//! F_ref = F0, and a setpoint F_ref ≠ F0 is a force step from rest. That is also the point
//! the linear force loop with contact is linearised at.
//!
//! [`ForceLoop::with_gap`] starts instead with the head a gap *before* the surface
//! (y_w = gap, the approach): the same pressures then accelerate the piston under F0 (the
//! approach is not a rest state: nothing holds the piston but the contact it is heading for),
//! while the controller sees zero force and opens the valve — the impact and bounce of a
//! head driven onto the part.
//!
//! States and their order are the position loop's ([`super::STATES`]).

use ctrlkit::ode::{EventKind, EventRecord, Observer, Options, Solution};

use super::{ClosedLoop, Drive, Measured, OUTPUT_EVENTS, Response, STATES, V, Y, time_where};
use crate::error::Result;
use crate::pneumatic::Cylinder;
use crate::pneumatic::nonlinear::NonlinearPlant;
use crate::pneumatic::operating::held_force;
use crate::pneumatic::params::Params;

/// The contact's events: the head touching or leaving the surface (δ = 0), the damper
/// clipped (Ke·δ + Ce·δ̇ = 0).
const EV_TOUCH: usize = OUTPUT_EVENTS;
const EV_PULL: usize = OUTPUT_EVENTS + 1;

/// The contact between the grinding head and the workpiece.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Contact stiffness Ke, N/m.
    pub stiffness: f64,
    /// Contact damping Ce, N·s/m.
    pub damping: f64,
    /// The surface position y_w, m from mid-stroke (contact for y > y_w).
    pub surface: f64,
}

impl Contact {
    /// The penetration δ = y − y_w, m.
    pub fn penetration(&self, y: f64) -> f64 {
        y - self.surface
    }

    /// The contact force F_c at position `y` (m) and velocity `v` (m/s), N ≥ 0.
    pub fn force(&self, y: f64, v: f64) -> f64 {
        let d = self.penetration(y);
        if d > 0.0 {
            (self.stiffness * d + self.damping * v).max(0.0)
        } else {
            0.0
        }
    }
}

/// The force loop's output: the contact force F_c, measured by a sensor of gain K_s; the
/// contact force is also the load on the piston.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactForce {
    /// The contact.
    pub contact: Contact,
    /// The force sensor's gain K_s, V/N.
    pub sensor_gain: f64,
}

impl Measured for ContactForce {
    const EVENTS: usize = 2;
    fn gain(&self) -> f64 {
        self.sensor_gain
    }
    fn output(&self, x: &[f64]) -> f64 {
        self.contact.force(x[Y], x[V])
    }
    /// dF_c/dt = Ke·δ̇ + Ce·δ̈ in contact, 0 out of it.
    fn rate(&self, x: &[f64], dv: impl FnOnce() -> f64) -> f64 {
        if self.output(x) > 0.0 {
            self.contact.stiffness * x[V] + self.contact.damping * dv()
        } else {
            0.0
        }
    }
    fn load(&self, x: &[f64]) -> f64 {
        self.output(x)
    }
    fn events(&self, x: &[f64], g: &mut [f64]) {
        let c = &self.contact;
        let d = c.penetration(x[Y]);
        g[EV_TOUCH - OUTPUT_EVENTS] = d;
        // Continuous everywhere; its zero matters only with δ > 0 (the damper would pull).
        g[EV_PULL - OUTPUT_EVENTS] = c.stiffness * d + c.damping * x[V];
    }
}

/// The force loop on the nonlinear plant (module docs); its [`ClosedLoop::start`] is the
/// initial contact force F0.
pub type ForceLoop = ClosedLoop<ContactForce>;

impl ClosedLoop<ContactForce> {
    /// The loop of `cylinder` under `params` driven by `drive` towards the force `setpoint`
    /// (N), starting in contact at rest under the preload [`held_force`] (module docs), with
    /// Ke, Ce and K_s of `params` and a 2 % band.
    pub fn new(params: &Params, cylinder: Cylinder, drive: Drive, setpoint: f64) -> ForceLoop {
        let ke = params.contact_stiffness();
        let f0 = held_force(params, &cylinder);
        ClosedLoop {
            plant: NonlinearPlant::new(params, cylinder),
            drive,
            measured: ContactForce {
                contact: Contact {
                    stiffness: ke,
                    damping: params.contact_damping(),
                    surface: -f0 / ke,
                },
                sensor_gain: params.force_sensor_gain(),
            },
            setpoint,
            band: ctrlkit::sim::DEFAULT_BAND,
            start: f0,
        }
    }

    /// The same loop started `gap` (m) before the surface: y_w = gap (module docs).
    pub fn with_gap(mut self, gap: f64) -> ForceLoop {
        self.measured.contact.surface = gap;
        self
    }

    /// The contact.
    pub fn contact(&self) -> &Contact {
        &self.measured.contact
    }

    /// The contact force at state `x`, N.
    pub fn contact_force(&self, x: &[f64]) -> f64 {
        self.measured.output(x)
    }
}

/// The outcome of a force-loop run.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceResponse {
    /// The facts every loop reports; its `settling_time` is the force's (the last located
    /// crossing of the band |F_c − F_ref| = band·|F_ref − F0|, `None` if the final force is
    /// outside it), its `y` the piston position.
    pub response: Response,
    /// The contact force at each output time, N.
    pub force: Vec<f64>,
    /// The initial contact force F0, N.
    pub initial_force: f64,
    /// The first time the head touched the part (0 when it starts in contact, else the
    /// located δ = 0 crossing), s; `None` if it never did.
    pub first_contact: Option<f64>,
    /// Whether the contact opened (F_c = 0) at some time after the first contact.
    pub contact_opened: bool,
    /// Time with F_c > 0, s.
    pub time_in_contact: f64,
    /// The largest contact force, N.
    pub peak_force: f64,
}

/// Integrates the force loop `sys` from `x0` to `t_final` (s) with `opts` and reduces the
/// solution to a [`ForceResponse`] (forces in N, times in s). A solver failure is an error
/// naming the time and state.
pub fn simulate(
    sys: &mut ForceLoop,
    x0: &[f64; STATES],
    t_final: f64,
    opts: &Options,
) -> Result<(ForceResponse, Solution)> {
    let (response, sol) = super::simulate(sys, x0, t_final, opts)?;
    let force: Vec<f64> = sol.x.iter().map(|x| sys.contact_force(x)).collect();
    // In contact from the start, or from the first located touch (δ = 0 rising).
    let first_contact = if sys.contact().penetration(x0[Y]) > 0.0 {
        Some(0.0)
    } else {
        sol.events
            .iter()
            .find(|e| {
                matches!(
                    e.event.kind,
                    EventKind::State {
                        index: EV_TOUCH,
                        rising: true
                    }
                )
            })
            .map(|e| e.event.t)
    };
    // The contact state changes only at events (δ = 0, the damper's clip), so each output
    // interval is wholly in or out of contact.
    let contact_opened = first_contact
        .is_some_and(|t1| time_where(&sol, |t, x| t > t1 && sys.contact_force(x) == 0.0) > 0.0);
    let time_in_contact = time_where(&sol, |_, x| sys.contact_force(x) > 0.0);
    let peak_force = force.iter().fold(0.0f64, |m, f| m.max(*f));
    let r = ForceResponse {
        response,
        force,
        initial_force: sys.start,
        first_contact,
        contact_opened,
        time_in_contact,
        peak_force,
    };
    Ok((r, sol))
}

/// [`simulate`] without keeping the solution ([`super::simulate_observed`]): every output
/// point and event goes to `observer`; returns the [`Response`] with empty traces and whether
/// the contact opened after the first contact (as [`ForceResponse::contact_opened`]).
pub fn simulate_observed<O: Observer<ForceLoop>>(
    sys: &mut ForceLoop,
    x0: &[f64; STATES],
    t_final: f64,
    opts: &Options,
    observer: &mut O,
) -> Result<(Response, bool)> {
    let mut watch = Opening {
        first_contact: (sys.contact().penetration(x0[Y]) > 0.0).then_some(0.0),
        prev: None,
        opened: false,
        inner: observer,
    };
    let r = super::simulate_observed(sys, x0, t_final, opts, &mut watch)?;
    Ok((r, watch.opened))
}

/// The observer of [`simulate_observed`]: the first contact (a located δ = 0 rising, unless
/// in contact from the start) and an output interval after it with F_c = 0 at its midpoint
/// (as [`simulate`]: the contact state changes only at events).
struct Opening<'o, O> {
    first_contact: Option<f64>,
    prev: Option<(f64, [f64; STATES])>,
    opened: bool,
    inner: &'o mut O,
}

impl<O: Observer<ForceLoop>> Observer<ForceLoop> for Opening<'_, O> {
    fn point(&mut self, sys: &ForceLoop, t: f64, x: &[f64]) {
        if let (Some(t1), Some((t0, x0))) = (self.first_contact, &self.prev)
            && t > *t0
        {
            let mut mid = [0.0; STATES];
            for (m, (a, b)) in mid.iter_mut().zip(x0.iter().zip(x)) {
                *m = 0.5 * (a + b);
            }
            self.opened |= 0.5 * (t + t0) > t1 && sys.contact_force(&mid) == 0.0;
        }
        let mut keep = [0.0; STATES];
        keep.copy_from_slice(x);
        self.prev = Some((t, keep));
        self.inner.point(sys, t, x);
    }

    fn event(&mut self, sys: &ForceLoop, record: EventRecord) {
        let touch = matches!(
            record.event.kind,
            EventKind::State {
                index: EV_TOUCH,
                rising: true
            }
        );
        if touch && self.first_contact.is_none() {
            self.first_contact = Some(record.event.t);
        }
        self.inner.event(sys, record);
    }
}

#[cfg(test)]
mod tests;
