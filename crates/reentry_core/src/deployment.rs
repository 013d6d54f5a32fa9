//! Parachute deployment: the ONE definition of a deployment trigger, used by both models
//! (docs/model.md section 2a), and the validated `[deployment]` section of a vehicle.
//!
//! A trigger is the first crossing of a threshold by one quantity of the flight
//! condition ([`TriggerCondition`]: time, altitude, ambient pressure, Mach number,
//! dynamic pressure). [`DeploymentTrigger::residual`] is negative before the event and
//! non-negative from it on. The 7-state model finds the event on the precomputed trajectory
//! (`dynamics::trigger::deployment_time`); the coupled 6-DOF model watches the residual of
//! its own state in its step loop. Both read the residual through a [`TriggerWatch`],
//! which holds the one piece of history a trigger needs:
//!
//! - "pressure_altitude": ln(p) - ln(p_switch), p the standard pressure at the altitude
//!   (what a pressure switch reads), p_switch the standard pressure of `altitude_m`;
//! - "altitude": altitude_m - h;
//! - "time": t - (entry.time_s + time_after_entry_s);
//! - "mach", "dynamic_pressure" ("below a threshold"): threshold - x, ARMED only once x
//!   has been above the threshold at a node. At the entry interface qbar (and at the end
//!   of a deceleration Mach) is also below the threshold: the arming makes the trigger fire
//!   at the first downward crossing after the quantity has risen above it, i.e. on the
//!   descent after its maximum (for a single-peaked history the two are the same; a Mach
//!   threshold below the entry Mach is armed from the entry on).
//!
//! After the trigger the payload flies `delay_s` more under the same equations to line
//! stretch (the 7-state model; the 6-DOF model refuses a delay).

use crate::atmosphere;
use crate::config::{DeploymentConfig, TriggerKind, VehicleConfig};
use crate::constants::DEPLOYMENT_ALTITUDE_M;
use crate::error::{CoreError, Result};
use crate::limits::{self, TRAJECTORY_STOP_MARGIN_M};
use crate::math;
use std::cell::Cell;

/// What a trigger can read at one instant.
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

/// A deployment trigger (module documentation).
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
    /// The geometric altitude falls to `altitude_m`.
    Altitude {
        /// Threshold altitude, m.
        altitude_m: f64,
    },
    /// The clock time reaches `t_s` (the entry time plus the user's time after entry).
    Time {
        /// Clock time of the event, s.
        t_s: f64,
    },
    /// The Mach number falls below `mach` after having been above it.
    MachBelow {
        /// Threshold Mach number.
        mach: f64,
    },
    /// The dynamic pressure falls below `qbar_pa` after having been above it.
    QbarBelow {
        /// Threshold dynamic pressure, Pa.
        qbar_pa: f64,
    },
}

/// The standard pressure at `altitude_m`, Pa (inside the atmosphere model: checked by the caller).
fn standard_pressure_pa(altitude_m: f64) -> f64 {
    atmosphere::pressure_pa(altitude_m)
        .expect("a trigger altitude lies inside the atmosphere model (limits::TRIGGER_ALTITUDE_M)")
}

impl DeploymentTrigger {
    /// The paper's pressure switch at the standard pressure of 4572 m.
    pub fn paper() -> Self {
        DeploymentTrigger::PressureSwitch {
            pressure_pa: standard_pressure_pa(DEPLOYMENT_ALTITUDE_M),
        }
    }

    /// The residual at `c`: negative before the event, >= 0 from it on (for a "below"
    /// trigger, once armed: [`TriggerWatch`]).
    #[inline]
    pub fn residual(&self, c: &TriggerCondition) -> f64 {
        match *self {
            DeploymentTrigger::PressureSwitch { pressure_pa } => math::ln(c.pressure_pa) - math::ln(pressure_pa),
            DeploymentTrigger::Altitude { altitude_m } => altitude_m - c.altitude_m,
            DeploymentTrigger::Time { t_s } => c.t_s - t_s,
            DeploymentTrigger::MachBelow { mach } => mach - c.mach,
            DeploymentTrigger::QbarBelow { qbar_pa } => qbar_pa - c.qbar_pa,
        }
    }

    /// Whether the trigger needs arming (a "below a threshold" trigger).
    pub fn needs_arming(&self) -> bool {
        matches!(
            self,
            DeploymentTrigger::MachBelow { .. } | DeploymentTrigger::QbarBelow { .. }
        )
    }

    /// Whether `c` arms the trigger: the quantity is above the threshold.
    #[inline]
    pub fn arms(&self, c: &TriggerCondition) -> bool {
        !self.needs_arming() || self.residual(c) < 0.0
    }

    /// The trigger in words (for a not-deployed sample's detail).
    pub fn describe(&self) -> String {
        match *self {
            DeploymentTrigger::PressureSwitch { pressure_pa } => format!("the deployment pressure {pressure_pa:.0} Pa"),
            DeploymentTrigger::Altitude { altitude_m } => format!("the deployment altitude {altitude_m} m"),
            DeploymentTrigger::Time { t_s } => format!("the deployment time t = {t_s} s"),
            DeploymentTrigger::MachBelow { mach } => {
                format!("the deployment Mach number {mach} on the descent (after being above it)")
            }
            DeploymentTrigger::QbarBelow { qbar_pa } => {
                format!("the deployment dynamic pressure {qbar_pa} Pa on the descent (after being above it)")
            }
        }
    }
}

/// A trigger with its arming state along one flight (module documentation). The state
/// is a `Cell` so that a watch can be read by a closure while the loop observes nodes.
#[derive(Debug, Clone)]
pub struct TriggerWatch {
    /// The trigger.
    pub trigger: DeploymentTrigger,
    armed: Cell<bool>,
}

impl TriggerWatch {
    /// A watch at the start of a flight (armed from the start unless a "below" trigger).
    pub fn new(trigger: DeploymentTrigger) -> Self {
        TriggerWatch {
            trigger,
            armed: Cell::new(!trigger.needs_arming()),
        }
    }

    /// Observe a node of the flight (arms the trigger if `c` does) and return its residual.
    #[inline]
    pub fn observe(&self, c: &TriggerCondition) -> f64 {
        if !self.armed.get() && self.trigger.arms(c) {
            self.armed.set(true);
        }
        self.residual(c)
    }

    /// The residual at `c` without observing it (-inf while not armed).
    #[inline]
    pub fn residual(&self, c: &TriggerCondition) -> f64 {
        if self.armed.get() {
            self.trigger.residual(c)
        } else {
            f64::NEG_INFINITY
        }
    }
}

/// The validated `[deployment]` of a vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Deployment {
    /// What the file asked for.
    pub kind: TriggerKind,
    /// The trigger's threshold in the file's terms (m, s after entry, Mach, Pa).
    pub value: f64,
    /// The trigger.
    pub trigger: DeploymentTrigger,
    /// Delay from the trigger to line stretch, s.
    pub delay_s: f64,
}

impl Deployment {
    /// The paper's: the pressure switch at 15 kft, no delay.
    pub fn paper() -> Self {
        Deployment {
            kind: TriggerKind::PressureAltitude,
            value: DEPLOYMENT_ALTITUDE_M,
            trigger: DeploymentTrigger::paper(),
            delay_s: 0.0,
        }
    }

    /// The deployment of `config` (its `[deployment]`, or the paper's when omitted); errors
    /// name the key (`deployment.mach`) and the allowed range.
    pub fn from_config(config: &VehicleConfig) -> Result<Self> {
        let Some(d) = &config.deployment else {
            return Ok(Self::paper());
        };
        Self::from_section(d, config.entry.time_s)
    }

    fn from_section(d: &DeploymentConfig, entry_time_s: f64) -> Result<Self> {
        let given = [
            ("altitude_m", d.altitude_m),
            ("time_after_entry_s", d.time_after_entry_s),
            ("mach", d.mach),
            ("qbar_pa", d.qbar_pa),
        ];
        let units = [" m", " s", "", " Pa"];
        let own = d.kind_key();
        if let Some(i) = given.iter().position(|(k, x)| *k != own && x.is_some()) {
            let (k, x) = given[i];
            return Err(CoreError::invalid(
                format!("deployment.{k}"),
                format!("{}{}", limits::display_value(x.unwrap_or(f64::NAN)), units[i]),
                format!(
                    "no value with trigger = {:?} (it reads deployment.{own} only)",
                    d.trigger.as_str()
                ),
            ));
        }
        let value = given.iter().find(|(k, _)| *k == own).and_then(|(_, x)| *x);
        let need = |limit: &limits::Limit| -> Result<f64> {
            match value {
                Some(x) => limit.check_as(&format!("deployment.{own}"), x),
                None => limit.default.ok_or_else(|| {
                    CoreError::invalid(
                        format!("deployment.{own}"),
                        "missing",
                        format!("{} (required with trigger = {:?})", limit.allowed(), d.trigger.as_str()),
                    )
                }),
            }
        };
        let (value, trigger) = match d.trigger {
            TriggerKind::PressureAltitude => {
                let h = need(&limits::TRIGGER_ALTITUDE_M)?;
                (
                    h,
                    DeploymentTrigger::PressureSwitch {
                        pressure_pa: standard_pressure_pa(h),
                    },
                )
            }
            TriggerKind::Altitude => {
                let h = match value {
                    Some(_) => need(&limits::TRIGGER_ALTITUDE_M)?,
                    None => {
                        return Err(CoreError::invalid(
                            "deployment.altitude_m",
                            "missing",
                            format!(
                                "{} (required with trigger = \"altitude\")",
                                limits::TRIGGER_ALTITUDE_M.allowed()
                            ),
                        ))
                    }
                };
                (h, DeploymentTrigger::Altitude { altitude_m: h })
            }
            TriggerKind::Time => {
                let dt = need(&limits::TRIGGER_TIME_AFTER_ENTRY_S)?;
                (dt, DeploymentTrigger::Time { t_s: entry_time_s + dt })
            }
            TriggerKind::Mach => {
                let m = need(&limits::TRIGGER_MACH)?;
                (m, DeploymentTrigger::MachBelow { mach: m })
            }
            TriggerKind::DynamicPressure => {
                let q = need(&limits::TRIGGER_QBAR_PA)?;
                (q, DeploymentTrigger::QbarBelow { qbar_pa: q })
            }
        };
        let delay_s = limits::DEPLOYMENT_DELAY_S.check_as("deployment.delay_s", d.delay_s)?;
        Ok(Deployment {
            kind: d.trigger,
            value,
            trigger,
            delay_s,
        })
    }

    /// Where a sample's point-mass trajectory may stop: [`TRAJECTORY_STOP_MARGIN_M`] below
    /// the trigger altitude of an altitude or pressure trigger without delay (the pressure
    /// switch reads the standard pressure, which no dispersion changes), else the ground.
    pub fn trajectory_stop_altitude_m(&self) -> f64 {
        match self.trigger {
            _ if self.delay_s > 0.0 => 0.0,
            DeploymentTrigger::PressureSwitch { .. } | DeploymentTrigger::Altitude { .. } => {
                (self.value - TRAJECTORY_STOP_MARGIN_M).max(0.0)
            }
            _ => 0.0,
        }
    }

    /// The trigger's name, parameter and delay, as the metadata records them (JSON).
    pub fn to_json(&self) -> String {
        let key = DeploymentConfig {
            trigger: self.kind,
            ..Default::default()
        }
        .kind_key();
        serde_json::json!({ "trigger": self.kind.as_str(), key: self.value, "delay_s": self.delay_s }).to_string()
    }
}

impl DeploymentConfig {
    /// The threshold key its trigger reads.
    pub fn kind_key(&self) -> &'static str {
        match self.trigger {
            TriggerKind::PressureAltitude | TriggerKind::Altitude => "altitude_m",
            TriggerKind::Time => "time_after_entry_s",
            TriggerKind::Mach => "mach",
            TriggerKind::DynamicPressure => "qbar_pa",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cond(t_s: f64, altitude_m: f64, mach: f64, qbar_pa: f64) -> TriggerCondition {
        TriggerCondition {
            t_s,
            altitude_m,
            pressure_pa: atmosphere::pressure_pa(altitude_m).unwrap(),
            mach,
            qbar_pa,
        }
    }

    #[test]
    fn pressure_switch_fires_at_the_switch_pressure() {
        let t = DeploymentTrigger::paper();
        let p = atmosphere::pressure_pa(DEPLOYMENT_ALTITUDE_M).unwrap();
        let c = |pressure_pa| TriggerCondition {
            t_s: 0.0,
            altitude_m: 0.0,
            pressure_pa,
            mach: 0.4,
            qbar_pa: 1e4,
        };
        assert!(t.residual(&c(0.99 * p)) < 0.0);
        assert_eq!(t.residual(&c(p)), 0.0);
        assert!(t.residual(&c(1.01 * p)) > 0.0);
        assert!((p - 57_180.0).abs() < 100.0, "USSA-1976 at 4572 m: {p}"); // 15 000 ft: 57.18 kPa (standard altimetry tables)
    }

    #[test]
    fn a_below_trigger_fires_only_after_being_above() {
        let w = TriggerWatch::new(DeploymentTrigger::QbarBelow { qbar_pa: 1000.0 });
        // entry: qbar low, not armed
        assert_eq!(w.observe(&cond(0.0, 90e3, 6.0, 5.0)), f64::NEG_INFINITY);
        assert!(w.observe(&cond(1.0, 60e3, 6.0, 500.0)) < 0.0); // still below, not armed
        assert!(w.observe(&cond(2.0, 30e3, 4.0, 2e4)) < 0.0); // above: armed
        assert_eq!(w.observe(&cond(3.0, 10e3, 0.5, 1000.0)), 0.0); // back at the threshold: fires
        let m = TriggerWatch::new(DeploymentTrigger::MachBelow { mach: 0.8 });
        assert!(m.observe(&cond(0.0, 90e3, 6.0, 5.0)) < 0.0); // entry Mach above: armed at once
        assert!(m.observe(&cond(1.0, 5e3, 0.7, 5.0)) > 0.0);
        let a = TriggerWatch::new(DeploymentTrigger::Altitude { altitude_m: 3000.0 });
        assert!(a.observe(&cond(0.0, 3000.5, 0.3, 1.0)) < 0.0 && a.observe(&cond(0.0, 2999.5, 0.3, 1.0)) > 0.0);
    }

    fn section(toml_body: &str) -> Result<Deployment> {
        let text = format!("{}\n[deployment]\n{toml_body}\n", crate::config::PAPER_VEHICLE_TOML);
        Deployment::from_config(&VehicleConfig::from_toml(&text)?)
    }

    #[test]
    fn the_section_is_checked_and_names_the_key() {
        assert_eq!(section("").unwrap(), Deployment::paper());
        assert_eq!(
            Deployment::from_config(&VehicleConfig::paper()).unwrap(),
            Deployment::paper()
        );
        assert_eq!(
            section("trigger = \"pressure_altitude\"\naltitude_m = 4572.0").unwrap(),
            Deployment::paper()
        );
        let d = section("trigger = \"time\"\ntime_after_entry_s = 100.0\ndelay_s = 1.5").unwrap();
        assert_eq!(
            d.trigger,
            DeploymentTrigger::Time {
                t_s: VehicleConfig::paper().entry.time_s + 100.0
            }
        );
        assert_eq!(d.delay_s, 1.5);
        for (body, want) in [
            ("trigger = \"mach\"", "invalid deployment.mach: missing (allowed: a finite number in [0.01, 30] (required with trigger = \"mach\"))"),
            ("trigger = \"altitude\"", "invalid deployment.altitude_m: missing"),
            ("trigger = \"mach\"\nmach = 0.8\naltitude_m = 3000.0", "invalid deployment.altitude_m: 3000 m (allowed: no value with trigger = \"mach\" (it reads deployment.mach only))"),
            ("trigger = \"dynamic_pressure\"\nqbar_pa = 0.0", "invalid deployment.qbar_pa: 0 Pa (allowed: a finite number in [1, 1000000] Pa)"),
            ("delay_s = -1.0", "invalid deployment.delay_s: -1 s"),
            ("altitude_m = -10.0", "invalid deployment.altitude_m: -10 m"),
        ] {
            let e = section(body).unwrap_err().to_string();
            assert!(e.starts_with(want), "{body}: {e}");
        }
        let e = section("trigger = \"qbar\"").unwrap_err().to_string();
        assert!(
            e.contains("deployment.trigger") && e.contains("dynamic_pressure"),
            "{e}"
        );
    }

    #[test]
    fn the_trajectory_stops_below_the_trigger_or_at_the_ground() {
        assert_eq!(
            Deployment::paper().trajectory_stop_altitude_m(),
            DEPLOYMENT_ALTITUDE_M - TRAJECTORY_STOP_MARGIN_M
        );
        assert_eq!(
            section("trigger = \"altitude\"\naltitude_m = 8000.0")
                .unwrap()
                .trajectory_stop_altitude_m(),
            8000.0 - TRAJECTORY_STOP_MARGIN_M
        );
        assert_eq!(section("delay_s = 1.0").unwrap().trajectory_stop_altitude_m(), 0.0);
        assert_eq!(
            section("trigger = \"mach\"\nmach = 0.5")
                .unwrap()
                .trajectory_stop_altitude_m(),
            0.0
        );
        let j: serde_json::Value = serde_json::from_str(
            &section("trigger = \"mach\"\nmach = 0.5\ndelay_s = 2.0")
                .unwrap()
                .to_json(),
        )
        .unwrap();
        assert_eq!(j, serde_json::json!({"trigger": "mach", "mach": 0.5, "delay_s": 2.0}));
    }
}
