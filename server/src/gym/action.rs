//! The action layout of each task, in one place: its components, how an agent's
//! action becomes a machine command (`decode`), and how a command (the baseline's)
//! is written in the same layout (`encode`).
//!
//! Every component is in [-1, 1]. `dig`: `[bucket]` or `[boom, bucket]`. `full`:
//! `[boom, bucket, throttle, brake, gear]`, throttle and brake mapped to [0, 1], gear
//! below -1/3 reverse, above 1/3 first, else neutral.

use loader_gym_plant::{Command, Gear};

use crate::gym::space::Component;
use crate::gym::task::Task;

/// The layout of an env's actions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActionLayout {
    /// Dig task: the bucket valve.
    Bucket,
    /// Dig task: boom and bucket valves.
    BoomBucket,
    /// Full task: boom, bucket, throttle, brake, gear.
    Full,
}

impl ActionLayout {
    /// The layout of a task.
    pub fn of(task: Task, agent_commands_boom: bool) -> Self {
        match task {
            Task::Dig if agent_commands_boom => ActionLayout::BoomBucket,
            Task::Dig => ActionLayout::Bucket,
            Task::Full => ActionLayout::Full,
        }
    }

    /// The components.
    pub fn components(self) -> Vec<Component> {
        let c = |name| Component { name, unit: "-", low: -1.0, high: 1.0 };
        match self {
            ActionLayout::Bucket => vec![c("bucket_valve")],
            ActionLayout::BoomBucket => vec![c("boom_valve"), c("bucket_valve")],
            ActionLayout::Full => vec![c("boom_valve"), c("bucket_valve"), c("throttle"), c("brake"), c("gear")],
        }
    }

    /// Number of components.
    pub fn size(self) -> usize {
        match self {
            ActionLayout::Bucket => 1,
            ActionLayout::BoomBucket => 2,
            ActionLayout::Full => 5,
        }
    }

    /// The command for an agent's action (already checked to lie in [-1, 1]); the
    /// parts the agent does not set come from `driver`.
    pub fn decode(self, a: &[f32], driver: Command) -> Command {
        let a: Vec<f64> = a.iter().map(|&x| x as f64).collect();
        match self {
            ActionLayout::BoomBucket => Command { boom: a[0], bucket: a[1], ..driver },
            ActionLayout::Bucket => Command { bucket: a[0], ..driver },
            ActionLayout::Full => Command {
                boom: a[0],
                bucket: a[1],
                throttle: 0.5 * (a[2] + 1.0),
                brake: 0.5 * (a[3] + 1.0),
                gear: if a[4] < -1.0 / 3.0 {
                    Gear::Reverse
                } else if a[4] > 1.0 / 3.0 {
                    Gear::Forward(1)
                } else {
                    Gear::Neutral
                },
            },
        }
    }

    /// A command written as an action of this layout.
    pub fn encode(self, cmd: &Command) -> Vec<f32> {
        match self {
            ActionLayout::BoomBucket => vec![cmd.boom as f32, cmd.bucket as f32],
            ActionLayout::Bucket => vec![cmd.bucket as f32],
            ActionLayout::Full => {
                let gear = match cmd.gear {
                    Gear::Reverse => -1.0,
                    Gear::Neutral => 0.0,
                    Gear::Forward(_) => 1.0,
                };
                vec![cmd.boom as f32, cmd.bucket as f32, (2.0 * cmd.throttle - 1.0) as f32, (2.0 * cmd.brake - 1.0) as f32, gear]
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encoding_a_command_and_decoding_it_gives_the_command_back() {
        let cmd = Command { boom: 0.25, bucket: -0.5, throttle: 1.0, brake: 0.5, gear: Gear::Forward(1) };
        for layout in [ActionLayout::Bucket, ActionLayout::BoomBucket, ActionLayout::Full] {
            let a = layout.encode(&cmd);
            assert_eq!(a.len(), layout.size());
            assert_eq!(layout.components().len(), layout.size());
            let driver = Command { boom: 0.25, throttle: 1.0, brake: 0.5, gear: Gear::Forward(1), ..Default::default() };
            assert_eq!(layout.decode(&a, driver), cmd, "{layout:?}");
        }
    }
}
