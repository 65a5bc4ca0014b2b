//! Reference channels for the TRACKING term: the channel names a criterion file may list, the
//! model quantity each one measures, and the reference curve as a [`PeriodicReference`].
//! Shared by collocation (`crate::solve`) and shooting (`crate::shooting`).

use super::builtin::{PeriodicReference, TrackedQuantity};
use super::error::ChannelError;
use crate::reference::{ChannelCurve, ReferenceSet};
use std::sync::Arc;

/// A reference channel as a [`PeriodicReference`] for tracking.
pub struct CurveReference(pub ChannelCurve);

impl PeriodicReference for CurveReference {
    fn at(&self, theta: f64) -> [f64; 4] {
        let m = self.0.mean(theta);
        let s = self.0.sd(theta);
        [m.value, m.d1, s.value, s.d1]
    }
    fn second_derivatives(&self, theta: f64) -> Option<[f64; 2]> {
        Some([self.0.mean(theta).d2, self.0.sd(theta).d2])
    }
}

/// Map a tracked channel name to the model quantity and its reference curve.
pub fn tracked_channel(
    reference: &ReferenceSet,
    name: &str,
) -> Result<(TrackedQuantity, Arc<dyn PeriodicReference>), ChannelError> {
    let quantity = match name {
        "pedal_force_x" => TrackedQuantity::PedalForceX,
        "pedal_force_y" => TrackedQuantity::PedalForceY,
        "pedal_angle_deg" => TrackedQuantity::PedalAngle,
        "crank_torque" => TrackedQuantity::CrankTorque,
        "hip_moment" => TrackedQuantity::JointMoment(0),
        "knee_moment" => TrackedQuantity::JointMoment(1),
        "ankle_moment" => TrackedQuantity::JointMoment(2),
        other => {
            return Err(ChannelError::Unknown {
                name: other.to_string(),
            });
        }
    };
    let curve = reference
        .get(name)
        .ok_or_else(|| ChannelError::NotInReference {
            name: name.to_string(),
        })?;
    Ok((quantity, Arc::new(CurveReference(curve.clone()))))
}
