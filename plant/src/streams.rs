//! Labels of the independent random streams drawn from an episode's seed (and of the
//! fixed streams that build shared assets), in one place so that no two subsystems
//! share a stream by accident. `Rng::stream(seed, label)` derives each; adding a
//! draw to one stream never shifts another's. Changing a label changes every
//! trajectory that uses it, and so what every published env does.

/// Per-episode valve deadbands (the R520S's servo-driven valves).
pub const VALVE_DEADBAND: u64 = 0xDEAD;
/// Sensor noise.
pub const SENSOR_NOISE: u64 = 0x5E45;
/// The reduced pile's heterogeneity: density, size, cohesion, packing, fluctuation, oversize.
pub const REDUCED_PILE: u64 = 0x5011;
/// The rock pile's pick of a poured snapshot, fragment densities and jitter.
pub const ROCK_PILE: u64 = 0x60C5;
/// The pour of a rock pile (seeded by family, not by episode).
pub const ROCK_POUR: u64 = 0x9001;
/// Mixed into the pour's family seed for a settled pile.
pub const ROCK_POUR_SETTLED: u64 = 0x5E77;
/// The convex hulls fragments are drawn from (one fixed set per process).
pub const FRAGMENT_SHAPES: u64 = 0xF00D;
/// Domain randomisation: the start distance from the pile's toe.
pub const START_DISTANCE: u64 = 0x5717;
/// Domain randomisation: the pile's resistance scale.
pub const RESISTANCE_SCALE: u64 = 0x5718;
/// Domain randomisation: the rock density scale.
pub const DENSITY_SCALE: u64 = 0x5719;
/// The floor's height profile and stiffness.
pub const FLOOR_PROFILE: u64 = 0xF100;
/// Where the pile's toe is.
pub const TOE_POSITION: u64 = 0x70E5;
/// How much material lies spilled in front of the toe.
pub const SPILLAGE: u64 = 0x5B11;
/// The face angle of the reduced pile.
pub const FACE_ANGLE: u64 = 0xFACE;
/// Extension sensor zero offsets.
pub const SENSOR_BIAS: u64 = 0xB1A5;
/// The pressure logger's rate.
pub const SENSOR_RATE: u64 = 0x4A7E;
/// Domain randomisation: the variability source multipliers, one stream each from
/// this label on (in `Variation::SOURCES` order).
pub const VARIABILITY: u64 = 0x5720;
/// The operator model's human variation.
pub const OPERATOR: u64 = 0x0BE7;
/// The build of a multiscale pile (seeded by family, not by episode).
pub const MULTISCALE_BUILD: u64 = 0x3C5B;
/// A multiscale pile's per-episode draws (family, fragment densities, jitter).
pub const MULTISCALE_PILE: u64 = 0x3C5C;
/// The reduced pile's fragment jams: where the lip meets them and how strong they are.
pub const JAMS: u64 = 0x5012;
