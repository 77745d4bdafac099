//! dm_env_rpc tensors as loader-gym uses them: float32 scalars and vectors out,
//! float32 scalar actions and typed settings in, and `TensorSpec`s with bounds.
//! Every refusal names the field and what is allowed.

use super::pb::tensor::{FloatArray, Payload};
use super::pb::tensor_spec::Value;
use super::pb::{DataType, Tensor, TensorSpec, tensor_spec};

/// A float32 tensor of `values` with `shape` (empty for a scalar).
pub fn floats(values: Vec<f32>, shape: Vec<i32>) -> Tensor {
    Tensor { payload: Some(Payload::Floats(FloatArray { array: values })), shape }
}

/// A float32 scalar.
pub fn scalar(v: f32) -> Tensor {
    floats(vec![v], vec![])
}

/// A float32 spec with per-element bounds (none when `bounds` is None).
pub fn spec(name: &str, shape: Vec<i32>, bounds: Option<(Vec<f32>, Vec<f32>)>) -> TensorSpec {
    let value = |v: Vec<f32>| Value { payload: Some(tensor_spec::value::Payload::Floats(FloatArray { array: v })) };
    let (min, max) = match bounds {
        Some((lo, hi)) => (Some(value(lo)), Some(value(hi))),
        None => (None, None),
    };
    TensorSpec { name: name.into(), shape, dtype: DataType::Float as i32, min, max }
}

fn dtype_of(t: &Tensor) -> &'static str {
    match &t.payload {
        Some(Payload::Floats(_)) => "float",
        Some(Payload::Doubles(_)) => "double",
        Some(Payload::Int8s(_)) => "int8",
        Some(Payload::Int32s(_)) => "int32",
        Some(Payload::Int64s(_)) => "int64",
        Some(Payload::Uint8s(_)) => "uint8",
        Some(Payload::Uint32s(_)) => "uint32",
        Some(Payload::Uint64s(_)) => "uint64",
        Some(Payload::Bools(_)) => "bool",
        Some(Payload::Strings(_)) => "string",
        Some(Payload::Protos(_)) => "proto",
        None => "empty",
    }
}

/// The value of a float32 scalar action: a float payload of one element with shape
/// [] (a scalar), finite and within [lo, hi].
pub fn scalar_action(what: &str, t: &Tensor, lo: f32, hi: f32) -> Result<f32, String> {
    let Some(Payload::Floats(f)) = &t.payload else {
        return Err(format!("{what}: dtype {}: allowed float (float32)", dtype_of(t)));
    };
    if !t.shape.is_empty() {
        return Err(format!("{what}: shape {:?}: allowed [] (a scalar)", t.shape));
    }
    let [v] = f.array[..] else {
        return Err(format!("{what}: {} elements: allowed 1 (a scalar)", f.array.len()));
    };
    if !(v.is_finite() && (lo..=hi).contains(&v)) {
        return Err(format!("{what} = {v}: allowed [{lo}, {hi}]"));
    }
    Ok(v)
}

/// One element of a setting, by kind.
fn single<'a, T>(what: &str, t: &'a Tensor, kind: &str, values: Option<&'a [T]>) -> Result<&'a T, String> {
    let Some(v) = values else {
        return Err(format!("{what}: dtype {}: allowed {kind}", dtype_of(t)));
    };
    match v {
        [x] if t.shape.iter().all(|&d| d == 1) => Ok(x),
        _ => Err(format!("{what}: {} elements, shape {:?}: allowed one {kind}", v.len(), t.shape)),
    }
}

/// A string setting.
pub fn string_setting(what: &str, t: &Tensor) -> Result<String, String> {
    let values = match &t.payload {
        Some(Payload::Strings(s)) => Some(&s.array[..]),
        _ => None,
    };
    single(what, t, "string", values).cloned()
}

/// A bool setting.
pub fn bool_setting(what: &str, t: &Tensor) -> Result<bool, String> {
    let values = match &t.payload {
        Some(Payload::Bools(b)) => Some(&b.array[..]),
        _ => None,
    };
    single(what, t, "bool", values).copied()
}

/// A number setting: any numeric dtype, one element.
pub fn number_setting(what: &str, t: &Tensor) -> Result<f64, String> {
    let one = |n: usize| {
        if n == 1 && t.shape.iter().all(|&d| d == 1) { Ok(()) } else { Err(format!("{what}: {n} elements: allowed one number")) }
    };
    match &t.payload {
        Some(Payload::Floats(a)) => one(a.array.len()).map(|_| a.array[0] as f64),
        Some(Payload::Doubles(a)) => one(a.array.len()).map(|_| a.array[0]),
        Some(Payload::Int32s(a)) => one(a.array.len()).map(|_| a.array[0] as f64),
        Some(Payload::Int64s(a)) => one(a.array.len()).map(|_| a.array[0] as f64),
        Some(Payload::Uint32s(a)) => one(a.array.len()).map(|_| a.array[0] as f64),
        Some(Payload::Uint64s(a)) => one(a.array.len()).map(|_| a.array[0] as f64),
        Some(Payload::Int8s(a)) => one(a.array.len()).map(|_| a.array[0] as i8 as f64),
        Some(Payload::Uint8s(a)) => one(a.array.len()).map(|_| a.array[0] as f64),
        _ => Err(format!("{what}: dtype {}: allowed a number", dtype_of(t))),
    }
}

/// A count setting: one whole number in [0, 2^32), of any numeric dtype.
pub fn count_setting(what: &str, t: &Tensor) -> Result<u32, String> {
    let v = number_setting(what, t)?;
    if v.fract() == 0.0 && (0.0..=u32::MAX as f64).contains(&v) {
        Ok(v as u32)
    } else {
        Err(format!("{what} = {v}: allowed a whole number in [0, {}]", u32::MAX))
    }
}

/// A seed setting: a whole number in [0, 2^63).
pub fn seed_setting(what: &str, t: &Tensor) -> Result<u64, String> {
    let exact = match &t.payload {
        Some(Payload::Int64s(a)) if a.array.len() == 1 && a.array[0] >= 0 => Some(a.array[0] as u64),
        Some(Payload::Uint64s(a)) if a.array.len() == 1 && a.array[0] < (1 << 63) => Some(a.array[0]),
        Some(Payload::Int32s(a)) if a.array.len() == 1 && a.array[0] >= 0 => Some(a.array[0] as u64),
        Some(Payload::Uint32s(a)) if a.array.len() == 1 => Some(a.array[0] as u64),
        _ => None,
    };
    exact.ok_or_else(|| format!("{what}: dtype {} {:?}: allowed one whole number in [0, 2^63)", dtype_of(t), t.shape))
}
