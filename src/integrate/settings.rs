//! Integration settings with documented defaults and one `validate()` that states the range.

use super::method::Method;
use serde::{Deserialize, Serialize};

/// Integration settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Settings {
    /// Default `dop853-regions`.
    pub method: Method,
    /// Relative tolerance of the adaptive methods, in (0, 1). Default 1e-10.
    pub rtol: f64,
    /// Absolute tolerance of the adaptive methods, > 0. Default 1e-12.
    pub atol: f64,
    /// Fixed step of `rk4`, in (0, 1]. Default 1e-3.
    pub step: f64,
    /// Give up on a loop that has not closed by this time, > 0. Default 500.
    pub t_max: f64,
    /// Give up after this many steps in all, >= 1. Default 2,000,000.
    pub max_steps: u64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            method: Method::default(),
            rtol: 1e-10,
            atol: 1e-12,
            step: 1e-3,
            t_max: 500.0,
            max_steps: 2_000_000,
        }
    }
}

/// What [`Settings::validate`] allows of each value, as its messages and `--help` say it.
pub const RTOL_ALLOWED: &str = "must lie in (0, 1)";
pub const ATOL_ALLOWED: &str = "must be a finite number > 0";
pub const STEP_ALLOWED: &str = "must lie in (0, 1]";
pub const T_MAX_ALLOWED: &str = "must be a finite number > 0";

/// A bad integration setting.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{name} = {}: {allowed}", crate::number::shown(*.value))]
pub struct SettingsError {
    pub name: &'static str,
    pub value: f64,
    pub allowed: &'static str,
}

impl Settings {
    pub fn validate(&self) -> Result<(), SettingsError> {
        let check = |ok: bool, name, value, allowed| {
            if ok {
                Ok(())
            } else {
                Err(SettingsError {
                    name,
                    value,
                    allowed,
                })
            }
        };
        let r = self.rtol;
        check(r.is_finite() && r > 0.0 && r < 1.0, "rtol", r, RTOL_ALLOWED)?;
        let a = self.atol;
        check(a.is_finite() && a > 0.0, "atol", a, ATOL_ALLOWED)?;
        let h = self.step;
        check(
            h.is_finite() && h > 0.0 && h <= 1.0,
            "step",
            h,
            STEP_ALLOWED,
        )?;
        let t = self.t_max;
        check(t.is_finite() && t > 0.0, "t_max", t, T_MAX_ALLOWED)?;
        check(
            self.max_steps >= 1,
            "max_steps",
            self.max_steps as f64,
            "must be at least 1",
        )?;
        Ok(())
    }

    /// The longest step a run may take under a cap: the cap for adaptive methods, and the fixed
    /// step (never more than the cap) for the others.
    pub fn max_step(&self, cap: f64) -> f64 {
        if self.method.info().adaptive() {
            cap
        } else {
            self.step.min(cap)
        }
    }
}
