//! The nonlinear plant: Eq. 2–19 without linearising, as a right-hand side ẋ = f(x, u, F_L)
//! for an ODE solver.
//!
//! States x = (y, v, P1, P2): piston position from mid-stroke (m, positive = extending, the
//! rodless chamber growing), velocity (m/s), the chamber pressures (Pa absolute).
//!
//! - Volumes with a dead volume per chamber: V1 = V01 + A1·(L/2 + y), V2 = V02 + A2·(L/2 − y),
//!   V0i = Ai·l0 ([`Params::dead_length`]).
//! - Pressures (Eq. 7–10 with erratum 1, the volume term kept):
//!   dP1/dt = (k·R·T0/V1)·q1 − (n·P1/V1)·dV1/dt and dP2/dt = (k·R·T0/V2)·q2 − (n·P2/V2)·dV2/dt
//!   with dV1/dt = A1·v, dV2/dt = −A2·v, q_i the mass flow *into* chamber i and n the
//!   polytropic index ([`Params::polytropic_index`], n = k by default: adiabatic).
//! - Valve (Eq. 12–16, both regimes, erratum 2's continuous Φ, [`Orifice::mass_flow`]): the
//!   opening is proportional to the voltage, saturated at ±u_max. u > 0 connects supply →
//!   chamber 1 and chamber 2 → exhaust; u < 0 chamber 1 → exhaust and supply → chamber 2. A
//!   flow reverses when its downstream pressure exceeds its upstream one.
//! - Motion (Eq. 19 without the air spring, which the pressures now carry):
//!   M·dv/dt = P1·A1 − P2·A2 − Pa·(A1 − A2) − F_L − f·v − F_f·tanh(v/v_s) + F_stop.
//!
//! Nothing here panics; a state that is not physical (not finite, a pressure ≤ 0, a chamber
//! volume ≤ 0) is refused with an error naming it, so a solver that steps into one reports
//! where instead of carrying a NaN.

use super::Cylinder;
use super::params::Params;
use super::valve::Orifice;
use crate::error::{Error, Param, PlantVar, Result};

/// Velocity scale v_s of the Coulomb friction's tanh regularisation, m/s (1 mm/s).
///
/// F_f·tanh(v/v_s) is smooth, so the right-hand side has a Jacobian everywhere and the solver
/// needs no stick/slip state or event (a Karnopp stick band would need both). The price: the
/// piston never truly sticks; under a net force F below F_f it creeps at v_s·atanh(F/F_f),
/// which at 1 mm/s is below the resolution of any step metric here (the default F_f is 0).
pub const FRICTION_VELOCITY: f64 = 1e-3;

/// End-stop stiffness k_s, N/m: a steel end cap behind a thin cushion. Under the largest
/// pneumatic force of a D = 80 mm cylinder (Ps·A1 ≈ 3.5 kN) the piston goes 35 µm past the
/// stop, 1 % of the default 3 mm dead length.
pub const END_STOP_STIFFNESS: f64 = 1e8;

/// Damping ratio ζ of the end stop on the moving mass: c_s = 2·ζ·√(k_s·M). Critical: the
/// piston comes to rest against the cap without rebounding.
pub const END_STOP_DAMPING_RATIO: f64 = 1.0;

/// A state of the nonlinear plant, or its time derivative (then in units per second).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// Piston position y from mid-stroke, m (positive extends: V1 grows).
    pub y: f64,
    /// Piston velocity v = dy/dt, m/s.
    pub v: f64,
    /// Rodless-chamber pressure P1, Pa absolute.
    pub p1: f64,
    /// Rod-chamber pressure P2, Pa absolute.
    pub p2: f64,
}

impl State {
    /// As an array (y, v, P1, P2), the order an ODE solver sees.
    pub fn to_array(self) -> [f64; 4] {
        [self.y, self.v, self.p1, self.p2]
    }

    /// From an array (y, v, P1, P2).
    pub fn from_array(x: [f64; 4]) -> State {
        State {
            y: x[0],
            v: x[1],
            p1: x[2],
            p2: x[3],
        }
    }
}

/// The valve's mass flows at one state, kg/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flows {
    /// Net mass flow into the rodless chamber, q1.
    pub into_1: f64,
    /// Net mass flow into the rod chamber, q2.
    pub into_2: f64,
    /// Mass flow drawn from the supply through the supply edge (negative if a chamber above
    /// Ps blows back into it): the air use.
    pub from_supply: f64,
    /// Mass flow released to atmosphere through the exhaust edge.
    pub to_exhaust: f64,
    /// The voltage after saturation at ±u_max, V.
    pub voltage: f64,
}

/// The forces on the piston at one state, N (positive extends).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Forces {
    /// P1·A1 − P2·A2.
    pub pneumatic: f64,
    /// −Pa·(A1 − A2): the atmosphere on the rod's cross-section.
    pub atmosphere: f64,
    /// −f·v.
    pub viscous: f64,
    /// −F_f·tanh(v/v_s).
    pub friction: f64,
    /// The end stops' force (zero inside the stroke).
    pub end_stop: f64,
    /// −F_L.
    pub load: f64,
}

impl Forces {
    /// The sum, M·dv/dt.
    pub fn net(&self) -> f64 {
        self.pneumatic + self.atmosphere + self.viscous + self.friction + self.end_stop + self.load
    }
}

/// The nonlinear plant of one cylinder under one parameter set (module docs for the
/// equations).
#[derive(Debug, Clone, PartialEq)]
pub struct NonlinearPlant {
    /// The cylinder.
    pub cylinder: Cylinder,
    /// The valve's metering edge (Eq. 14–16).
    pub orifice: Orifice,
    /// Isentropic index k (flow term).
    pub k: f64,
    /// Polytropic index n (volume term).
    pub n: f64,
    /// R·T0, J/kg.
    pub rt0: f64,
    /// Supply pressure Ps, Pa.
    pub ps: f64,
    /// Atmospheric pressure Pa, Pa.
    pub pa: f64,
    /// Moving mass M, kg.
    pub mass: f64,
    /// Viscous damping f, N·s/m.
    pub damping: f64,
    /// Coulomb friction F_f, N.
    pub friction: f64,
    /// Velocity scale of the friction's tanh, m/s ([`FRICTION_VELOCITY`]).
    pub friction_velocity: f64,
    /// Valve voltage limit u_max, V.
    pub voltage_limit: f64,
    /// Dead volume of the rodless chamber V01 = A1·l0, m³.
    pub v01: f64,
    /// Dead volume of the rod chamber V02 = A2·l0, m³.
    pub v02: f64,
    /// End-stop stiffness, N/m ([`END_STOP_STIFFNESS`]).
    pub stop_stiffness: f64,
    /// End-stop damping, N·s/m (2·ζ·√(k_s·M), [`END_STOP_DAMPING_RATIO`]).
    pub stop_damping: f64,
}

fn refuse(name: PlantVar, value: f64, why: &str) -> Error {
    Error::invalid(Param::PlantState(name), crate::error::number(value), why)
}

impl NonlinearPlant {
    /// The plant of `cylinder` under `params`, with the default regularisation and end stops.
    pub fn new(params: &Params, cylinder: Cylinder) -> NonlinearPlant {
        let p = params;
        let l0 = p.dead_length();
        NonlinearPlant {
            cylinder,
            orifice: Orifice::of(p),
            k: p.k(),
            n: p.polytropic_index(),
            rt0: p.gas_constant() * p.t0(),
            ps: p.ps(),
            pa: p.pa(),
            mass: p.mass(),
            damping: p.damping(),
            friction: p.friction(),
            friction_velocity: FRICTION_VELOCITY,
            voltage_limit: p.voltage_limit(),
            v01: cylinder.a1() * l0,
            v02: cylinder.a2() * l0,
            stop_stiffness: END_STOP_STIFFNESS,
            stop_damping: 2.0 * END_STOP_DAMPING_RATIO * (END_STOP_STIFFNESS * p.mass()).sqrt(),
        }
    }

    /// The chamber volumes at position `y`: V1 = V01 + A1·(L/2 + y), V2 = V02 + A2·(L/2 − y).
    pub fn volumes(&self, y: f64) -> (f64, f64) {
        let c = &self.cylinder;
        let h = c.stroke() / 2.0;
        (self.v01 + c.a1() * (h + y), self.v02 + c.a2() * (h - y))
    }

    /// The balance state of the paper: mid-stroke, at rest, P1 = P10, P2 = P20.
    pub fn balance_state(params: &Params) -> State {
        State {
            y: 0.0,
            v: 0.0,
            p1: params.p10(),
            p2: params.p20(),
        }
    }

    /// The valve's flows at chamber pressures `p1`, `p2` and voltage `u` (saturated at
    /// ±u_max). Both pressures must be positive and finite (checked by [`Self::rhs`]).
    fn flows_unchecked(&self, u: f64, p1: f64, p2: f64) -> Flows {
        let u = u.clamp(-self.voltage_limit, self.voltage_limit);
        let o = &self.orifice;
        // The opening of each metering edge is |u|; `mass_flow` runs from its first pressure
        // to its second and turns negative when the second is the higher.
        let a = u.abs();
        if u >= 0.0 {
            let supply = o.mass_flow(a, self.ps, p1);
            let exhaust = o.mass_flow(a, p2, self.pa);
            Flows {
                into_1: supply,
                into_2: -exhaust,
                from_supply: supply,
                to_exhaust: exhaust,
                voltage: u,
            }
        } else {
            let supply = o.mass_flow(a, self.ps, p2);
            let exhaust = o.mass_flow(a, p1, self.pa);
            Flows {
                into_1: -exhaust,
                into_2: supply,
                from_supply: supply,
                to_exhaust: exhaust,
                voltage: u,
            }
        }
    }

    /// The valve's mass flows at state `x` and voltage `u` (for the air-use accounting: the
    /// supply flow integrates to the air drawn). Refuses what [`Self::rhs`] refuses.
    pub fn mass_flow(&self, x: &State, u: f64) -> Result<Flows> {
        self.check(x, u, 0.0)?;
        Ok(self.flows_unchecked(u, x.p1, x.p2))
    }

    /// The end stops' force at position `y` and velocity `v`: a stiff spring–damper past
    /// ±L/2 that pushes the piston back and never pulls (clipped at zero, so contact can open).
    pub fn end_stop_force(&self, y: f64, v: f64) -> f64 {
        let h = self.cylinder.stroke() / 2.0;
        let (k, c) = (self.stop_stiffness, self.stop_damping);
        if y > h {
            -(k * (y - h) + c * v).max(0.0)
        } else if y < -h {
            (k * (-h - y) - c * v).max(0.0)
        } else {
            0.0
        }
    }

    /// The forces on the piston at state `x` under the external load `load` (N, positive
    /// opposing extension, as F_L in Eq. 19).
    pub fn forces(&self, x: &State, load: f64) -> Forces {
        let c = &self.cylinder;
        let friction = if self.friction == 0.0 {
            0.0
        } else {
            -self.friction * (x.v / self.friction_velocity).tanh()
        };
        Forces {
            pneumatic: x.p1 * c.a1() - x.p2 * c.a2(),
            atmosphere: -self.pa * (c.a1() - c.a2()),
            viscous: -self.damping * x.v,
            friction,
            end_stop: self.end_stop_force(x.y, x.v),
            load: -load,
        }
    }

    /// The right-hand side ẋ = f(x, u, F_L): `u` the valve voltage (V, saturated at ±u_max),
    /// `load` the external force F_L (N, positive opposing extension).
    ///
    /// Refuses (an error naming the quantity) a non-finite state, voltage or load, a pressure
    /// ≤ 0 and a chamber volume ≤ 0 (the piston pressed past a stop by more than the dead
    /// length); every accepted input gives a finite derivative.
    pub fn rhs(&self, x: &State, u: f64, load: f64) -> Result<State> {
        self.rhs_and_flows(x, u, load).map(|(d, _)| d)
    }

    /// [`Self::rhs`] and the valve's flows of [`Self::mass_flow`] at the same state, from one
    /// evaluation of the valve (what a solver's right-hand side with mass and air-use states
    /// needs on every call). Refuses what [`Self::rhs`] refuses.
    pub fn rhs_and_flows(&self, x: &State, u: f64, load: f64) -> Result<(State, Flows)> {
        let (v1, v2) = self.check(x, u, load)?;
        let c = &self.cylinder;
        let q = self.flows_unchecked(u, x.p1, x.p2);
        let (dv1, dv2) = (c.a1() * x.v, -c.a2() * x.v);
        let krt = self.k * self.rt0;
        let d = State {
            y: x.v,
            v: self.forces(x, load).net() / self.mass,
            p1: (krt * q.into_1 - self.n * x.p1 * dv1) / v1,
            p2: (krt * q.into_2 - self.n * x.p2 * dv2) / v2,
        };
        if d.to_array().iter().all(|z| z.is_finite()) {
            Ok((d, q))
        } else {
            // Only reachable with extreme but finite inputs whose products overflow.
            Err(Error::invalid(
                Param::PlantState(PlantVar::State),
                format!("{x:?}"),
                "the derivative overflows: the state is far outside any physical range",
            ))
        }
    }

    /// Checks the inputs of [`Self::rhs`] and returns the chamber volumes.
    fn check(&self, x: &State, u: f64, load: f64) -> Result<(f64, f64)> {
        for (name, z) in [
            (PlantVar::Position, x.y),
            (PlantVar::Velocity, x.v),
            (PlantVar::P1, x.p1),
            (PlantVar::P2, x.p2),
            (PlantVar::Voltage, u),
            (PlantVar::Load, load),
        ] {
            if !z.is_finite() {
                return Err(refuse(name, z, "must be finite"));
            }
        }
        if x.p1 <= 0.0 {
            return Err(refuse(
                PlantVar::P1,
                x.p1,
                "an absolute pressure must be > 0 Pa",
            ));
        }
        if x.p2 <= 0.0 {
            return Err(refuse(
                PlantVar::P2,
                x.p2,
                "an absolute pressure must be > 0 Pa",
            ));
        }
        let (v1, v2) = self.volumes(x.y);
        if v1 <= 0.0 {
            return Err(refuse(
                PlantVar::Position,
                x.y,
                "the rodless chamber's volume V1 = V01 + A1·(L/2 + y) must be > 0 (piston pressed past the stop by more than the dead length)",
            ));
        }
        if v2 <= 0.0 {
            return Err(refuse(
                PlantVar::Position,
                x.y,
                "the rod chamber's volume V2 = V02 + A2·(L/2 − y) must be > 0 (piston pressed past the stop by more than the dead length)",
            ));
        }
        Ok((v1, v2))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pneumatic::operating::held_force;
    use crate::pneumatic::params::{Origin, ParamSet};
    use crate::pneumatic::valve::critical_ratio;

    fn plant(bore: f64, rod: f64, stroke: f64) -> (Params, NonlinearPlant) {
        let p = Params::defaults().unwrap();
        let c = Cylinder::from_mm(bore, rod, stroke).unwrap();
        let pl = NonlinearPlant::new(&p, c);
        (p, pl)
    }

    #[test]
    fn at_rest_at_the_balance_point_with_u_zero() {
        for (b, r) in [(80.0, 25.0), (50.0, 20.0), (32.0, 12.0), (25.0, 10.0)] {
            let (p, pl) = plant(b, r, 50.0);
            let x = NonlinearPlant::balance_state(&p);
            let load = held_force(&p, &pl.cylinder);
            let d = pl.rhs(&x, 0.0, load).unwrap();
            assert_eq!((d.y, d.p1, d.p2), (0.0, 0.0, 0.0));
            // The force sum cancels to rounding of the ~kN terms.
            assert!(d.v.abs() < 1e-12 * load / pl.mass, "{d:?}");
            // Without the load it accelerates outwards with F/M.
            let d0 = pl.rhs(&x, 0.0, 0.0).unwrap();
            assert!((d0.v - load / pl.mass).abs() < 1e-9 * load / pl.mass);
        }
    }

    #[test]
    fn flows_follow_the_voltage_direction_and_reverse() {
        let (p, pl) = plant(80.0, 25.0, 100.0);
        let (p10, p20) = (p.p10(), p.p20());
        let f = pl.flows_unchecked(1.0, p10, p20);
        assert!(f.into_1 > 0.0 && f.into_2 < 0.0 && f.from_supply > 0.0 && f.to_exhaust > 0.0);
        let f = pl.flows_unchecked(-1.0, p10, p20);
        assert!(f.into_1 < 0.0 && f.into_2 > 0.0 && f.from_supply > 0.0 && f.to_exhaust > 0.0);
        // Chamber 1 above the supply: u > 0 blows back into the supply (negative air use).
        let f = pl.flows_unchecked(1.0, 0.8e6, p20);
        assert!(f.into_1 < 0.0 && f.from_supply < 0.0);
        // Chamber 2 below atmosphere: u > 0 draws air in through the exhaust.
        let f = pl.flows_unchecked(1.0, p10, 0.09e6);
        assert!(f.into_2 > 0.0 && f.to_exhaust < 0.0);
        // Equal pressures: no flow.
        assert_eq!(pl.flows_unchecked(2.0, p.ps(), p20).into_1, 0.0);
        // The voltage saturates at ±u_max = 5 V.
        assert_eq!(
            pl.flows_unchecked(50.0, p10, p20),
            pl.flows_unchecked(5.0, p10, p20)
        );
        assert_eq!(pl.flows_unchecked(-50.0, p10, p20).voltage, -5.0);
        // At u = 0 nothing flows, whatever the pressures.
        let f = pl.flows_unchecked(0.0, 0.3e6, 0.6e6);
        assert_eq!((f.into_1, f.into_2), (0.0, 0.0));
    }

    #[test]
    fn flow_is_continuous_across_the_critical_ratio() {
        // Chamber 1 venting (u < 0) at P1 = Pa/b: the exhaust edge is at the critical ratio.
        let (p, pl) = plant(80.0, 25.0, 100.0);
        let b = critical_ratio(p.k());
        let p1 = p.pa() / b;
        let q = |p1: f64| pl.flows_unchecked(-3.0, p1, p.p20()).into_1;
        let (lo, hi) = (q(p1 * (1.0 - 1e-10)), q(p1 * (1.0 + 1e-10)));
        // The two sides differ by the change of P1 (q ∝ P1 when choked), nothing more.
        assert!((lo - hi).abs() <= 2e-10 * lo.abs(), "{lo} vs {hi}");
        // Subsonic side by the subsonic formula, choked side by the choked one, at b ± 1e-10.
        let c = pl.orifice.coefficient * 3.0;
        let k = p.k();
        let sub = |r: f64| (k / (k - 1.0) * (r.powf(2.0 / k) - r.powf((k + 1.0) / k))).sqrt();
        let choked = (k / (k + 1.0) * (2.0 / (k + 1.0)).powf(2.0 / (k - 1.0))).sqrt();
        assert!((sub(b) - choked).abs() < 1e-12);
        let p1_sub = p1 * (1.0 - 1e-10); // ratio Pa/P1 above b: subsonic
        assert!((q(p1_sub) + c * p1_sub * sub(p.pa() / p1_sub)).abs() < 1e-12 * lo.abs());
        let p1_ch = p1 * (1.0 + 1e-10);
        assert!((q(p1_ch) + c * p1_ch * choked).abs() < 1e-12 * lo.abs());
    }

    #[test]
    fn volumes_positive_over_the_whole_stroke() {
        let (p, _) = plant(80.0, 25.0, 100.0);
        for c in crate::pneumatic::table2(&ParamSet::defaults()).unwrap() {
            let pl = NonlinearPlant::new(&p, c);
            let h = c.stroke() / 2.0;
            for i in 0..=100 {
                let y = -h + 2.0 * h * f64::from(i) / 100.0;
                let (v1, v2) = pl.volumes(y);
                // At the ends a chamber keeps exactly its dead volume Ai·l0 (l0 = 3 mm).
                assert!(v1 >= c.a1() * 3e-3 * (1.0 - 1e-12), "{c:?} y {y}");
                assert!(v2 >= c.a2() * 3e-3 * (1.0 - 1e-12), "{c:?} y {y}");
            }
            let (v1, v2) = pl.volumes(-h);
            assert!((v1 / (c.a1() * 3e-3) - 1.0).abs() < 1e-9);
            assert!((v2 / (c.a2() * (3e-3 + c.stroke())) - 1.0).abs() < 1e-9);
        }
    }

    #[test]
    fn non_physical_states_are_refused_never_nan() {
        let (p, pl) = plant(32.0, 12.0, 25.0);
        let x = NonlinearPlant::balance_state(&p);
        for bad in [
            State { p1: 0.0, ..x },
            State { p2: -1.0, ..x },
            State { y: f64::NAN, ..x },
            State {
                v: f64::INFINITY,
                ..x
            },
            // 12.5 mm half-stroke + 3 mm dead length: V1 = 0 at y = −15.5 mm.
            State { y: -0.0156, ..x },
            State { y: 0.016, ..x },
        ] {
            assert!(pl.rhs(&bad, 1.0, 0.0).is_err(), "{bad:?}");
            assert!(pl.mass_flow(&bad, 1.0).is_err(), "{bad:?}");
        }
        assert!(pl.rhs(&x, f64::NAN, 0.0).is_err());
        assert!(pl.rhs(&x, 0.0, f64::NEG_INFINITY).is_err());
        // Finite, extreme but accepted states give finite derivatives.
        for y in [-0.0154, 0.0, 0.0154] {
            for v in [-100.0, 0.0, 100.0] {
                for p1 in [1.0, 1e5, 1e8] {
                    for u in [-10.0, -1e-9, 0.0, 1e-9, 10.0] {
                        let s = State { y, v, p1, p2: 2e5 };
                        let d = pl.rhs(&s, u, 100.0).unwrap();
                        assert!(d.to_array().iter().all(|z| z.is_finite()), "{s:?} {d:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn end_stops_push_back_never_pull() {
        let (_, pl) = plant(80.0, 25.0, 100.0);
        assert_eq!(pl.end_stop_force(0.05, 1.0), 0.0);
        assert_eq!(pl.end_stop_force(-0.05, -1.0), 0.0);
        assert!(pl.end_stop_force(0.0501, 0.0) < 0.0);
        assert!(pl.end_stop_force(-0.0501, 0.0) > 0.0);
        // Leaving the stop fast: the damper would pull, the clip keeps the force at zero.
        assert_eq!(pl.end_stop_force(0.0501, -10.0), 0.0);
        assert_eq!(pl.end_stop_force(-0.0501, 10.0), 0.0);
        // c_s = 2·√(1e8·5) = 44 721.36 N·s/m.
        assert!((pl.stop_damping - 44_721.359_549_995_8).abs() < 1e-6);
    }

    /// Classical fixed-step RK4 on the RHS (no solver crate: the stop's time constant
    /// M/c_s = 0.11 ms and the chamber's ≈ 0.3 ms are resolved by a 5 µs step).
    fn rk4(pl: &NonlinearPlant, x0: State, u: f64, load: f64, t_end: f64, h: f64) -> Vec<State> {
        let add = |x: &State, d: &State, s: f64| State {
            y: x.y + s * d.y,
            v: x.v + s * d.v,
            p1: x.p1 + s * d.p1,
            p2: x.p2 + s * d.p2,
        };
        let mut x = x0;
        let mut out = vec![x];
        let steps = (t_end / h).round() as usize;
        for _ in 0..steps {
            let k1 = pl.rhs(&x, u, load).unwrap();
            let k2 = pl.rhs(&add(&x, &k1, h / 2.0), u, load).unwrap();
            let k3 = pl.rhs(&add(&x, &k2, h / 2.0), u, load).unwrap();
            let k4 = pl.rhs(&add(&x, &k3, h), u, load).unwrap();
            x = State {
                y: x.y + h / 6.0 * (k1.y + 2.0 * k2.y + 2.0 * k3.y + k4.y),
                v: x.v + h / 6.0 * (k1.v + 2.0 * k2.v + 2.0 * k3.v + k4.v),
                p1: x.p1 + h / 6.0 * (k1.p1 + 2.0 * k2.p1 + 2.0 * k3.p1 + k4.p1),
                p2: x.p2 + h / 6.0 * (k1.p2 + 2.0 * k2.p2 + 2.0 * k3.p2 + k4.p2),
            };
            out.push(x);
        }
        out
    }

    #[test]
    fn end_stop_keeps_the_piston_inside_the_stroke() {
        // Full valve both ways from balance, no load: the piston slams into each stop.
        let (p, pl) = plant(80.0, 25.0, 100.0);
        let h = pl.cylinder.stroke() / 2.0;
        for u in [5.0, -5.0] {
            let xs = rk4(&pl, NonlinearPlant::balance_state(&p), u, 0.0, 0.6, 5e-6);
            let reach = xs.iter().map(|x| x.y.abs()).fold(0.0, f64::max);
            let v_max = xs.iter().map(|x| x.v.abs()).fold(0.0, f64::max);
            let last = xs[xs.len() - 1];
            // A critically damped stop (ω = √(k_s/M)) met at speed v0 under a force F goes in
            // at most v0/(ω·e) + F/k_s: x(t) = v0·t·e^(−ωt) + F/k_s·(1 − (1 + ωt)·e^(−ωt)).
            // F ≤ Ps·A1 = 3.5 kN gives 35 µm; the impact at several m/s about 0.6 mm, a fifth
            // of the 3 mm dead length, so the chamber never vanishes.
            let omega = (pl.stop_stiffness / pl.mass).sqrt();
            let bound = v_max / (omega * std::f64::consts::E)
                + p.ps() * pl.cylinder.a1() / pl.stop_stiffness;
            assert!(reach > h, "u {u}: never reached the stop ({reach})");
            assert!(
                reach - h <= bound,
                "u {u}: {reach} past ±L/2 = {h}, bound {bound}"
            );
            assert!(reach - h < 1e-3, "u {u}: {reach}");
            // It comes to rest against the stop, pressed in by the static force / k_s < 35 µm.
            assert!(
                last.v.abs() < 1e-3 && (last.y.abs() - h).abs() < 3.5e-5,
                "{last:?}"
            );
            for x in &xs {
                assert!(x.p1 > 0.0 && x.p2 > 0.0, "{x:?}");
            }
        }
    }

    #[test]
    fn closed_valve_is_adiabatic_and_polytropic_index_is_used() {
        // With u = 0 the chambers are closed: P·V^n is constant along any motion. Push the
        // piston by a load step and integrate; check P1·V1^n at the end (RK4 error ≪ 1e-9).
        for n in [None, Some(1.0), Some(1.2)] {
            let mut set = ParamSet::defaults();
            set.set("polytropic_index", n, Origin::Default).unwrap();
            let p = set.resolve().unwrap();
            let c = Cylinder::from_mm(50.0, 20.0, 80.0).unwrap();
            let pl = NonlinearPlant::new(&p, c);
            assert_eq!(pl.n, n.unwrap_or(1.4));
            let x0 = NonlinearPlant::balance_state(&p);
            let load = held_force(&p, &c) + 300.0;
            let xs = rk4(&pl, x0, 0.0, load, 0.05, 1e-5);
            let (v10, v20) = pl.volumes(0.0);
            let last = xs[xs.len() - 1];
            assert!(last.y < -1e-4, "the load moved the piston in: {last:?}");
            let (v1, v2) = pl.volumes(last.y);
            let inv1 = last.p1 * v1.powf(pl.n) / (x0.p1 * v10.powf(pl.n));
            let inv2 = last.p2 * v2.powf(pl.n) / (x0.p2 * v20.powf(pl.n));
            assert!(
                (inv1 - 1.0).abs() < 1e-9 && (inv2 - 1.0).abs() < 1e-9,
                "{inv1} {inv2}"
            );
        }
    }

    #[test]
    fn coulomb_friction_is_smooth_and_bounded() {
        let mut set = ParamSet::defaults();
        set.set("friction_n", Some(40.0), Origin::Default).unwrap();
        let p = set.resolve().unwrap();
        let pl = NonlinearPlant::new(&p, Cylinder::from_mm(80.0, 25.0, 100.0).unwrap());
        let x = NonlinearPlant::balance_state(&p);
        let fr = |v: f64| pl.forces(&State { v, ..x }, 0.0).friction;
        assert_eq!(fr(0.0), 0.0);
        // Full Coulomb force well above v_s = 1 mm/s, opposing the motion.
        assert!((fr(0.01) + 40.0).abs() < 40.0 * 1e-8);
        assert!((fr(-0.01) - 40.0).abs() < 40.0 * 1e-8);
        // tanh(1) = 0.761594 of it at v = v_s.
        assert!((fr(1e-3) + 40.0 * 1f64.tanh()).abs() < 1e-12);
    }
}
