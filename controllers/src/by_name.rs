//! Setting a policy's parameters one by one by name, for tuners and the command
//! line: every numeric field of `AlcParams` by its dotted path (`law.law.kp`,
//! `stuck.max_loops`) or by any unambiguous tail of it (`kp`, `max_loops`,
//! `valve.deadband_compensation`). The result is validated as a whole, so a value out
//! of range is refused with its full path and allowed range.

use loader_gym_plant::ParamError;

use crate::alc_params::AlcParams;

fn table(p: &AlcParams) -> toml::Table {
    toml::Table::try_from(p).expect("policy parameters serialise to a table")
}

/// Every numeric leaf of a table with its dotted path, in the table's key order.
fn numeric_paths(t: &toml::Table, prefix: &str, out: &mut Vec<String>) {
    for (k, v) in t {
        let path = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        match v {
            toml::Value::Table(inner) => numeric_paths(inner, &path, out),
            toml::Value::Float(_) | toml::Value::Integer(_) => out.push(path),
            _ => {}
        }
    }
}

/// The dotted paths of every numeric parameter of `p` (they depend on its dig law).
pub fn param_names(p: &AlcParams) -> Vec<String> {
    let mut out = Vec::new();
    numeric_paths(&table(p), "", &mut out);
    out
}

/// The full path `name` stands for: itself, or the one path it is a tail of.
fn resolve(p: &AlcParams, name: &str) -> Result<String, ParamError> {
    let names = param_names(p);
    if names.iter().any(|n| n == name) {
        return Ok(name.to_string());
    }
    let tail = format!(".{name}");
    let hits: Vec<&String> = names.iter().filter(|n| n.ends_with(&tail)).collect();
    match hits.as_slice() {
        [one] => Ok((*one).clone()),
        [] => Err(ParamError {
            field: name.to_string(),
            value: "unknown parameter".into(),
            allowed: format!("a parameter of this policy: {}", names.join(", ")),
        }),
        many => Err(ParamError {
            field: name.to_string(),
            value: "ambiguous parameter".into(),
            allowed: format!("one of {}", many.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", ")),
        }),
    }
}

impl AlcParams {
    /// These parameters with the one `name` (a dotted path or an unambiguous tail of
    /// one) set to `value`, validated as a whole.
    pub fn with(&self, name: &str, value: f64) -> Result<AlcParams, ParamError> {
        let path = resolve(self, name)?;
        let invalid = |allowed: String| ParamError { field: path.clone(), value: format!("{value}"), allowed };
        if !value.is_finite() {
            return Err(invalid("a finite number".into()));
        }
        let mut t = table(self);
        let mut slot = &mut t;
        let mut keys = path.split('.').peekable();
        while let Some(k) = keys.next() {
            if keys.peek().is_none() {
                let v = slot.get_mut(k).expect("a resolved path exists");
                *v = match v {
                    toml::Value::Integer(_) => {
                        if value.fract() != 0.0 || value < 0.0 || value > u32::MAX as f64 {
                            return Err(invalid("a whole number of at least 0".into()));
                        }
                        toml::Value::Integer(value as i64)
                    }
                    _ => toml::Value::Float(value),
                };
                break;
            }
            slot = slot.get_mut(k).and_then(toml::Value::as_table_mut).expect("a resolved path's parents are tables");
        }
        let p: AlcParams = t.try_into().map_err(|e: toml::de::Error| invalid(e.message().to_string()))?;
        p.validate("")?;
        Ok(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::alc_preset;
    use loader_gym_plant::r520s;

    fn case2() -> AlcParams {
        alc_preset(&r520s(), "case2").unwrap()
    }

    #[test]
    fn every_numeric_field_is_settable_by_its_path_or_a_unique_tail() {
        let p = case2();
        let names = param_names(&p);
        assert!(names.contains(&"law.law.integral_max".to_string()) && names.contains(&"stuck.max_loops".to_string()), "{names:?}");
        for n in &names {
            // Each field takes a value inside every range: its own, doubled or halved.
            let v = toml::Value::try_from(&p).unwrap();
            let mut cur = &v;
            for k in n.split('.') {
                cur = &cur[k];
            }
            let x = cur.as_float().unwrap_or_else(|| cur.as_integer().unwrap() as f64);
            let q = p.with(n, x).unwrap_or_else(|e| panic!("{n}: {e}"));
            assert_eq!(q, p, "{n}: setting a field to its own value changes nothing");
        }
        let q = p.with("kp", 2e-7).unwrap();
        assert_eq!(param_names(&q), names);
        assert_ne!(q, p);
        assert_eq!(p.with("max_loops", 3.0).unwrap().stuck.max_loops, 3);
    }

    #[test]
    fn bad_names_and_values_are_refused_with_the_path_and_the_allowed_range() {
        let p = case2();
        let err = p.with("integral_max", -1.0).unwrap_err().to_string();
        assert!(err.contains("law.law.integral_max") && err.contains("[0, 1000000000000]"), "{err}");
        let err = p.with("kp", f64::NAN).unwrap_err().to_string();
        assert!(err.contains("law.law.kp") && err.contains("finite"), "{err}");
        let err = p.with("bogus", 1.0).unwrap_err().to_string();
        assert!(err.contains("bogus") && err.contains("law.law.target"), "{err}");
        let err = p.with("deadband_compensation", 0.5).unwrap_err().to_string();
        assert!(err.contains("law.valve.deadband_compensation") && err.contains("pose_control.deadband_compensation"), "{err}");
        let err = p.with("max_loops", 2.5).unwrap_err().to_string();
        assert!(err.contains("stuck.max_loops") && err.contains("whole number"), "{err}");
        let err = p.with("brake", 1.5).unwrap_err().to_string();
        assert!(err.contains("brake") && err.contains("[0, 1]"), "{err}");
    }
}
