//! The machine command: what an operator's (or a controller's) hands and feet set.

use serde::{Deserialize, Serialize};

use crate::error::CommandError;

/// Transmission selection.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Gear {
    /// Reverse.
    Reverse,
    /// Neutral: no tractive force.
    #[default]
    Neutral,
    /// Forward gear `n`, 1-based.
    Forward(u8),
}

/// One command, held by the plant until the next.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Command {
    /// Boom valve command in [-1, 1]; positive raises the boom.
    pub boom: f64,
    /// Bucket valve command in [-1, 1]; positive curls the bucket back.
    pub bucket: f64,
    /// Throttle in [0, 1].
    pub throttle: f64,
    /// Service brake in [0, 1].
    pub brake: f64,
    /// Gear.
    pub gear: Gear,
}

fn in_range(field: &'static str, v: f64, lo: f64, hi: f64) -> Result<(), CommandError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(CommandError { field, value: format!("{v}"), allowed: format!("a finite number in [{lo}, {hi}]") })
    }
}

impl Command {
    /// Checks every field; `forward_gears` is the machine's number of forward gears.
    #[inline]
    pub fn validate(&self, forward_gears: usize) -> Result<(), CommandError> {
        in_range("boom", self.boom, -1.0, 1.0)?;
        in_range("bucket", self.bucket, -1.0, 1.0)?;
        in_range("throttle", self.throttle, 0.0, 1.0)?;
        in_range("brake", self.brake, 0.0, 1.0)?;
        if let Gear::Forward(n) = self.gear
            && (n == 0 || n as usize > forward_gears)
        {
            return Err(CommandError {
                field: "gear",
                value: format!("Forward({n})"),
                allowed: format!("Reverse, Neutral or Forward(1..={forward_gears})"),
            });
        }
        Ok(())
    }
}
