//! Vehicle dimensions and tracking-error envelopes.

use super::MergeError;
use crate::metrics::Summary;
use serde::{Deserialize, Serialize};

/// Tracking-error envelope of one vehicle: how far it may be from its plan.
///
/// Measured with the lead–lag judgement: `max_lead_m` is the largest lead (actual ahead of
/// target, positive lead–lag), `max_lag_m` the largest lag (magnitude of the most negative
/// lead–lag), `max_lateral_m` the largest absolute lateral deviation. Take them from one run's
/// `summary.json` ([`Envelope::from_summary`]), from a high quantile of a sweep over seeds (for
/// example p99.9), or by hand; all must be finite and non-negative.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Envelope {
    /// Largest lead, m (≥ 0).
    pub max_lead_m: f64,
    /// Largest lag, m (≥ 0).
    pub max_lag_m: f64,
    /// Largest absolute lateral deviation, m (≥ 0).
    pub max_lateral_m: f64,
}

impl Envelope {
    /// A perfectly tracking vehicle (all zero).
    pub const ZERO: Self = Self {
        max_lead_m: 0.0,
        max_lag_m: 0.0,
        max_lateral_m: 0.0,
    };

    /// Checks that every value is finite and non-negative; `vehicle` names it in the error.
    pub fn validate(&self, vehicle: &str) -> Result<(), MergeError> {
        check(vehicle, "max_lead_m", self.max_lead_m)?;
        check(vehicle, "max_lag_m", self.max_lag_m)?;
        check(vehicle, "max_lateral_m", self.max_lateral_m)
    }

    /// The envelope of one judged run: lead = `max(lead_lag.max, 0)`, lag =
    /// `max(−lead_lag.min, 0)`, lateral = `lateral.max_abs`.
    ///
    /// ```
    /// use sttrack::merging::Envelope;
    /// use sttrack::metrics::{Stats, Summary};
    /// let mut summary = Summary::from_deviations(&[]);
    /// summary.lead_lag = Stats::from_values([-0.8, 0.3, 1.2]);
    /// summary.lateral = Stats::from_values([-0.05, 0.02]);
    /// let e = Envelope::from_summary(&summary, "ego").unwrap();
    /// assert_eq!((e.max_lead_m, e.max_lag_m, e.max_lateral_m), (1.2, 0.8, 0.05));
    /// ```
    pub fn from_summary(summary: &Summary, vehicle: &str) -> Result<Self, MergeError> {
        let ll = summary
            .lead_lag
            .as_ref()
            .ok_or_else(|| MergeError::MissingEnvelope {
                vehicle: vehicle.into(),
                reason: "the summary has no lead_lag statistics".into(),
            })?;
        let lat = summary
            .lateral
            .as_ref()
            .ok_or_else(|| MergeError::MissingEnvelope {
                vehicle: vehicle.into(),
                reason: "the summary has no lateral statistics".into(),
            })?;
        let e = Self {
            max_lead_m: ll.max.max(0.0),
            max_lag_m: (-ll.min).max(0.0),
            max_lateral_m: lat.max_abs,
        };
        e.validate(vehicle)?;
        Ok(e)
    }
}

/// Dimensions and envelope of one vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VehicleSpec {
    /// Overall length, m (the tube extends this far behind the planned front position).
    pub length_m: f64,
    /// Overall width, m.
    pub width_m: f64,
    /// Tracking-error envelope.
    pub envelope: Envelope,
}

impl VehicleSpec {
    /// A passenger car 4.8 m × 1.9 m with the given envelope.
    pub fn car(envelope: Envelope) -> Self {
        Self {
            length_m: 4.8,
            width_m: 1.9,
            envelope,
        }
    }

    /// Checks dimensions (finite, positive) and envelope.
    pub fn validate(&self, vehicle: &str) -> Result<(), MergeError> {
        check(vehicle, "length_m", self.length_m)?;
        check(vehicle, "width_m", self.width_m)?;
        self.envelope.validate(vehicle)
    }

    /// Half the width plus the lateral envelope: the half-width of the lateral band, m.
    pub fn band_half_width_m(&self) -> f64 {
        0.5 * self.width_m + self.envelope.max_lateral_m
    }
}

fn check(vehicle: &str, field: &'static str, value: f64) -> Result<(), MergeError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(MergeError::InvalidValue {
            vehicle: vehicle.into(),
            field,
            value,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::Stats;

    #[test]
    fn negative_or_nan_envelope_is_rejected() {
        let mut e = Envelope::ZERO;
        e.max_lag_m = -0.1;
        let err = e.validate("m1").unwrap_err();
        assert_eq!(
            err,
            MergeError::InvalidValue {
                vehicle: "m1".into(),
                field: "max_lag_m",
                value: -0.1
            }
        );
        assert_eq!(
            err.to_string(),
            "vehicle `m1`: max_lag_m must be a finite non-negative number, got -0.1"
        );
        e.max_lag_m = 0.0;
        e.max_lateral_m = f64::NAN;
        assert!(matches!(
            e.validate("m1"),
            Err(MergeError::InvalidValue {
                field: "max_lateral_m",
                ..
            })
        ));
    }

    #[test]
    fn summary_without_lead_lag_is_missing_envelope() {
        let s = Summary::from_deviations(&[]);
        assert!(matches!(
            Envelope::from_summary(&s, "r"),
            Err(MergeError::MissingEnvelope { .. })
        ));
    }

    #[test]
    fn always_lagging_run_has_zero_lead() {
        let mut s = Summary::from_deviations(&[]);
        s.lead_lag = Stats::from_values([-2.0, -0.5]);
        s.lateral = Stats::from_values([0.1]);
        let e = Envelope::from_summary(&s, "r").unwrap();
        assert_eq!(
            (e.max_lead_m, e.max_lag_m, e.max_lateral_m),
            (0.0, 2.0, 0.1)
        );
    }
}
