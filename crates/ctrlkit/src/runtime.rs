//! A PID as it runs on hardware: the output limited to the actuator's range, integrator
//! anti-windup, the derivative on the measurement (no derivative kick at a setpoint step),
//! and the sampled controller with a zero-order hold beside the continuous one.
//!
//! The continuous law has two states, integrated with the plant by the caller's solver:
//! the integral term `I` (in output units) and the derivative filter's state `z`:
//!
//! ```text
//! w  = r − y (derivative on the error) or −y (on the measurement)
//! dz/dt = (w − z)/Tf,   D = Kd·(w − z)/Tf        (= Kd·s/(Tf·s + 1) acting on w)
//! v  = Kp·(r − y) + I + D,   u = clamp(v, u_min, u_max)
//! dI/dt = Ki·(r − y)                      anti-windup: none
//!       = 0 while u is held at a limit and Ki·(r − y) pushes further into it    (clamping)
//!       = Ki·(r − y) + (u − v)/Tt          (back-calculation, tracking time Tt)
//! ```
//!
//! Unsaturated, the law is exactly [`Pid::tf`] from e to u (derivative on the error) — the
//! tests check it against the closed-form step response. The sampled law at period h holds
//! u between samples; its integral is advanced by forward Euler (as a controller's code
//! does) and its derivative filter by the filter's exact zero-order-hold discretisation,
//! z ← z + (1 − e^(−h/Tf))·(w − z).

use crate::control::Pid;
use crate::error::{Error, Param, Result};

/// How the integrator is kept from winding up while the output is limited.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AntiWindup {
    /// None: the integral grows while the output is limited (the textbook linear PID).
    None,
    /// Conditional integration: the integral is frozen while the output is at a limit and
    /// the error would drive it further into that limit.
    Clamping,
    /// Back-calculation: the difference between the limited and the unlimited output is fed
    /// back into the integrator with tracking time constant `tt` (s, > 0).
    BackCalculation {
        /// Tracking time constant Tt, s.
        tt: f64,
    },
}

/// What the derivative term differentiates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DerivativeOn {
    /// The error r − y: a setpoint step kicks the output by Kd/Tf times the step.
    Error,
    /// The measurement −y: setpoint steps do not reach the derivative (no kick).
    Measurement,
}

/// The continuous law: a PID with output limits, anti-windup and a derivative choice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Law {
    pid: Pid,
    u_min: f64,
    u_max: f64,
    anti_windup: AntiWindup,
    derivative: DerivativeOn,
}

/// The output of the law at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Output {
    /// The unlimited output v.
    pub unlimited: f64,
    /// The output u = clamp(v, u_min, u_max) sent to the actuator.
    pub u: f64,
}

impl Output {
    /// `true` while the output is held at a limit.
    pub fn saturated(&self) -> bool {
        self.u != self.unlimited
    }
}

/// The law's state: the integral term I and the derivative filter's state z.
pub type State = [f64; 2];

impl Law {
    /// A law with gains `pid` (validated as [`Pid::validate`]) and output range
    /// [`u_min`, `u_max`] (finite or infinite, `u_min < u_max`).
    pub fn new(
        pid: Pid,
        u_min: f64,
        u_max: f64,
        anti_windup: AntiWindup,
        derivative: DerivativeOn,
    ) -> Result<Law> {
        pid.validate()?;
        if u_min.is_nan() || u_max.is_nan() || u_min >= u_max {
            return Err(Error::invalid(
                Param::OutputRange,
                u_min,
                format!("the output range must have u_min < u_max = {u_max}"),
            ));
        }
        if let AntiWindup::BackCalculation { tt } = anti_windup
            && !(tt.is_finite() && tt > 0.0)
        {
            return Err(Error::invalid(
                Param::TrackingTime,
                tt,
                "must be a finite time > 0",
            ));
        }
        Ok(Law {
            pid,
            u_min,
            u_max,
            anti_windup,
            derivative,
        })
    }

    /// The gains.
    pub fn pid(&self) -> &Pid {
        &self.pid
    }

    /// The output range (u_min, u_max).
    pub fn limits(&self) -> (f64, f64) {
        (self.u_min, self.u_max)
    }

    /// The back-calculation tracking time the literature recommends when none is given:
    /// Tt = √(Ti·Td) for a PID (Ti = Kp/Ki, Td = Kd/Kp), Tt = Ti without a derivative
    /// (Åström & Hägglund, *Advanced PID Control*, 2006, §3.5); `None` without an integral
    /// or without a proportional gain (then Ti is not defined).
    pub fn default_tracking_time(pid: &Pid) -> Option<f64> {
        if pid.ki == 0.0 || pid.kp == 0.0 {
            return None;
        }
        let ti = (pid.kp / pid.ki).abs();
        let tt = if pid.kd != 0.0 {
            (ti * (pid.kd / pid.kp).abs()).sqrt()
        } else {
            ti
        };
        (tt.is_finite() && tt > 0.0).then_some(tt)
    }

    /// The signal the derivative acts on.
    fn derivative_input(&self, r: f64, y: f64) -> f64 {
        match self.derivative {
            DerivativeOn::Error => r - y,
            DerivativeOn::Measurement => -y,
        }
    }

    /// The state of a law at rest at setpoint `r` and measurement `y` with integral term
    /// `integral`: the derivative filter settled (no output from it at t = 0).
    pub fn initial_state(&self, integral: f64, r: f64, y: f64) -> State {
        [integral, self.derivative_input(r, y)]
    }

    /// The derivative term Kd·(w − z)/Tf (zero without a derivative gain).
    fn derivative_term(&self, x: &State, r: f64, y: f64) -> f64 {
        if self.pid.kd == 0.0 {
            0.0
        } else {
            self.pid.kd * (self.derivative_input(r, y) - x[1]) / self.pid.tf
        }
    }

    /// The output at state `x`, setpoint `r`, measurement `y`.
    pub fn output(&self, x: &State, r: f64, y: f64) -> Output {
        let unlimited = self.pid.kp * (r - y) + x[0] + self.derivative_term(x, r, y);
        Output {
            unlimited,
            u: unlimited.clamp(self.u_min, self.u_max),
        }
    }

    /// dI/dt with the anti-windup rule, given the output `out` at this instant.
    fn integral_rate(&self, e: f64, out: &Output) -> f64 {
        let rate = self.pid.ki * e;
        match self.anti_windup {
            AntiWindup::None => rate,
            AntiWindup::Clamping => {
                let pushing_up = out.unlimited >= self.u_max && rate > 0.0;
                let pushing_down = out.unlimited <= self.u_min && rate < 0.0;
                if pushing_up || pushing_down {
                    0.0
                } else {
                    rate
                }
            }
            AntiWindup::BackCalculation { tt } => rate + (out.u - out.unlimited) / tt,
        }
    }

    /// The state's time derivative [dI/dt, dz/dt] at state `x`, setpoint `r`, measurement
    /// `y`. With clamping it is discontinuous where the output reaches a limit: a solver
    /// locates those instants with [`Law::limit_distance`].
    pub fn rhs(&self, x: &State, r: f64, y: f64) -> State {
        let out = self.output(x, r, y);
        let dz = if self.pid.kd == 0.0 {
            0.0
        } else {
            (self.derivative_input(r, y) - x[1]) / self.pid.tf
        };
        [self.integral_rate(r - y, &out), dz]
    }

    /// Signed distances of the unlimited output from the two limits, (u_max − v, v − u_min):
    /// both positive inside the range, one crosses zero where the output saturates or leaves
    /// a limit (event functions for a solver; infinite for an unlimited side).
    pub fn limit_distance(&self, x: &State, r: f64, y: f64) -> (f64, f64) {
        let v = self.output(x, r, y).unlimited;
        (self.u_max - v, v - self.u_min)
    }
}

/// The law sampled at period `h` with a zero-order hold: [`Sampled::update`] is called at
/// each sample instant with the sampled setpoint and measurement, returns the output held
/// until the next instant, and advances the state over one period.
#[derive(Debug, Clone, PartialEq)]
pub struct Sampled {
    law: Law,
    h: f64,
    /// e^(−h/Tf), the derivative filter's pole over one period (0 without a derivative).
    a: f64,
    x: State,
}

impl Sampled {
    /// The law `law` sampled at period `h` (s, finite, > 0), from state `x0`.
    pub fn new(law: Law, h: f64, x0: State) -> Result<Sampled> {
        if !(h.is_finite() && h > 0.0) {
            return Err(Error::invalid(
                Param::SamplePeriod,
                h,
                "must be a finite time > 0",
            ));
        }
        if !x0.iter().all(|v| v.is_finite()) {
            return Err(Error::invalid(
                Param::InitialState,
                format!("{x0:?}"),
                "must be finite",
            ));
        }
        let a = if law.pid.kd == 0.0 {
            0.0
        } else {
            (-h / law.pid.tf).exp()
        };
        Ok(Sampled { law, h, a, x: x0 })
    }

    /// The sample period h, s.
    pub fn period(&self) -> f64 {
        self.h
    }

    /// The state before the next update.
    pub fn state(&self) -> State {
        self.x
    }

    /// The output for the samples `r`, `y`, held for one period; then the state advances.
    pub fn update(&mut self, r: f64, y: f64) -> Output {
        let out = self.law.output(&self.x, r, y);
        let e = r - y;
        self.x[0] += self.h * self.law.integral_rate(e, &out);
        if self.law.pid.kd != 0.0 {
            let w = self.law.derivative_input(r, y);
            self.x[1] += (1.0 - self.a) * (w - self.x[1]);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pid(kp: f64, ki: f64, kd: f64, tf: f64) -> Pid {
        Pid { kp, ki, kd, tf }
    }

    /// Classic RK4 over the law's own state with r, y given as functions of time: an
    /// integrator independent of the solver the plant will use.
    fn rk4(
        law: &Law,
        x0: State,
        r: impl Fn(f64) -> f64,
        y: impl Fn(f64) -> f64,
        t_end: f64,
        n: usize,
    ) -> Vec<(f64, State, Output)> {
        let h = t_end / n as f64;
        let f = |t: f64, x: &State| law.rhs(x, r(t), y(t));
        let add = |x: &State, k: &State, s: f64| [x[0] + s * k[0], x[1] + s * k[1]];
        let mut x = x0;
        let mut out = vec![(0.0, x, law.output(&x, r(0.0), y(0.0)))];
        for i in 0..n {
            let t = i as f64 * h;
            let k1 = f(t, &x);
            let k2 = f(t + h / 2.0, &add(&x, &k1, h / 2.0));
            let k3 = f(t + h / 2.0, &add(&x, &k2, h / 2.0));
            let k4 = f(t + h, &add(&x, &k3, h));
            for j in 0..2 {
                x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
            let t1 = t + h;
            out.push((t1, x, law.output(&x, r(t1), y(t1))));
        }
        out
    }

    /// Unlimited, on the error, from rest before a unit error step at t = 0: the output is
    /// the step response of C(s) = Kp + Ki/s + Kd·s/(Tf·s + 1), in closed form
    /// u(t) = Kp + Ki·t + (Kd/Tf)·e^(−t/Tf) — and the same as Pid::tf's DC and high-frequency
    /// gains.
    #[test]
    fn unlimited_law_is_the_pid_transfer_function() {
        let c = pid(2.0, 0.5, 0.3, 0.05);
        let law = Law::new(
            c,
            f64::NEG_INFINITY,
            f64::INFINITY,
            AntiWindup::Clamping,
            DerivativeOn::Error,
        )
        .unwrap();
        // At rest before the step: z = w(0⁻) = 0.
        let traj = rk4(&law, [0.0, 0.0], |_| 1.0, |_| 0.0, 1.0, 20_000);
        for (t, _, out) in traj.iter().step_by(1000) {
            let exact = 2.0 + 0.5 * t + 0.3 / 0.05 * (-t / 0.05).exp();
            assert!(
                (out.u - exact).abs() < 1e-9,
                "t = {t}: {} vs {exact}",
                out.u
            );
        }
        // The high-frequency gain of C(s) is Kp + Kd/Tf: the output just after the step.
        let g = c.tf().unwrap();
        let hf = g.num().leading() / g.den().leading();
        assert!((traj[0].2.u - hf).abs() < 1e-12);
    }

    /// On the measurement, a setpoint step reaches only the proportional part: no kick.
    #[test]
    fn derivative_on_the_measurement_has_no_setpoint_kick() {
        let c = pid(2.0, 0.0, 0.3, 0.05);
        let lim = (f64::NEG_INFINITY, f64::INFINITY);
        for (d, kick) in [
            (DerivativeOn::Error, 2.0 + 0.3 / 0.05),
            (DerivativeOn::Measurement, 2.0),
        ] {
            let law = Law::new(c, lim.0, lim.1, AntiWindup::None, d).unwrap();
            // At rest at r = y = 0, then r = 1.
            let x = law.initial_state(0.0, 0.0, 0.0);
            assert_eq!(law.output(&x, 1.0, 0.0).u, kick, "{d:?}");
        }
        // A step of the measurement instead is differentiated by both.
        let law = Law::new(c, lim.0, lim.1, AntiWindup::None, DerivativeOn::Measurement).unwrap();
        let x = law.initial_state(0.0, 0.0, 0.0);
        assert_eq!(law.output(&x, 0.0, 1.0).u, -2.0 - 0.3 / 0.05);
    }

    /// Pure integrator Ki = 1 on a constant error 1, output range ±0.5, error reversed to −1
    /// at T = 3 s. Without anti-windup the integral reaches I(T) = 3 and the output stays at
    /// +0.5 until I falls below 0.5, T − 0.5 = 2.5 s after the reversal; clamped, I stops at
    /// 0.5 and the output leaves the limit at once; back-calculation with Tt holds
    /// I(t) = 0.5 + Tt·(1 − e^(−(t − 0.5)/Tt)) after the limit is reached at t = 0.5.
    #[test]
    fn anti_windup_rules_against_closed_forms() {
        let c = pid(0.0, 1.0, 0.0, 0.0);
        let e = |t: f64| if t < 3.0 { 1.0 } else { -1.0 };
        let leave = |aw: AntiWindup| {
            let law = Law::new(c, -0.5, 0.5, aw, DerivativeOn::Error).unwrap();
            let traj = rk4(&law, [0.0, 0.0], e, |_| 0.0, 8.0, 80_000);
            let (t_rev, x_rev, _) = traj.iter().find(|(t, ..)| *t >= 3.0 - 1e-12).unwrap();
            let back = traj
                .iter()
                .find(|(t, _, o)| *t > 3.0 && o.u < 0.5 - 1e-9)
                .map(|(t, ..)| *t - 3.0);
            (*t_rev, x_rev[0], back, traj)
        };
        // RK4 at h = 1e-4 s steps over the reversal at t = 3 s: the step that ends there
        // sees the reversed error in its last stage, an error of h/3 in I(T).
        let (_, i_none, back_none, _) = leave(AntiWindup::None);
        assert!((i_none - 3.0).abs() < 1e-4, "{i_none}");
        assert!((back_none.unwrap() - 2.5).abs() < 2e-4, "{back_none:?}");
        let (_, i_clamp, back_clamp, _) = leave(AntiWindup::Clamping);
        assert!((i_clamp - 0.5).abs() < 1e-3, "{i_clamp}");
        assert!(back_clamp.unwrap() < 1e-3, "{back_clamp:?}");
        let tt = 0.4;
        let (_, i_bc, _, traj) = leave(AntiWindup::BackCalculation { tt });
        let exact = |t: f64| 0.5 + tt * (1.0 - (-(t - 0.5) / tt).exp());
        assert!((i_bc - exact(3.0)).abs() < 1e-4, "{i_bc} vs {}", exact(3.0));
        for (t, x, out) in &traj {
            if *t > 0.6 && *t < 3.0 {
                assert!((x[0] - exact(*t)).abs() < 1e-4, "t = {t}");
            }
            assert!(out.u <= 0.5 && out.u >= -0.5);
        }
    }

    /// Sampled at h: the forward-Euler integral of a constant error is exact (I_k = k·h·Ki),
    /// and the exactly discretised filter gives the continuous derivative term at every
    /// sample instant, D_k = (Kd/Tf)·e^(−k·h/Tf).
    #[test]
    fn sampled_law_matches_the_continuous_one_at_the_samples() {
        let (ki, kd, tf, h) = (0.7, 0.3, 0.05, 1e-3);
        let c = pid(0.0, ki, kd, tf);
        let law = Law::new(
            c,
            f64::NEG_INFINITY,
            f64::INFINITY,
            AntiWindup::None,
            DerivativeOn::Error,
        )
        .unwrap();
        let mut s = Sampled::new(law, h, [0.0, 0.0]).unwrap();
        for k in 0..500 {
            let t = k as f64 * h;
            let out = s.update(1.0, 0.0);
            let exact = ki * t + kd / tf * (-t / tf).exp();
            assert!(
                (out.u - exact).abs() < 1e-12,
                "k = {k}: {} vs {exact}",
                out.u
            );
        }
        assert_eq!(s.period(), h);
    }

    /// Whatever the gains, state and signals, the output stays inside the limits.
    #[test]
    fn output_never_leaves_its_range() {
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..2000 {
            let c = pid(10.0 * next(), 10.0 * next(), next(), 0.01 + next().abs());
            let (lo, hi) = (-1.0 - next().abs(), 1.0 + next().abs());
            for aw in [
                AntiWindup::None,
                AntiWindup::Clamping,
                AntiWindup::BackCalculation { tt: 0.1 },
            ] {
                let law = Law::new(c, lo, hi, aw, DerivativeOn::Measurement).unwrap();
                let x = [100.0 * next(), 100.0 * next()];
                let out = law.output(&x, 10.0 * next(), 10.0 * next());
                assert!(out.u >= lo && out.u <= hi);
                assert_eq!(out.saturated(), out.u != out.unlimited);
            }
        }
    }

    #[test]
    fn bad_ranges_periods_and_tracking_times_are_refused() {
        let c = pid(1.0, 1.0, 0.0, 0.0);
        let d = DerivativeOn::Error;
        for (lo, hi) in [(1.0, 1.0), (2.0, 1.0), (f64::NAN, 1.0), (0.0, f64::NAN)] {
            assert!(
                Law::new(c, lo, hi, AntiWindup::None, d).is_err(),
                "{lo} {hi}"
            );
        }
        for tt in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let aw = AntiWindup::BackCalculation { tt };
            assert!(Law::new(c, -1.0, 1.0, aw, d).is_err(), "{tt}");
        }
        let bad_pid = pid(f64::NAN, 0.0, 0.0, 0.0);
        assert!(Law::new(bad_pid, -1.0, 1.0, AntiWindup::None, d).is_err());
        let law = Law::new(c, -1.0, 1.0, AntiWindup::None, d).unwrap();
        for h in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
            assert!(Sampled::new(law, h, [0.0, 0.0]).is_err(), "{h}");
        }
        assert!(Sampled::new(law, 1e-3, [f64::NAN, 0.0]).is_err());
        assert_eq!(
            Law::default_tracking_time(&pid(2.0, 0.5, 0.0, 0.0)),
            Some(4.0)
        );
        // √(Ti·Td) = √(4 · 0.15) for Kp = 2, Ki = 0.5, Kd = 0.3.
        let tt = Law::default_tracking_time(&pid(2.0, 0.5, 0.3, 0.01)).unwrap();
        assert!((tt - 0.6f64.sqrt()).abs() < 1e-15);
        assert_eq!(Law::default_tracking_time(&pid(0.0, 0.5, 0.0, 0.0)), None);
    }
}
