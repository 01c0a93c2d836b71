//! Input signals: piecewise-constant in time (steps, pulse trains, held
//! samples) plus ramps, which the simulator turns into steps through an integrator so that
//! every response stays exact.

use crate::error::{Error, Param, Result, SignalField, SignalName};

/// An input signal u(t), right-continuous.
#[derive(Debug, Clone, PartialEq)]
pub enum Signal {
    /// u = 0.
    Zero,
    /// u = amplitude for t ≥ delay.
    Step {
        /// Step height.
        amplitude: f64,
        /// Time of the step, s.
        delay: f64,
    },
    /// A pulse train: amplitude during the first `width`·period of every period, starting at
    /// `delay` (e.g. amplitude 1, period 20 s, width 5 %, delay 100 s).
    Pulse {
        /// Pulse height.
        amplitude: f64,
        /// Period, s.
        period: f64,
        /// Pulse width as a fraction of the period, in (0, 1).
        width: f64,
        /// Start of the first pulse, s.
        delay: f64,
    },
    /// u = slope·(t − delay) for t ≥ delay.
    Ramp {
        /// Slope, units per second.
        slope: f64,
        /// Start of the ramp, s.
        delay: f64,
    },
    /// Samples held over each step of the simulation grid (zero-order hold); the last value
    /// is held beyond the end.
    Samples(Vec<f64>),
}

/// The most pulse periods a pulse train may have inside one simulation window.
pub const MAX_PULSES: f64 = 1e6;

impl Signal {
    /// A unit-free step of `amplitude` at t = 0.
    pub fn step(amplitude: f64) -> Signal {
        Signal::Step {
            amplitude,
            delay: 0.0,
        }
    }

    /// Check the signal's parameters; `name` (a `&'static str` or a [`SignalName`]) names the
    /// signal in the error.
    pub fn validate(&self, name: impl Into<SignalName>) -> Result<()> {
        let name = name.into();
        let bad = |field: SignalField, x: f64, accepted: &str| {
            let param = Param::Signal {
                signal: name,
                field,
            };
            Error::invalid(param, x, accepted)
        };
        let finite = |field: SignalField, x: f64| {
            if x.is_finite() {
                Ok(())
            } else {
                Err(bad(field, x, "must be finite"))
            }
        };
        let non_negative = |field: SignalField, x: f64| {
            if x.is_finite() && x >= 0.0 {
                Ok(())
            } else {
                Err(bad(field, x, "must be a finite number >= 0"))
            }
        };
        match self {
            Signal::Zero => Ok(()),
            Signal::Step { amplitude, delay } => {
                finite(SignalField::Amplitude, *amplitude)?;
                non_negative(SignalField::Delay, *delay)
            }
            Signal::Ramp { slope, delay } => {
                finite(SignalField::Slope, *slope)?;
                non_negative(SignalField::Delay, *delay)
            }
            Signal::Pulse {
                amplitude,
                period,
                width,
                delay,
            } => {
                finite(SignalField::Amplitude, *amplitude)?;
                non_negative(SignalField::Delay, *delay)?;
                if !(period.is_finite() && *period > 0.0) {
                    return Err(bad(
                        SignalField::Period,
                        *period,
                        "must be a finite number > 0",
                    ));
                }
                if !(width.is_finite() && *width > 0.0 && *width < 1.0) {
                    return Err(bad(
                        SignalField::Width,
                        *width,
                        "must be a fraction in (0, 1)",
                    ));
                }
                Ok(())
            }
            Signal::Samples(v) => {
                if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                    return Err(bad(SignalField::Sample(i), *x, "must be finite"));
                }
                Ok(())
            }
        }
    }

    /// `true` for a ramp (simulated through an integrator).
    pub fn is_ramp(&self) -> bool {
        matches!(self, Signal::Ramp { .. })
    }

    /// The value at time t (right-continuous); `h` is the grid step, used by `Samples`.
    pub fn value(&self, t: f64, h: f64) -> f64 {
        match self {
            Signal::Zero => 0.0,
            Signal::Step { amplitude, delay } => {
                if t >= *delay {
                    *amplitude
                } else {
                    0.0
                }
            }
            Signal::Ramp { slope, delay } => {
                if t >= *delay {
                    slope * (t - delay)
                } else {
                    0.0
                }
            }
            Signal::Pulse {
                amplitude,
                period,
                width,
                delay,
            } => {
                if t < *delay {
                    return 0.0;
                }
                let phase = (t - delay) / period;
                if phase - phase.floor() < *width {
                    *amplitude
                } else {
                    0.0
                }
            }
            Signal::Samples(v) => {
                if v.is_empty() {
                    return 0.0;
                }
                let k = ((t / h) + 1e-9).floor().max(0.0) as usize;
                v[k.min(v.len() - 1)]
            }
        }
    }

    /// The value driving the simulated system: a ramp enters through an integrator, so it is
    /// driven by its slope (a step).
    pub fn drive(&self, t: f64, h: f64) -> f64 {
        match self {
            Signal::Ramp { slope, delay } => {
                if t >= *delay {
                    *slope
                } else {
                    0.0
                }
            }
            other => other.value(t, h),
        }
    }

    /// The number of pulse periods that start in [0, t_end] (0 for any other signal), after
    /// checking that the train can be simulated: at most [`MAX_PULSES`] periods in the window,
    /// each pulse longer than the rounding of its start time. Each edge costs a split
    /// simulation step, so the cost would grow without bound, and a silently truncated train
    /// would be a wrong answer. Allocates nothing, so a caller can check a scenario up front.
    pub fn pulse_count(&self, t_end: f64) -> Result<u64> {
        let Signal::Pulse {
            period,
            width,
            delay,
            ..
        } = self
        else {
            return Ok(0);
        };
        if *delay > t_end {
            return Ok(0);
        }
        let count = ((t_end - delay) / period).floor() + 1.0;
        if count.is_nan() || count > MAX_PULSES {
            return Err(Error::invalid(
                Param::Period,
                format!("{} s", crate::error::number(*period)),
                format!(
                    "at most {} pulses between the delay and the end of the simulation: period >= {} s",
                    crate::error::number(MAX_PULSES),
                    crate::error::bound((t_end - delay) / (MAX_PULSES - 1.0), true)
                ),
            ));
        }
        let last = delay + (count - 1.0) * period;
        if last.is_nan() || last + width * period <= last {
            return Err(Error::invalid(
                Param::Width,
                format!("{} s", crate::error::number(width * period)),
                format!(
                    "a pulse must be longer than the rounding of its start time ({} s)",
                    crate::error::number(last)
                ),
            ));
        }
        Ok(count as u64)
    }

    /// The times in [0, t_end] where the driving value jumps (grid-aligned `Samples` jumps
    /// are not listed: they fall on grid points). A pulse train is refused as
    /// [`Signal::pulse_count`] says.
    pub fn breakpoints(&self, t_end: f64) -> Result<Vec<f64>> {
        match self {
            Signal::Zero | Signal::Samples(_) => Ok(Vec::new()),
            Signal::Step { delay, .. } | Signal::Ramp { delay, .. } => Ok(if *delay <= t_end {
                vec![*delay]
            } else {
                Vec::new()
            }),
            Signal::Pulse {
                period,
                width,
                delay,
                ..
            } => {
                let count = self.pulse_count(t_end)?;
                let mut out = Vec::with_capacity(2 * count as usize);
                for k in 0..count {
                    let start = delay + k as f64 * period;
                    if start > t_end {
                        break;
                    }
                    out.push(start);
                    let stop = start + width * period;
                    if stop <= t_end {
                        out.push(stop);
                    }
                }
                Ok(out)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pulse(period: f64, width: f64, delay: f64) -> Signal {
        Signal::Pulse {
            amplitude: 1.0,
            period,
            width,
            delay,
        }
    }

    #[test]
    fn pulse_edges_are_every_start_and_stop_inside_the_window() {
        // Period 2 s, width 25 % (0.5 s), delay 1 s, window [0, 6]: starts 1, 3, 5; stops
        // 1.5, 3.5, 5.5.
        let b = pulse(2.0, 0.25, 1.0).breakpoints(6.0).unwrap();
        assert_eq!(b, vec![1.0, 1.5, 3.0, 3.5, 5.0, 5.5]);
        // A stop past the window is left out; a delay past it gives no edge.
        assert_eq!(
            pulse(2.0, 0.25, 1.0).breakpoints(5.2).unwrap(),
            vec![1.0, 1.5, 3.0, 3.5, 5.0]
        );
        assert!(pulse(2.0, 0.25, 7.0).breakpoints(6.0).unwrap().is_empty());
        // The count behind them: starts 1, 3, 5 in [0, 6]; none after a late delay.
        assert_eq!(pulse(2.0, 0.25, 1.0).pulse_count(6.0).unwrap(), 3);
        assert_eq!(pulse(2.0, 0.25, 7.0).pulse_count(6.0).unwrap(), 0);
        assert_eq!(Signal::step(1.0).pulse_count(6.0).unwrap(), 0);
    }

    #[test]
    fn pulse_trains_beyond_the_bound_are_refused_not_truncated() {
        // Exactly MAX_PULSES periods fit: accepted, with every edge listed.
        let n = MAX_PULSES;
        let b = pulse(1.0, 0.5, 0.0).breakpoints(n - 1.0).unwrap();
        assert_eq!(b.len(), 2 * n as usize - 1);
        // One more period: refused (the old code stopped silently at 1e7 pulses).
        assert!(pulse(1.0, 0.5, 0.0).breakpoints(n).is_err());
        assert!(pulse(1e-300, 0.5, 0.0).breakpoints(200.0).is_err());
        // A pulse shorter than the rounding of its start time.
        assert!(pulse(1e-3, 1e-13, 0.0).breakpoints(200.0).is_err());
    }
}
