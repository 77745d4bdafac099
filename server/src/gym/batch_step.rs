//! The result of stepping envs of a batch, as columns (env k's values at k, its
//! observation at `[k * K, (k + 1) * K)`), and how results of several steps are
//! queued and cut into batches (the asynchronous steps' `recv`).

use crate::gym::info::StepInfo;

/// One env's part of a batch step.
pub(crate) struct SlotOut {
    pub obs: Vec<f32>,
    pub reward: f32,
    pub terminated: bool,
    pub truncated: bool,
    pub info: StepInfo,
    /// SAME_STEP: the ended episode's last observation and info.
    pub last: Option<(Vec<f32>, StepInfo)>,
}

/// The result of stepping envs of a batch.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BatchStep {
    /// Which envs, in the arrays' order; empty: every env of the batch, in order.
    pub env_ids: Vec<u32>,
    /// Envs * observation size.
    pub observations: Vec<f32>,
    /// Rewards.
    pub rewards: Vec<f32>,
    /// Terminated flags.
    pub terminated: Vec<bool>,
    /// Truncated flags.
    pub truncated: Vec<bool>,
    /// Infos.
    pub infos: Vec<StepInfo>,
    /// SAME_STEP: which envs ended this step.
    pub has_final: Vec<bool>,
    /// SAME_STEP: their last observations (zeros elsewhere).
    pub final_observations: Vec<f32>,
    /// SAME_STEP: their last infos (defaults elsewhere).
    pub final_infos: Vec<StepInfo>,
}

impl BatchStep {
    /// The columns of the envs' results, in order.
    pub(crate) fn collect(results: Vec<SlotOut>, env_ids: Vec<u32>, obs_len: usize, same_step: bool) -> Self {
        let n = results.len();
        let mut out = BatchStep {
            env_ids,
            observations: Vec::with_capacity(n * obs_len),
            rewards: Vec::with_capacity(n),
            terminated: Vec::with_capacity(n),
            truncated: Vec::with_capacity(n),
            infos: Vec::with_capacity(n),
            has_final: vec![false; n],
            final_observations: if same_step { vec![0.0; n * obs_len] } else { Vec::new() },
            final_infos: Vec::new(),
        };
        for (i, r) in results.into_iter().enumerate() {
            out.observations.extend_from_slice(&r.obs);
            out.rewards.push(r.reward);
            out.terminated.push(r.terminated);
            out.truncated.push(r.truncated);
            out.infos.push(r.info);
            if same_step {
                match r.last {
                    Some((obs, info)) => {
                        out.has_final[i] = true;
                        out.final_observations[i * obs_len..(i + 1) * obs_len].copy_from_slice(&obs);
                        out.final_infos.push(info);
                    }
                    None => out.final_infos.push(StepInfo::default()),
                }
            }
        }
        out
    }

    /// Number of envs in the result.
    pub fn len(&self) -> usize {
        self.rewards.len()
    }

    /// True when the result holds no env.
    pub fn is_empty(&self) -> bool {
        self.rewards.is_empty()
    }

    /// Appends `other`'s envs after these; both must name their envs.
    pub fn append(&mut self, mut other: BatchStep) {
        self.env_ids.append(&mut other.env_ids);
        self.observations.append(&mut other.observations);
        self.rewards.append(&mut other.rewards);
        self.terminated.append(&mut other.terminated);
        self.truncated.append(&mut other.truncated);
        self.infos.append(&mut other.infos);
        self.has_final.append(&mut other.has_final);
        self.final_observations.append(&mut other.final_observations);
        self.final_infos.append(&mut other.final_infos);
    }

    /// Takes the first `k` envs (at most `len()`) out, leaving the rest.
    pub fn take_front(&mut self, k: usize) -> BatchStep {
        let k = k.min(self.len());
        let obs_len = if self.is_empty() { 0 } else { self.observations.len() / self.len() };
        fn front<T>(v: &mut Vec<T>, k: usize) -> Vec<T> {
            let rest = v.split_off(k.min(v.len()));
            std::mem::replace(v, rest)
        }
        let finals = !self.final_infos.is_empty();
        BatchStep {
            env_ids: front(&mut self.env_ids, k),
            observations: front(&mut self.observations, k * obs_len),
            rewards: front(&mut self.rewards, k),
            terminated: front(&mut self.terminated, k),
            truncated: front(&mut self.truncated, k),
            infos: front(&mut self.infos, k),
            has_final: front(&mut self.has_final, k),
            final_observations: if finals { front(&mut self.final_observations, k * obs_len) } else { Vec::new() },
            final_infos: if finals { front(&mut self.final_infos, k) } else { Vec::new() },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn result(ids: &[u32], same_step: bool) -> BatchStep {
        let outs = ids
            .iter()
            .map(|&i| SlotOut {
                obs: vec![i as f32, -(i as f32)],
                reward: i as f32,
                terminated: i % 2 == 0,
                truncated: false,
                info: StepInfo { episode: i, ..Default::default() },
                last: (same_step && i % 3 == 0).then(|| (vec![10.0 + i as f32; 2], StepInfo { episode: 100 + i, ..Default::default() })),
            })
            .collect();
        BatchStep::collect(outs, ids.to_vec(), 2, same_step)
    }

    #[test]
    fn appended_then_cut_results_are_those_of_each_env() {
        for same_step in [false, true] {
            let mut q = result(&[3, 0], same_step);
            q.append(result(&[5, 1, 2], same_step));
            assert_eq!(q.len(), 5);
            let first = q.take_front(3);
            assert_eq!(first, {
                let mut e = result(&[3, 0], same_step);
                e.append(result(&[5], same_step));
                e
            });
            assert_eq!(q, result(&[1, 2], same_step));
            assert_eq!(q.take_front(9), result(&[1, 2], same_step));
            assert!(q.is_empty());
        }
    }
}
