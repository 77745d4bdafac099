//! User-defined plants from TOML: a preset by name or a full parameter table for the
//! machine and for the pile, validated once here into `PlantParams`.
//!
//! ```toml
//! machine = "st14"                 # or a full [machine_params] table
//! pile = "drift165_granite"        # or a full [pile_params] table
//! dt_s = 0.002                     # optional (default: see `default_dt`)
//! free_air_steps = 4               # optional (default 1: see `PlantParams::free_air_steps`)
//! pressure_solve = "newton"        # optional: "bracketed" (default) or "newton" (`PressureSolve`)
//! math = "portable"                # optional: "platform" (default) or "portable" (`MathLib`)
//! pile_model = "rocks"             # optional: "reduced" (default), "rocks" or "multiscale"
//! [rocks]                          # optional: how the rock pile is built (`RockParams`)
//! families = 1
//! [multiscale]                     # optional: the multiscale pile's split (`MultiscaleParams`)
//! layer_sizes = 2
//! [initial]                        # optional
//! lip_to_toe_m = 1.0
//! boom_extension_m = 0.2
//! bucket_extension_m = 0.2
//! ```
//! A preset name with a `[machine_params]` or `[pile_params]` table beside it takes
//! the table's fields over the preset's, nested tables field by field (`[pile_params]
//! settled_probability = 0.9`, `[pile_params.floor] roughness_sd_m = 0.01`).
//! `loader-gym preset NAME` prints a preset as a full table to start from.

use serde::{Deserialize, Serialize};

use crate::error::{ConfigError, ParamError};
use crate::machine_presets::{MACHINE_PRESETS, machine_preset};
use crate::math::MathLib;
use crate::pile::{PILE_PRESETS, PileModel, pile_preset};
use crate::plant_params::{InitialParams, PlantParams};
use crate::supply::PressureSolve;

/// The TOML form of a plant.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantConfig {
    /// Machine preset name.
    pub machine: Option<String>,
    /// Machine parameters: a full table instead of a preset, or, beside a preset
    /// name, the fields that replace the preset's.
    pub machine_params: Option<toml::Table>,
    /// Pile preset name.
    pub pile: Option<String>,
    /// Pile parameters: a full table instead of a preset, or, beside a preset name,
    /// the fields that replace the preset's.
    pub pile_params: Option<toml::Table>,
    /// Start of each episode; defaults from `PlantParams::new`.
    pub initial: Option<InitialParams>,
    /// Physics step [s]; default `default_dt` of the machine.
    pub dt_s: Option<f64>,
    /// Physics steps integrated as one while nothing touches the bucket [-]; default 1.
    pub free_air_steps: Option<usize>,
    /// How the supply finds its pressure: "bracketed" (default) or "newton".
    pub pressure_solve: Option<String>,
    /// Whose transcendental functions: "platform" (default) or "portable".
    pub math: Option<String>,
    /// Pile model: "reduced" (default), "rocks" (rigid fragments in rapier3d) or
    /// "multiscale" (a continuum with rigid fragments).
    pub pile_model: Option<String>,
    /// Rock-pile building and stepping: the fields given here replace those of
    /// `RockParams::for_bucket` of the machine; the rest keep the machine's defaults.
    pub rocks: Option<toml::Table>,
    /// Multiscale-pile parameters: the fields given here replace the defaults.
    pub multiscale: Option<toml::Table>,
}

fn one_of<T: Serialize + serde::de::DeserializeOwned>(
    kind: &'static str,
    name: Option<&str>,
    params: Option<toml::Table>,
    lookup: fn(&str) -> Option<T>,
    allowed: &[&str],
) -> Result<T, ConfigError> {
    let table = format!("{kind}_params");
    match (name, params) {
        (Some(n), fields) => {
            let preset = lookup(n).ok_or_else(|| ConfigError::UnknownPreset { kind, name: n.to_string(), allowed: allowed.join(", ") })?;
            match fields {
                Some(f) => overlay(&table, &preset, f),
                None => Ok(preset),
            }
        }
        (None, Some(p)) => toml::Value::Table(p).try_into().map_err(|e: toml::de::Error| {
            ParamError {
                field: table.clone(),
                value: e.message().trim().to_string(),
                allowed: format!("a full table (`loader-gym preset NAME` prints one), or `{kind} = \"NAME\"` beside the fields to change"),
            }
            .into()
        }),
        (None, None) => Err(ParamError {
            field: kind.to_string(),
            value: "missing".into(),
            allowed: format!("a preset name ({}) or a `[{table}]` table", allowed.join(", ")),
        }
        .into()),
    }
}

impl PlantConfig {
    /// Parses TOML text.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        Ok(toml::from_str(text)?)
    }

    /// Resolves presets and defaults, and validates.
    pub fn into_params(self) -> Result<PlantParams, ConfigError> {
        let machine = one_of("machine", self.machine.as_deref(), self.machine_params, machine_preset, &MACHINE_PRESETS)?;
        let pile = one_of("pile", self.pile.as_deref(), self.pile_params, pile_preset, &PILE_PRESETS)?;
        let mut params = PlantParams::new(machine, pile);
        if let Some(initial) = self.initial {
            params.initial = initial;
        }
        if let Some(dt) = self.dt_s {
            params.dt_s = dt;
        }
        if let Some(k) = self.free_air_steps {
            params.free_air_steps = k;
        }
        if let Some(name) = self.pressure_solve.as_deref() {
            params.pressure_solve = by_name("pressure_solve", name, PressureSolve::from_name, &PressureSolve::NAMES)?;
        }
        if let Some(name) = self.math.as_deref() {
            params.math = by_name("math", name, MathLib::from_name, &MathLib::NAMES)?;
        }
        if let Some(name) = self.pile_model.as_deref() {
            params.pile_model = by_name("pile_model", name, PileModel::from_name, &PileModel::NAMES)?;
        }
        if let Some(fields) = self.rocks {
            params.rocks = overlay("rocks", &params.rocks, fields)?;
        }
        if let Some(fields) = self.multiscale {
            params.multiscale = overlay("multiscale", &params.multiscale, fields)?;
        }
        params.validate()?;
        Ok(params)
    }
}

/// The choice `field` names by `name`; an unknown name is an error listing `names`.
fn by_name<T>(field: &str, name: &str, from_name: fn(&str) -> Option<T>, names: &[&str]) -> Result<T, ParamError> {
    from_name(name).ok_or_else(|| ParamError { field: field.into(), value: format!("{name:?}"), allowed: names.join(", ") })
}

/// `base` with the fields of `fields` replaced, nested tables field by field; an
/// unknown field or a value of the wrong type is an error naming `<table>.<field>`.
fn overlay<T: Serialize + serde::de::DeserializeOwned>(name: &str, base: &T, fields: toml::Table) -> Result<T, ConfigError> {
    let base_table = toml::Table::try_from(base).expect("parameters serialise to a table");
    let mut table = base_table.clone();
    let keys: Vec<String> = fields.keys().cloned().collect();
    merge(name, &mut table, fields)?;
    table.clone().try_into().map_err(|e: toml::de::Error| {
        // A value of the right type the field still refuses (an unknown variant, an
        // optional table given in part): name the first field that alone fails.
        let key = keys.iter().find(|k| {
            let mut one = base_table.clone();
            one.insert((*k).clone(), table[k.as_str()].clone());
            one.try_into::<T>().is_err()
        });
        let key = key.cloned().unwrap_or_default();
        let value = table.get(&key).map(ToString::to_string).unwrap_or_default();
        // serde says "unknown variant `x`, expected `a` or `b`": keep what it expected.
        let message = e.message().trim();
        let allowed = message.split_once(", expected ").map_or(message, |(_, expected)| expected).to_string();
        ParamError { field: format!("{name}.{key}"), value, allowed }.into()
    })
}

/// Writes `fields` into `table`: a table into a table field by field, any other value
/// in place of one of the same type. A field `table` does not hold (an optional one
/// left out when unset, or an unknown one) goes in as it is: the type's
/// deserialiser then accepts it or names what it expected.
fn merge(path: &str, table: &mut toml::Table, fields: toml::Table) -> Result<(), ConfigError> {
    for (key, value) in fields {
        let here = format!("{path}.{key}");
        let Some(slot) = table.get_mut(&key) else {
            table.insert(key, value);
            continue;
        };
        let expected = slot.type_str();
        match (slot, value) {
            (toml::Value::Table(inner), toml::Value::Table(v)) => merge(&here, inner, v)?,
            (slot, value) => {
                if value.type_str() != expected && !(expected == "float" && value.is_integer()) {
                    return Err(ParamError { field: here, value: value.to_string(), allowed: format!("a {expected}") }.into());
                }
                *slot = match value {
                    toml::Value::Integer(i) if expected == "float" => toml::Value::Float(i as f64),
                    v => v,
                };
            }
        }
    }
    Ok(())
}

/// Reads, resolves and validates a plant TOML file.
pub fn load_plant_params(path: &std::path::Path) -> Result<PlantParams, ConfigError> {
    let text = crate::text_file::read_text_file(path, crate::text_file::CONFIG_FILE_LIMIT_BYTES)?;
    PlantConfig::from_toml_str(&text)?.into_params()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::machine::MachineParams;
    use crate::pile::{PileParams, RockParams};

    #[test]
    fn presets_by_name_resolve() {
        let p = PlantConfig::from_toml_str("machine = \"st14\"\npile = \"drift165_granite\"\n").unwrap().into_params().unwrap();
        assert_eq!(p.machine.name, "st14");
    }

    #[test]
    fn a_full_table_round_trips_and_a_bad_value_names_its_field() {
        let mut m = machine_preset("r520s").unwrap();
        let table = |m: &MachineParams| Some(toml::Table::try_from(m).unwrap());
        let cfg = PlantConfig { machine_params: table(&m), pile: Some("queens_limestone".into()), ..Default::default() };
        let text = toml::to_string(&cfg).unwrap();
        let back = PlantConfig::from_toml_str(&text).unwrap();
        assert_eq!(back, cfg);
        assert_eq!(back.into_params().unwrap().machine, m);
        m.boom_cylinder.bore_m = -0.1;
        let cfg = PlantConfig { machine_params: table(&m), pile: Some("queens_limestone".into()), ..Default::default() };
        let err = cfg.into_params().unwrap_err().to_string();
        assert!(err.contains("machine.boom_cylinder.bore_m") && err.contains("(0, 1]"), "{err}");
    }

    #[test]
    fn a_preset_name_beside_a_table_takes_the_tables_fields_and_keeps_the_rest() {
        let base = "machine = \"r520s\"\npile = \"queens_limestone\"\n";
        let preset = pile_preset("queens_limestone").unwrap();
        let text = format!("{base}[pile_params]\nsettled_probability = 0.9\n[pile_params.floor]\nroughness_sd_m = 0.01\n");
        let p = PlantConfig::from_toml_str(&text).unwrap().into_params().unwrap();
        assert_eq!(p.pile.settled_probability, 0.9);
        assert_eq!(p.pile.floor.roughness_sd_m, 0.01);
        assert_eq!(p.pile.floor.tyre_friction_peak, preset.floor.tyre_friction_peak);
        assert_eq!(PileParams { settled_probability: 0.9, floor: p.pile.floor.clone(), ..preset.clone() }, p.pile);
        // An optional field the preset leaves unset, a nested machine field.
        let text = format!("{base}[pile_params]\nintake = \"sweep\"\n[machine_params.boom_cylinder]\nbore_m = 0.09\n");
        let p = PlantConfig::from_toml_str(&text).unwrap().into_params().unwrap();
        assert_eq!(p.pile.intake, crate::pile::Intake::Sweep);
        assert_eq!(p.machine.boom_cylinder.bore_m, 0.09);
        // Unknown fields, wrong types and bad values name their field.
        let bad = |extra: &str| PlantConfig::from_toml_str(&format!("{base}{extra}")).unwrap().into_params().unwrap_err().to_string();
        let err = bad("[pile_params]\nsettled_probabilty = 0.9\n");
        assert!(err.contains("pile_params.settled_probabilty") && err.contains("settled_probability"), "{err}");
        let err = bad("[pile_params.floor]\nroughness_sd_m = \"rough\"\n");
        assert!(err.contains("pile_params.floor.roughness_sd_m") && err.contains("a float"), "{err}");
        let err = bad("[pile_params]\nsettled_probability = 1.5\n");
        assert!(err.contains("pile.settled_probability") && err.contains("[0, 1]"), "{err}");
        // A table alone must be whole, and says how to give only some fields.
        let err = PlantConfig::from_toml_str("machine = \"r520s\"\n[pile_params]\nsettled_probability = 0.9\n")
            .unwrap()
            .into_params()
            .unwrap_err()
            .to_string();
        assert!(err.contains("pile_params") && err.contains("missing field") && err.contains("pile = \"NAME\""), "{err}");
    }

    #[test]
    fn unknown_preset_and_unknown_field_are_errors() {
        let err = PlantConfig::from_toml_str("machine = \"cat950\"\npile = \"drift165_granite\"\n")
            .unwrap()
            .into_params()
            .unwrap_err()
            .to_string();
        assert!(err.contains("cat950") && err.contains("r520s, st14"), "{err}");
        let err = PlantConfig::from_toml_str("machine = \"st14\"\npile = \"drift165_granite\"\nbogus = 1\n").unwrap_err().to_string();
        assert!(err.contains("bogus"), "{err}");
    }

    #[test]
    fn the_pile_model_is_chosen_by_name_and_its_parameters_are_checked() {
        let base = "machine = \"st14\"\npile = \"drift165_granite\"\n";
        let p =
            PlantConfig::from_toml_str(&format!("{base}pile_model = \"rocks\"\n[rocks]\nfamilies = 1\n")).unwrap().into_params().unwrap();
        assert_eq!(p.pile_model, PileModel::Rocks);
        assert_eq!(p.rocks.families, 1);
        let err = PlantConfig::from_toml_str(&format!("{base}pile_model = \"sand\"\n")).unwrap().into_params().unwrap_err().to_string();
        assert!(err.contains("pile_model") && err.contains("reduced, rocks, multiscale"), "{err}");
        let err = PlantConfig::from_toml_str(&format!("{base}pile_model = \"rocks\"\n[rocks]\nsubsteps = 0\n"))
            .unwrap()
            .into_params()
            .unwrap_err()
            .to_string();
        assert!(err.contains("rocks.substeps") && err.contains("[1, 16]"), "{err}");
        let err = PlantConfig::from_toml_str(&format!("{base}[rocks]\nsubstep = 1\n")).unwrap().into_params().unwrap_err().to_string();
        assert!(err.contains("rocks.substep") && err.contains("substeps"), "{err}");
        let err = PlantConfig::from_toml_str(&format!("{base}[rocks]\nsleep = 1\n")).unwrap().into_params().unwrap_err().to_string();
        assert!(err.contains("rocks.sleep") && err.contains("boolean"), "{err}");
    }

    #[test]
    fn the_pressure_solve_is_chosen_by_name_and_defaults_to_bracketed() {
        let base = "machine = \"r520s\"\npile = \"queens_limestone\"\n";
        assert_eq!(PlantConfig::from_toml_str(base).unwrap().into_params().unwrap().pressure_solve, PressureSolve::Bracketed);
        let p = PlantConfig::from_toml_str(&format!("{base}pressure_solve = \"newton\"\n")).unwrap().into_params().unwrap();
        assert_eq!(p.pressure_solve, PressureSolve::Newton);
        let err =
            PlantConfig::from_toml_str(&format!("{base}pressure_solve = \"secant\"\n")).unwrap().into_params().unwrap_err().to_string();
        assert!(err.contains("pressure_solve") && err.contains("\"secant\"") && err.contains("bracketed, newton"), "{err}");
        let p = PlantConfig::from_toml_str(&format!("{base}math = \"portable\"\n")).unwrap().into_params().unwrap();
        assert_eq!(p.math, MathLib::Portable);
        let err = PlantConfig::from_toml_str(&format!("{base}math = \"fast\"\n")).unwrap().into_params().unwrap_err().to_string();
        assert!(err.contains("math") && err.contains("\"fast\"") && err.contains("platform, portable"), "{err}");
    }

    #[test]
    fn the_coarse_layer_is_chosen_by_name_and_an_unknown_one_names_its_field() {
        let base = "machine = \"st14\"\npile = \"drift165_granite\"\npile_model = \"multiscale\"\n[multiscale]\n";
        let p = PlantConfig::from_toml_str(&format!("{base}coarse_solver = \"spheres\"\n")).unwrap().into_params().unwrap();
        assert_eq!(p.multiscale.coarse_solver, crate::pile::CoarseSolver::Spheres);
        let refused = |text: &str| PlantConfig::from_toml_str(text).unwrap().into_params().unwrap_err().to_string();
        let err = refused(&format!("{base}body_size_scale = 0.5\ncoarse_solver = \"balls\"\n"));
        assert!(err.contains("multiscale.coarse_solver") && err.contains("balls") && err.contains("`rapier` or `spheres`"), "{err}");
        // The sphere solver's contacts need two substeps a period: at 20 ms, two.
        let slow = "[rocks]\nphysics_dt_s = 0.02\nsubsteps = 1\n";
        let rapier = format!("machine = \"st14\"\npile = \"drift165_granite\"\npile_model = \"multiscale\"\n{slow}");
        assert!(PlantConfig::from_toml_str(&rapier).unwrap().into_params().is_ok());
        let err = refused(&format!("{rapier}[multiscale]\ncoarse_solver = \"spheres\"\n"));
        assert!(err.contains("rocks.physics_dt_s") && err.contains("at most 0.016") && err.contains("1 substeps"), "{err}");
    }

    #[test]
    fn a_rocks_table_overrides_only_the_fields_it_names() {
        let text = "machine = \"r520s\"\npile = \"queens_limestone\"\n[rocks]\nfamilies = 3\nrock_friction = 1\n";
        let p = PlantConfig::from_toml_str(text).unwrap().into_params().unwrap();
        let compact = RockParams::for_bucket(&p.machine.bucket);
        assert_ne!(compact, RockParams::default(), "the R520S's bucket gets the compact pile");
        assert_eq!(p.rocks, RockParams { families: 3, rock_friction: 1.0, ..compact });
    }
}
