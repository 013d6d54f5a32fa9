//! Deployment triggers of the 6-DOF step loop (issue 13). In the 7-state model the
//! trajectory is known in advance and the deployment time is found on it
//! (`Trajectory::time_of_pressure`); in the 6-DOF model the trajectory is part of the
//! state, so the event is detected as the loop goes: a trigger is a function of the
//! flight condition at the end of a step ([`TriggerCondition`]) whose residual crosses
//! zero from below at the event. The loop interpolates the residual linearly within the
//! step that crosses, then integrates a partial step from that step's start to the
//! interpolated time and refines it (regula falsi on the residual of the integrated
//! state), so the state at the event is integrated, not interpolated.

use crate::trajectory::Trajectory;

/// What a trigger can read at the end of a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriggerCondition {
    /// Time, s.
    pub t_s: f64,
    /// Geometric altitude, m.
    pub altitude_m: f64,
    /// Ambient standard pressure at that altitude (what a pressure switch reads), Pa.
    pub pressure_pa: f64,
    /// Mach number (air-relative).
    pub mach: f64,
    /// Dynamic pressure (air-relative), Pa.
    pub qbar_pa: f64,
}

/// A deployment trigger.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DeploymentTrigger {
    /// The paper's pressure switch: fires when the ambient standard pressure reaches
    /// `pressure_pa` (the standard pressure at 15 kft = 4572 m by default). The residual is
    /// ln(p) - ln(p_switch), so its linear interpolation is the 7-state model's
    /// interpolation in ln p.
    PressureSwitch {
        /// Switch pressure, Pa.
        pressure_pa: f64,
    },
}

impl DeploymentTrigger {
    /// The paper's pressure switch at the standard pressure of 4572 m.
    pub fn paper() -> Self {
        DeploymentTrigger::PressureSwitch { pressure_pa: Trajectory::deployment_pressure_pa() }
    }

    /// The residual at `c`: negative before the event, >= 0 from it on.
    #[inline]
    pub fn residual(&self, c: &TriggerCondition) -> f64 {
        match *self {
            DeploymentTrigger::PressureSwitch { pressure_pa } => c.pressure_pa.ln() - pressure_pa.ln(),
        }
    }

    /// The trigger in words (for a not-deployed sample's detail).
    pub fn describe(&self) -> String {
        match *self {
            DeploymentTrigger::PressureSwitch { pressure_pa } => format!("the deployment pressure {pressure_pa:.0} Pa"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pressure_switch_fires_at_the_switch_pressure() {
        let t = DeploymentTrigger::paper();
        let p = Trajectory::deployment_pressure_pa();
        let c = |pressure_pa| TriggerCondition { t_s: 0.0, altitude_m: 0.0, pressure_pa, mach: 0.4, qbar_pa: 1e4 };
        assert!(t.residual(&c(0.99 * p)) < 0.0);
        assert_eq!(t.residual(&c(p)), 0.0);
        assert!(t.residual(&c(1.01 * p)) > 0.0);
        assert!((p - 57_180.0).abs() < 100.0, "USSA-1976 at 4572 m: {p}"); // 15 000 ft: 57.18 kPa (standard altimetry tables)
    }
}
