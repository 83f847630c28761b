//! PID with anti-windup and output limits.

use serde::{Deserialize, Serialize};

/// PID gains and limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct PidGains {
    /// Proportional gain.
    pub kp: f64,
    /// Integral gain, per second.
    pub ki: f64,
    /// Derivative gain, seconds.
    pub kd: f64,
    /// Limit of the integral term's contribution (±, output units).
    pub integral_limit: f64,
    /// Output limit (±, output units).
    pub output_limit: f64,
}

impl Default for PidGains {
    fn default() -> Self {
        Self {
            kp: 1.0,
            ki: 0.0,
            kd: 0.0,
            integral_limit: 1.0,
            output_limit: f64::INFINITY,
        }
    }
}

/// The terms of one PID step.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PidTerms {
    /// Proportional term.
    pub p: f64,
    /// Integral term.
    pub i: f64,
    /// Derivative term.
    pub d: f64,
    /// Limited output.
    pub out: f64,
}

/// A discrete PID controller. Anti-windup: the integral is clamped to ±`integral_limit`
/// and frozen while the caller reports the downstream actuator saturated in the direction the
/// error pushes (conditional integration).
#[derive(Debug, Clone, PartialEq)]
pub struct Pid {
    g: PidGains,
    integral: f64,
    prev_error: Option<f64>,
}

impl Pid {
    /// A PID at rest.
    pub fn new(g: PidGains) -> Self {
        Self {
            g,
            integral: 0.0,
            prev_error: None,
        }
    }

    /// One step with error `e` over period `dt`. `saturated` is the sign (−1, 0, +1) in which
    /// the downstream output was saturated at the previous step; integration that would push
    /// further into it is skipped.
    ///
    /// ```
    /// use sttrack::control::pid::{Pid, PidGains};
    /// let mut pid = Pid::new(PidGains { kp: 2.0, ki: 1.0, kd: 0.0, integral_limit: 10.0, output_limit: 5.0 });
    /// let t = pid.step(1.0, 0.1, 0);
    /// assert_eq!((t.p, t.out), (2.0, 2.0 + 0.1));
    /// assert_eq!(pid.step(10.0, 0.1, 0).out, 5.0); // output limit
    /// ```
    pub fn step(&mut self, e: f64, dt: f64, saturated: i8) -> PidTerms {
        let p = self.g.kp * e;
        let push = self.g.ki * e;
        let blocked = (saturated > 0 && push > 0.0) || (saturated < 0 && push < 0.0);
        if !blocked {
            self.integral =
                (self.integral + push * dt).clamp(-self.g.integral_limit, self.g.integral_limit);
        }
        let d = match self.prev_error {
            Some(pe) if dt > 0.0 => self.g.kd * (e - pe) / dt,
            _ => 0.0,
        };
        self.prev_error = Some(e);
        let raw = p + self.integral + d;
        let out = raw.clamp(-self.g.output_limit, self.g.output_limit);
        PidTerms {
            p,
            i: self.integral,
            d,
            out,
        }
    }

    /// Clears the integral and derivative memory.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.prev_error = None;
    }
}
