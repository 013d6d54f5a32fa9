//! The vehicle file's schema as data: every section and key with its type, unit,
//! default, allowed range and meaning, the segment kinds, the table keys and the
//! built-in tables. `docs/vehicle_file.md` and the commented template of
//! `reentry-mc vehicle --template` are generated from it (`scripts/make_vehicle_doc.py`,
//! `Vehicle.template()`), so the reference cannot drift from the code:
//!
//! - the keys, their types, defaults and meanings come from the serde types of
//!   `config` and `geometry` themselves (their doc comments, read by `schemars`): a key
//!   exists in the schema exactly when the parser accepts it;
//! - the unit and the allowed range of each key come from [`key_rule`], whose ranges are
//!   the entries of [`crate::limits`] that `Vehicle::new` checks (the test
//!   `documented_ranges_are_the_enforced_ones` probes every bound against the
//!   validation), and a test fails if a key has no rule or a rule no key.
//!
//! (The model behind the keys: docs/model.md, sections 1-7.)

use crate::config::{VehicleConfig, TABLE_FORMS, TABLE_KEYS};
use crate::limits::{self, Limit, Parameter};
use crate::tables::BUILTIN;
use serde::Serialize;
use serde_json::Value;

/// One key of the vehicle file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KeyDoc {
    /// The section (`mass`, ...; empty for a top-level key).
    pub section: String,
    /// The dotted key (`mass.mass_kg`; for a segment key `segments.<kind>.<key>`).
    pub key: String,
    /// `number`, `string`, `boolean`, `band` (a [start, end] pair of numbers), `table`
    /// or `segments`.
    pub kind: String,
    /// Unit (`-` for none).
    pub unit: String,
    /// Whether the file must give it.
    pub required: bool,
    /// The value used when the file omits it (JSON), if it has one.
    pub default: Option<Value>,
    /// What the omission means, when a key is optional without a plain default.
    pub when_omitted: Option<String>,
    /// The allowed values, in the words of the error messages.
    pub allowed: String,
    /// What it is.
    pub doc: String,
}

/// One section of the vehicle file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SectionDoc {
    /// Its name (`[mass]`).
    pub name: String,
    /// What it holds.
    pub doc: String,
}

/// One kind of geometry segment.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SegmentKindDoc {
    /// The `kind` value.
    pub kind: String,
    /// What it is and where it may stand.
    pub doc: String,
    /// Its keys (besides `kind`), keyed `segments.<kind>.<key>`.
    pub keys: Vec<KeyDoc>,
}

/// A table key: what its columns hold.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TableKeyDoc {
    /// The key (`aero.side_force_table`).
    pub key: String,
    /// The abscissa.
    pub x: String,
    /// Unit of the abscissa (`-` for none).
    pub x_unit: String,
    /// The ordinate.
    pub y: String,
    /// A column name for x in a table file (with its unit).
    pub x_column: String,
    /// A column name for y.
    pub y_column: String,
    /// A table of the roll angle, periodic over 360 deg.
    pub periodic: bool,
}

/// A built-in table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BuiltinDoc {
    /// Its name.
    pub name: String,
    /// The key it is made for.
    pub key: String,
    /// Its data file in `crates/reentry_core/data/`.
    pub file: String,
    /// The columns it reads.
    pub x_column: String,
    /// The columns it reads.
    pub y_column: String,
    /// Number of points.
    pub points: usize,
    /// Range of x, [first, last].
    pub x_range: [f64; 2],
    /// What it holds and its source.
    pub holds: String,
}

/// The whole schema.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VehicleSchema {
    /// The sections, in file order (the top-level keys first, as section "").
    pub sections: Vec<SectionDoc>,
    /// Every key, in file order.
    pub keys: Vec<KeyDoc>,
    /// The segment kinds.
    pub segment_kinds: Vec<SegmentKindDoc>,
    /// The table keys.
    pub table_keys: Vec<TableKeyDoc>,
    /// The built-in tables.
    pub builtin_tables: Vec<BuiltinDoc>,
    /// The forms a table may take, in words.
    pub table_forms: String,
}

/// The unit and the allowed values of a key, and the numeric bounds that the validation
/// enforces (for the test that probes them).
#[derive(Debug, Clone, PartialEq)]
pub struct KeyRule {
    /// Unit (`-` for none).
    pub unit: &'static str,
    /// The allowed values in words.
    pub allowed: String,
    /// What an omitted optional key means (when it has no plain default).
    pub when_omitted: Option<&'static str>,
    /// Inclusive bounds [low, high] checked by `Vehicle::new` on this key alone.
    pub range: Option<(f64, f64)>,
    /// Must be > 0 (checked by `Vehicle::new` on this key alone).
    pub positive: bool,
}

/// "a finite number > 0", as the validation's messages say it.
const POSITIVE: &str = "a finite number > 0";

fn words(unit: &'static str, allowed: impl Into<String>) -> KeyRule {
    KeyRule {
        unit,
        allowed: allowed.into(),
        when_omitted: None,
        range: None,
        positive: false,
    }
}
fn positive(unit: &'static str, extra: &str) -> KeyRule {
    KeyRule {
        positive: true,
        ..words(unit, format!("{POSITIVE}{extra}"))
    }
}
fn limit(l: &Limit) -> KeyRule {
    KeyRule {
        range: Some((l.low, l.high)),
        ..words(l.unit, l.allowed())
    }
}
fn parameter(p: &Parameter) -> KeyRule {
    KeyRule {
        range: Some((p.low, p.high)),
        ..words(p.unit, p.allowed())
    }
}

/// The allowed values of a [start, end] Mach band (as `check_band` in module `aero` says).
const BAND: &str = "[start, end] with 0 <= start <= end (Mach)";

/// The unit and allowed values of every key of the vehicle file (segment keys as
/// `segments.<kind>.<key>`); None for a key that has no rule (a test fails then).
pub fn key_rule(key: &str) -> Option<KeyRule> {
    let offset = format!(
        "a finite number; with the other offset component, the radial offset sqrt(dy_m^2 + dz_m^2) must be {} and less than the local body radius at the c.g.",
        limits::CG_OFFSET_M.allowed()
    );
    let table = |extra: &str| words("-", format!("a table: x strictly increasing, at least 2 points{extra}"));
    Some(match key {
        "name" => words("-", "any text"),
        "mass.mass_kg" => positive("kg", ""),
        "mass.ix_kg_m2" => positive("kg m^2", ", at most Iy + Iz = 2 Iy (a physical body) and at most m (d/2)^2 (the whole mass on the outer skin)"),
        "mass.iy_kg_m2" => positive("kg m^2", ", at most m (x_cg (l - x_cg) + (d/2)^2) (a mass inside the body); the 7-state model requires Iy = Iz"),
        "mass.iz_kg_m2" => KeyRule { when_omitted: Some("iy_kg_m2 (an axially symmetric inertia)"), ..positive("kg m^2", ", at most Ix + Iy") },
        "mass.ixy_kg_m2" | "mass.ixz_kg_m2" | "mass.iyz_kg_m2" => KeyRule {
            when_omitted: Some("0"),
            ..words("kg m^2", "a finite number; the tensor's principal moments must be positive and obey the triangle inequalities (6-DOF model only)")
        },
        "geometry.segments" => words("-", "at least one segment: a spherical_cap or a cone first, then frusta and cylinders"),
        "cg.x_m" => KeyRule {
            when_omitted: Some("the trim point at 90 deg (the planform centroid)"),
            ..words("m", "a finite number in [0, l] m, l the body length")
        },
        "cg.dy_m" | "cg.dz_m" => words("m", offset),
        "aero.clp" => parameter(&limits::CLP),
        "aero.cnr" => parameter(&limits::CNR),
        "aero.side_force_table" | "aero.cylinder_drag_table" => table("; Re > 0"),
        "aero.fairing_table" | "aero.roll_device_table" => table("; angles in [0, 360] deg, a point at 360 deg repeating the one at 0 deg"),
        "aero.crossflow_drag_table" | "aero.eta_table" | "aero.axial_force_nose_table" | "aero.axial_force_base_table" => table(""),
        "aero.side_force_fade_mach" | "aero.drag_crisis_fade_mach" | "aero.eta_fade_mach" => words("-", BAND),
        "aero.roll_device" => words("-", "true or false"),
        "entry.altitude_m" => limit(&limits::ENTRY_ALTITUDE_M),
        "entry.speed_m_s" => limit(&limits::ENTRY_SPEED_M_S),
        "entry.flight_path_deg" => parameter(&limits::FLIGHT_PATH_DEG),
        "entry.time_s" => words("s", "a finite number"),
        "initial.p_dps" => parameter(&limits::P0_DPS),
        "initial.q_dps" => parameter(&limits::Q0_DPS),
        "initial.r_dps" => parameter(&limits::R0_DPS),
        "initial.phi_deg" => parameter(&limits::PHI0_DEG),
        "initial.theta_deg" => parameter(&limits::THETA0_DEG),
        "initial.psi_deg" => parameter(&limits::PSI0_DEG),
        "initial.phib_deg" => parameter(&limits::PHIB0_DEG),
        "parachute.cds_m2" => parameter(&limits::PARACHUTE_CDS_M2),
        "parachute.d0_m" => limit(&limits::PARACHUTE_D0_M),
        "parachute.cx" => parameter(&limits::PARACHUTE_CX),
        "parachute.x1" => parameter(&limits::PARACHUTE_X1),
        "parachute.fill_constant" => parameter(&limits::PARACHUTE_FILL_CONSTANT),
        "deployment.trigger" => KeyRule {
            when_omitted: Some("\"pressure_altitude\" (the paper's pressure switch)"),
            ..words("-", "one of \"pressure_altitude\", \"altitude\", \"time\", \"mach\", \"dynamic_pressure\"")
        },
        "deployment.altitude_m" => KeyRule {
            when_omitted: Some("4572 m (15 kft) with trigger \"pressure_altitude\"; required with \"altitude\"; refused with another trigger"),
            ..limit(&limits::TRIGGER_ALTITUDE_M)
        },
        "deployment.time_after_entry_s" => KeyRule { when_omitted: Some("required with trigger \"time\"; refused with another trigger"), ..limit(&limits::TRIGGER_TIME_AFTER_ENTRY_S) },
        "deployment.mach" => KeyRule { when_omitted: Some("required with trigger \"mach\"; refused with another trigger"), ..limit(&limits::TRIGGER_MACH) },
        "deployment.qbar_pa" => KeyRule { when_omitted: Some("required with trigger \"dynamic_pressure\"; refused with another trigger"), ..limit(&limits::TRIGGER_QBAR_PA) },
        "deployment.delay_s" => limit(&limits::DEPLOYMENT_DELAY_S),
        "integration.dt_s" => KeyRule { when_omitted: Some("the engine's default attitude step (0.05 s)"), ..limit(&limits::DT_S) },
        "integration.trajectory_dt_s" => KeyRule { when_omitted: Some("the engine's default node spacing (0.2 s)"), ..limit(&limits::TRAJECTORY_DT_S) },
        "integration.descent_long_step_below_r_dps" => KeyRule { when_omitted: Some("no long steps in the descent (dt_s throughout)"), ..limit(&limits::DESCENT_LONG_STEP_BELOW_R_DPS) },
        "coefficients.file" => words(
            "-",
            "a CSV file (relative to the vehicle file's folder) with columns alpha_deg, mach, ca, cn, cm (and optionally cmq), one row per point of a rectangular grid, alpha_deg covering 0 to 180",
        ),
        "coefficients.x_ref_m" => words("m", "a finite number (m from the nose)"),
        "coefficients.mach_outside" => KeyRule { when_omitted: Some("\"error\""), ..words("-", "\"error\" or \"clamp\"") },
        "trajectory.file" => words(
            "-",
            "a CSV file (relative to the vehicle file's folder) with columns t_s, altitude_m, speed_m_s, flight_path_deg (and optionally density_kg_m3, pressure_pa, temperature_k, viscosity_pa_s, speed_of_sound_m_s), at least 2 rows, every row with the header's fields, t_s strictly increasing, flight_path_deg in [-90, 0] (a descent); its first row is the entry interface (leave [entry] out)",
        ),
        "segments.spherical_cap.radius_m" => positive("m", ""),
        "segments.spherical_cap.length_m" => positive("m", ", at most radius_m"),
        "segments.cone.length_m" | "segments.cone.diameter_m" | "segments.frustum.length_m" | "segments.frustum.diameter_m" | "segments.cylinder.length_m" => {
            positive("m", "")
        }
        _ => return None,
    })
}

/// The schemars schema of the vehicle file, as JSON.
fn raw_schema() -> Value {
    schemars::schema_for!(VehicleConfig).to_value()
}

/// `v` with a `$ref` into the definitions followed (also through the `anyOf [ref, null]`
/// of an optional section), and the definition's name.
fn deref<'a>(defs: &'a Value, v: &'a Value) -> (&'a Value, Option<&'a str>) {
    let target = match v.get("anyOf").and_then(Value::as_array) {
        Some(alts) => alts.iter().find(|a| a.get("$ref").is_some()).unwrap_or(v),
        None => v,
    };
    match target
        .get("$ref")
        .and_then(Value::as_str)
        .and_then(|r| r.rsplit('/').next())
    {
        Some(name) => (&defs[name], Some(name)),
        None => (v, None),
    }
}

/// The description of a schema node (joined onto one line).
fn describe(v: &Value) -> String {
    v.get("description")
        .and_then(Value::as_str)
        .unwrap_or("")
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

/// The kind of a property's schema.
fn kind_of(defs: &Value, prop: &Value) -> &'static str {
    let (t, name) = deref(defs, prop);
    if name == Some("TableSource") {
        return "table";
    }
    // a unit enum (a choice of names, each documented): a string
    let is_name = |x: &Value| {
        x.get("const").is_some_and(Value::is_string)
            || x.get("enum")
                .and_then(Value::as_array)
                .is_some_and(|e| e.iter().all(Value::is_string))
    };
    if t.get("oneOf")
        .and_then(Value::as_array)
        .is_some_and(|alts| alts.iter().all(is_name))
    {
        return "string";
    }
    let ty = match t.get("type") {
        Some(Value::String(s)) => s.as_str(),
        Some(Value::Array(a)) => a.iter().filter_map(Value::as_str).find(|s| *s != "null").unwrap_or(""),
        _ => "",
    };
    match ty {
        "number" | "integer" => "number",
        "boolean" => "boolean",
        "string" => "string",
        "array" => {
            let (items, item_name) = deref(defs, &t["items"]);
            if item_name == Some("SegmentConfig") {
                "segments"
            } else if items.get("type").and_then(Value::as_str) == Some("number") {
                "band"
            } else {
                "array"
            }
        }
        _ => "object",
    }
}

/// The keys of one object schema, dotted with `prefix`.
fn object_keys(defs: &Value, obj: &Value, section: &str, prefix: &str, skip: &[&str]) -> Vec<KeyDoc> {
    let required: Vec<&str> = obj
        .get("required")
        .and_then(Value::as_array)
        .map(|a| a.iter().filter_map(Value::as_str).collect())
        .unwrap_or_default();
    let Some(props) = obj.get("properties").and_then(Value::as_object) else {
        return Vec::new();
    };
    props
        .iter()
        .filter(|(k, _)| !skip.contains(&k.as_str()))
        .map(|(k, p)| {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            let rule = key_rule(&key);
            KeyDoc {
                section: section.to_string(),
                kind: kind_of(defs, p).to_string(),
                unit: rule.as_ref().map_or("?", |r| r.unit).to_string(),
                required: required.contains(&k.as_str()),
                default: p.get("default").cloned(),
                when_omitted: rule.as_ref().and_then(|r| r.when_omitted).map(str::to_string),
                allowed: rule.as_ref().map_or_else(|| "?".to_string(), |r| r.allowed.clone()),
                doc: describe(p),
                key,
            }
        })
        .collect()
}

/// The schema of the vehicle file (see the module documentation).
pub fn vehicle_schema() -> VehicleSchema {
    let root = raw_schema();
    let defs = &root["$defs"];
    let mut sections = vec![SectionDoc {
        name: String::new(),
        doc: "top-level keys, before the first section".into(),
    }];
    let mut keys = Vec::new();
    let top: Vec<KeyDoc> = object_keys(defs, &root, "", "", &[]);
    for k in top {
        if k.kind == "object" {
            let (obj, _) = deref(defs, &root["properties"][&k.key]);
            let doc = match describe(obj) {
                d if d.is_empty() => k.doc.clone(),
                d => d,
            };
            sections.push(SectionDoc {
                name: k.key.clone(),
                doc,
            });
            keys.extend(object_keys(defs, obj, &k.key, &k.key, &[]));
        } else {
            keys.push(k);
        }
    }
    let segment_kinds = defs["SegmentConfig"]["oneOf"]
        .as_array()
        .map(|variants| {
            variants
                .iter()
                .map(|v| {
                    let kind = v["properties"]["kind"]["const"].as_str().unwrap_or("").to_string();
                    let prefix = format!("segments.{kind}");
                    SegmentKindDoc {
                        keys: object_keys(defs, v, "geometry", &prefix, &["kind"]),
                        doc: describe(v),
                        kind,
                    }
                })
                .collect()
        })
        .unwrap_or_default();
    let table_keys = TABLE_KEYS
        .iter()
        .map(|t| TableKeyDoc {
            key: t.key.into(),
            x: t.x.into(),
            x_unit: t.x_unit.into(),
            y: t.y.into(),
            x_column: t.x_column.into(),
            y_column: t.y_column.into(),
            periodic: t.periodic,
        })
        .collect();
    let builtin_tables = BUILTIN
        .iter()
        .map(|b| {
            let t = crate::tables::builtin_table(b.name)
                .expect("every built-in table reads (test every_builtin_table_reads_and_is_made_for_a_table_key)");
            BuiltinDoc {
                name: b.name.into(),
                key: b.key.into(),
                file: b.file.into(),
                x_column: b.x_column.into(),
                y_column: b.y_column.into(),
                points: t.x.len(),
                x_range: [t.x[0], t.x[t.x.len() - 1]],
                holds: b.holds.into(),
            }
        })
        .collect();
    VehicleSchema {
        sections,
        keys,
        segment_kinds,
        table_keys,
        builtin_tables,
        table_forms: TABLE_FORMS.into(),
    }
}

/// [`vehicle_schema`] as a JSON document.
pub fn vehicle_schema_json() -> String {
    serde_json::to_string(&vehicle_schema()).expect("the schema serializes")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::Vehicle;

    fn all_keys(s: &VehicleSchema) -> Vec<KeyDoc> {
        s.keys
            .iter()
            .cloned()
            .chain(s.segment_kinds.iter().flat_map(|k| k.keys.clone()))
            .collect()
    }

    #[test]
    fn every_key_has_a_rule_a_unit_and_a_meaning() {
        let s = vehicle_schema();
        let keys = all_keys(&s);
        assert!(keys.len() > 30, "{}", keys.len());
        for k in &keys {
            assert!(
                key_rule(&k.key).is_some(),
                "key {} has no rule in schema::key_rule: add its unit and allowed range there",
                k.key
            );
            assert!(!k.doc.is_empty(), "key {} has no doc comment in its serde type", k.key);
            assert!(
                !["object", "array"].contains(&k.kind.as_str()),
                "key {}: kind {}",
                k.key,
                k.kind
            );
        }
        assert_eq!(
            s.segment_kinds.iter().map(|k| k.kind.as_str()).collect::<Vec<_>>(),
            vec!["spherical_cap", "cone", "frustum", "cylinder"]
        );
        let sections: Vec<&str> = s.sections.iter().map(|k| k.name.as_str()).collect();
        assert_eq!(
            sections[..7],
            ["", "mass", "geometry", "cg", "aero", "entry", "initial"],
            "the sections in file order"
        );
        // optional keys: the defaulted tables and cg.x_m (a later section may add its own)
        let optional: Vec<&str> = keys.iter().filter(|k| !k.required).map(|k| k.key.as_str()).collect();
        for k in [
            "cg.x_m",
            "aero.crossflow_drag_table",
            "aero.cylinder_drag_table",
            "aero.eta_table",
            "aero.axial_force_nose_table",
            "aero.axial_force_base_table",
        ] {
            assert!(optional.contains(&k), "{k} is optional");
        }
        for k in [
            "mass.mass_kg",
            "aero.side_force_table",
            "entry.time_s",
            "initial.theta_deg",
        ] {
            assert!(!optional.contains(&k), "{k} is required");
        }
        assert_eq!(
            keys.iter().find(|k| k.key == "aero.eta_table").unwrap().default,
            Some(Value::from("eta_vs_fineness"))
        );
    }

    #[test]
    fn every_rule_has_a_key() {
        // the rules' key list, as the match in key_rule spells it
        let text = include_str!("schema.rs");
        let start = text.find("pub fn key_rule").unwrap();
        let body = &text[start..text[start..].find("_ => return None").unwrap() + start];
        let keys: Vec<String> = all_keys(&vehicle_schema()).into_iter().map(|k| k.key).collect();
        for piece in body.split('"').skip(1).step_by(2) {
            let is_key = piece.chars().all(|c| c.is_ascii_lowercase() || c == '_' || c == '.')
                && (piece.contains('.') || piece == "name");
            if is_key && !piece.starts_with('.') {
                assert!(
                    keys.iter().any(|k| k == piece),
                    "key_rule has a rule for {piece}, which the vehicle file does not have"
                );
            }
        }
    }

    #[test]
    fn units_follow_the_key_names() {
        for k in all_keys(&vehicle_schema()) {
            let name = k.key.rsplit('.').next().unwrap();
            let want = [
                ("_kg_m2", "kg m^2"),
                ("_m2", "m^2"),
                ("_pa", "Pa"),
                ("_kg", "kg"),
                ("_m_s", "m/s"),
                ("_dps", "deg/s"),
                ("_deg", "deg"),
                ("_m", "m"),
                ("_s", "s"),
            ]
            .iter()
            .find(|(suffix, _)| name.ends_with(suffix))
            .map_or("-", |(_, u)| *u);
            assert_eq!(k.unit, want, "{}: unit {} but its name says {}", k.key, k.unit, want);
        }
    }

    /// The paper configuration with `key` (dotted, a section key) set to `value`; an
    /// optional section the paper vehicle lacks gets valid values first (a ringslot-like
    /// drogue for `[parachute]`, within every documented range).
    fn with(key: &str, value: f64) -> VehicleConfig {
        let mut v = serde_json::to_value(VehicleConfig::paper()).unwrap();
        let (section, name) = key.split_once('.').unwrap();
        if section == "parachute" && v.get("parachute").is_none() {
            v["parachute"] =
                serde_json::json!({"cds_m2": 5.0, "d0_m": 3.0, "cx": 1.05, "x1": 0.9, "fill_constant": 14.0});
        }
        if section == "deployment" {
            // the trigger that reads the key
            let trigger = match name {
                "altitude_m" => "altitude",
                "time_after_entry_s" => "time",
                "mach" => "mach",
                "qbar_pa" => "dynamic_pressure",
                _ => "pressure_altitude",
            };
            v["deployment"] = serde_json::json!({ "trigger": trigger });
        }
        v[section][name] = Value::from(value);
        serde_json::from_value(v).unwrap()
    }

    #[test]
    fn documented_ranges_are_the_enforced_ones() {
        let mut probed = 0;
        for k in vehicle_schema().keys {
            let Some(rule) = key_rule(&k.key) else { continue };
            let refused = |value: f64| match Vehicle::new(with(&k.key, value)) {
                Ok(_) => false,
                Err(e) => {
                    assert!(
                        e.to_string().contains(&k.key),
                        "{} = {value}: the error does not name the key: {e}",
                        k.key
                    );
                    true
                }
            };
            if let Some((lo, hi)) = rule.range {
                let step = |b: f64| 1e-6 * b.abs().max(1.0);
                assert!(
                    refused(lo - step(lo)),
                    "{} = {} (below the documented {lo}) is accepted",
                    k.key,
                    lo - step(lo)
                );
                assert!(
                    refused(hi + step(hi)),
                    "{} = {} (above the documented {hi}) is accepted",
                    k.key,
                    hi + step(hi)
                );
                assert!(
                    !refused(lo) && !refused(hi),
                    "{}: a documented bound ({lo} or {hi}) is refused",
                    k.key
                );
                probed += 1;
            }
            if rule.positive {
                assert!(refused(0.0) && refused(-1.0), "{}: 0 is accepted", k.key);
                probed += 1;
            }
        }
        assert!(
            probed >= 15,
            "every range and positivity rule of a section key is probed ({probed})"
        );
        // the rules that involve two keys
        let mut c = VehicleConfig::paper();
        c.mass.ix_kg_m2 = 2.0 * c.mass.iy_kg_m2 * (1.0 + 1e-9);
        assert!(Vehicle::new(c).unwrap_err().to_string().contains("mass.ix_kg_m2"));
        let hi = limits::CG_OFFSET_M.high;
        for (dy, dz, ok) in [
            (hi, 0.0, true),
            (0.0, -hi, true),
            (hi * (1.0 + 1e-9), 0.0, false),
            (0.6 * hi, 0.9 * hi, false),
        ] {
            let mut c = VehicleConfig::paper();
            (c.cg.dy_m, c.cg.dz_m) = (dy, dz);
            assert_eq!(Vehicle::new(c).is_ok(), ok, "offset ({dy}, {dz})");
        }
        let len = Vehicle::paper().body.length_m;
        for (x, ok) in [
            (0.0, false),
            (1.5, true),
            (len, true),
            (len * 1.01, false),
            (-0.1, false),
        ] {
            // at the tip the local radius is 0: the 0.36 cm offset lies outside the body
            let mut c = VehicleConfig::paper();
            c.cg.x_m = Some(x);
            // an Iy that a mass with its c.g. at either end can have (m (x_cg (l - x_cg) + (d/2)^2))
            c.mass.iy_kg_m2 = 200.0;
            assert_eq!(Vehicle::new(c).is_ok(), ok, "cg.x_m = {x}");
        }
    }

    #[test]
    fn the_schema_is_json() {
        let v: Value = serde_json::from_str(&vehicle_schema_json()).unwrap();
        assert!(v["keys"]
            .as_array()
            .unwrap()
            .iter()
            .any(|k| k["key"] == "entry.flight_path_deg" && k["unit"] == "deg"));
        assert_eq!(v["builtin_tables"].as_array().unwrap().len(), BUILTIN.len());
    }
}
