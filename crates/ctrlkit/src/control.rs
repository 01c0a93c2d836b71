//! Controllers: P, PI, PD and PID in parallel form
//! C(s) = Kp + Ki/s + Kd·s/(Tf·s + 1), the derivative always filtered.

use crate::error::{Error, Param, Result};
use crate::poly::Poly;
use crate::tf::Tf;

/// The controller structure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Form {
    /// Kp.
    P,
    /// Kp + Ki/s.
    Pi,
    /// Kp + Kd·s/(Tf·s + 1).
    Pd,
    /// Kp + Ki/s + Kd·s/(Tf·s + 1).
    #[default]
    Pid,
}

impl Form {
    /// Lower-case name, as on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Form::P => "p",
            Form::Pi => "pi",
            Form::Pd => "pd",
            Form::Pid => "pid",
        }
    }
    /// `true` if the form has an integral term.
    pub fn has_integral(self) -> bool {
        matches!(self, Form::Pi | Form::Pid)
    }
    /// `true` if the form has a (filtered) derivative term.
    pub fn has_derivative(self) -> bool {
        matches!(self, Form::Pd | Form::Pid)
    }
}

/// Gains of a parallel PID, in the plant's units (the controller's input is the error of the
/// controlled signal, its output the plant's input).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pid {
    /// Proportional gain Kp.
    pub kp: f64,
    /// Integral gain Ki, 1/s.
    pub ki: f64,
    /// Derivative gain Kd, s.
    pub kd: f64,
    /// Derivative filter time constant Tf, s (> 0 whenever Kd ≠ 0).
    pub tf: f64,
}

impl Pid {
    /// A proportional controller.
    pub fn p(kp: f64) -> Pid {
        Pid {
            kp,
            ki: 0.0,
            kd: 0.0,
            tf: 0.0,
        }
    }

    /// The form the non-zero gains make up.
    pub fn form(&self) -> Form {
        match (self.ki != 0.0, self.kd != 0.0) {
            (false, false) => Form::P,
            (true, false) => Form::Pi,
            (false, true) => Form::Pd,
            (true, true) => Form::Pid,
        }
    }

    /// Check the gains: finite; Tf > 0 when Kd ≠ 0.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            (Param::Kp, self.kp),
            (Param::Ki, self.ki),
            (Param::Kd, self.kd),
            (Param::Tf, self.tf),
        ] {
            if !v.is_finite() {
                return Err(Error::invalid(name, v, "must be finite"));
            }
            // A subnormal gain has lost its digits and its products with a plant underflow
            // to 0 (Kp = 5e-324: the loop C·G = 0, reported "marginal").
            if v != 0.0 && !v.is_normal() {
                return Err(Error::invalid(
                    name,
                    v,
                    "must be 0 or at least 2.2250738585072014e-308 in magnitude (a normal float)",
                ));
            }
        }
        if self.kd != 0.0 && self.tf <= 0.0 {
            return Err(Error::invalid(
                Param::Tf,
                self.tf,
                "the derivative filter time constant must be > 0 when kd ≠ 0",
            ));
        }
        if self.tf < 0.0 {
            return Err(Error::invalid(Param::Tf, self.tf, "must be >= 0"));
        }
        Ok(())
    }

    /// C(s) as a transfer function: over the common denominator s^[Ki≠0]·(Tf·s + 1)^[Kd≠0].
    pub fn tf(&self) -> Result<Tf> {
        self.validate()?;
        let one = Poly::constant(1.0);
        let s = Poly::monomial(1.0, 1);
        let filter = if self.kd != 0.0 {
            Poly::from_ascending(vec![1.0, self.tf])?
        } else {
            one.clone()
        };
        let integ = if self.ki != 0.0 { s.clone() } else { one };
        // C = [Kp·s·F + Ki·F + Kd·s²]/(s·F) with the factors present only when used.
        let mut num = &(&Poly::constant(self.kp) * &integ) * &filter;
        if self.ki != 0.0 {
            num = &num + &filter.scale(self.ki);
        }
        if self.kd != 0.0 {
            num = &num + &(&integ * &s).scale(self.kd);
        }
        Tf::new(num, &integ * &filter)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::C64;

    #[test]
    fn parallel_form_evaluates_term_by_term() {
        let c = Pid {
            kp: 2.0,
            ki: 0.5,
            kd: 0.3,
            tf: 0.01,
        };
        let g = c.tf().unwrap();
        for w in [0.1, 1.0, 10.0, 300.0] {
            let s = C64::new(0.0, w);
            let want = C64::new(2.0, 0.0) + 0.5 / s + 0.3 * s / (0.01 * s + 1.0);
            assert!((g.eval(s) - want).norm() < 1e-12 * want.norm());
        }
        assert_eq!(g.den().degree(), Some(2));
        assert_eq!(Pid::p(3.0).tf().unwrap(), Tf::gain(3.0).unwrap());
        let pi = Pid {
            kd: 0.0,
            tf: 0.0,
            ..c
        }
        .tf()
        .unwrap();
        assert_eq!(pi, Tf::from_descending(&[2.0, 0.5], &[1.0, 0.0]).unwrap());
        assert_eq!(c.form(), Form::Pid);
        assert!(Pid { tf: 0.0, ..c }.tf().is_err());
    }
}
