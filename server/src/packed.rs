//! Arrays on the wire as little-endian bytes (`PackedArrays`), which numpy reads
//! without copying: float32 observations, rewards and actions, one byte 0 or 1 per
//! flag. A request asks for them with `packed`; actions may come either way.

use crate::gym::GymError;
use crate::pb;

/// Little-endian float32 bytes of `v`, four bytes at a time (a byte-wise iterator
/// took about 5 % of the server's CPU on 256-env steps).
fn f32_bytes(v: &[f32]) -> Vec<u8> {
    let mut out = Vec::with_capacity(4 * v.len());
    for x in v {
        out.extend_from_slice(&x.to_le_bytes());
    }
    out
}

/// One byte, 0 or 1, per flag.
fn flag_bytes(v: &[bool]) -> Vec<u8> {
    v.iter().map(|&b| b as u8).collect()
}

/// An info's float64 columns moved out as little-endian bytes, in the field order
/// `PackedArrays.info_f64` states.
fn info_f64(info: &mut Option<pb::BatchInfo>) -> Vec<u8> {
    let Some(i) = info.as_mut() else { return Vec::new() };
    let columns = [
        &mut i.dig_time_s,
        &mut i.dig_work,
        &mut i.payload_weighed_kg,
        &mut i.payload_true_kg,
        &mut i.reward_time,
        &mut i.reward_work,
        &mut i.reward_payload,
        &mut i.reward_failure,
        &mut i.time_s,
        &mut i.dig_work_true_j,
        &mut i.wheel_slip_fraction,
    ];
    let mut out = Vec::with_capacity(8 * columns.iter().map(|c| c.len()).sum::<usize>());
    for c in columns {
        for x in std::mem::take(c) {
            out.extend_from_slice(&x.to_le_bytes());
        }
    }
    out
}

/// A step response with its arrays moved into `packed` (the repeated fields emptied).
pub fn pack_step(mut r: pb::StepResponse) -> pb::StepResponse {
    r.packed = Some(pb::PackedArrays {
        observations: f32_bytes(&std::mem::take(&mut r.observations)),
        rewards: f32_bytes(&std::mem::take(&mut r.rewards)),
        terminated: flag_bytes(&std::mem::take(&mut r.terminated)),
        truncated: flag_bytes(&std::mem::take(&mut r.truncated)),
        has_final: flag_bytes(&std::mem::take(&mut r.has_final)),
        final_observations: f32_bytes(&std::mem::take(&mut r.final_observations)),
        info_f64: info_f64(&mut r.info),
        final_info_f64: info_f64(&mut r.final_info),
    });
    r
}

/// A reset response with its observations and info columns moved into `packed`.
pub fn pack_reset(mut r: pb::ResetResponse) -> pb::ResetResponse {
    r.packed = Some(pb::PackedArrays {
        observations: f32_bytes(&std::mem::take(&mut r.observations)),
        info_f64: info_f64(&mut r.info),
        ..Default::default()
    });
    r
}

/// The actions of a request: `repeated` (field `name`) or `packed` (field
/// `name_packed`), not both.
pub fn actions(name: &str, repeated: Vec<f32>, packed: &[u8]) -> Result<Vec<f32>, GymError> {
    if packed.is_empty() {
        return Ok(repeated);
    }
    if !repeated.is_empty() {
        return Err(GymError::invalid(&format!("{name}_packed"), format!("{name}_packed: set either {name} or {name}_packed, not both")));
    }
    if !packed.len().is_multiple_of(4) {
        return Err(GymError::invalid(
            &format!("{name}_packed"),
            format!("{name}_packed: {} bytes; allowed a multiple of 4 (little-endian float32 values)", packed.len()),
        ));
    }
    Ok(packed.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packed_actions_read_back_and_bad_ones_name_the_field() {
        let v = vec![0.25f32, -1.0, 7.5e-3];
        assert_eq!(actions("actions", vec![], &f32_bytes(&v)).unwrap(), v);
        assert_eq!(actions("actions", v.clone(), &[]).unwrap(), v);
        let e = actions("actions", vec![], &[0, 0, 128]).unwrap_err().to_string();
        assert!(e.contains("actions_packed") && e.contains("3 bytes") && e.contains("multiple of 4"), "{e}");
        let e = actions("actions", v.clone(), &f32_bytes(&v)).unwrap_err().to_string();
        assert!(e.contains("not both"), "{e}");
    }

    #[test]
    fn a_packed_step_holds_the_same_values() {
        let r = pb::StepResponse {
            observations: vec![1.0, 2.5, -3.0, 4.0],
            rewards: vec![0.5, -0.25],
            terminated: vec![true, false],
            truncated: vec![false, true],
            has_final: vec![false, true],
            final_observations: vec![0.0, 0.0, 9.0, 8.0],
            ..Default::default()
        };
        let p = pack_step(r.clone());
        assert!(p.observations.is_empty() && p.rewards.is_empty() && p.terminated.is_empty());
        let a = p.packed.unwrap();
        let floats = |b: &[u8]| b.chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().unwrap())).collect::<Vec<_>>();
        assert_eq!(floats(&a.observations), r.observations);
        assert_eq!(floats(&a.rewards), r.rewards);
        assert_eq!(floats(&a.final_observations), r.final_observations);
        assert_eq!(a.terminated, vec![1, 0]);
        assert_eq!(a.truncated, vec![0, 1]);
        assert_eq!(a.has_final, vec![0, 1]);
    }

    #[test]
    fn packed_info_columns_hold_the_same_values_in_the_stated_order() {
        let info = pb::BatchInfo {
            dig_time_s: vec![f64::NAN, 7.5],
            dig_work: vec![1.0, 2.0],
            payload_weighed_kg: vec![3.0, 4.0],
            payload_true_kg: vec![5.0, 6.0],
            reward_time: vec![-0.1, -0.2],
            reward_work: vec![0.0, -1e-3],
            reward_payload: vec![0.5, 0.25],
            reward_failure: vec![0.0, -1.0],
            time_s: vec![10.0, 20.0],
            dig_work_true_j: vec![f64::NAN, 9e3],
            wheel_slip_fraction: vec![f64::NAN, 0.25],
            phase: vec![1, 2],
            episode: vec![3, 4],
            ..Default::default()
        };
        let p = pack_step(pb::StepResponse { info: Some(info.clone()), ..Default::default() });
        let doubles: Vec<f64> = p.packed.unwrap().info_f64.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect();
        let want: Vec<f64> = [
            &info.dig_time_s,
            &info.dig_work,
            &info.payload_weighed_kg,
            &info.payload_true_kg,
            &info.reward_time,
            &info.reward_work,
            &info.reward_payload,
            &info.reward_failure,
            &info.time_s,
            &info.dig_work_true_j,
            &info.wheel_slip_fraction,
        ]
        .into_iter()
        .flatten()
        .copied()
        .collect();
        assert_eq!(doubles.len(), want.len());
        assert!(doubles.iter().zip(&want).all(|(a, b)| a.to_bits() == b.to_bits()));
        let left = p.info.unwrap();
        assert!(left.dig_time_s.is_empty() && left.time_s.is_empty());
        assert_eq!((left.phase, left.episode), (info.phase, info.episode));
    }
}
