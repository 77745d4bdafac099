//! Piles: what the bucket digs. One interface, `Pile`, so the fast reduced-order pile,
//! the rigid-fragment pile (rapier3d) and the multiscale pile (a continuum with rigid
//! fragments in it) stand behind the same plant; one `Engagement` with three
//! couplings (resistance laws, a measured reaction, or both). The multiscale pile's
//! sphere layer steps on the `loader-gym-spheres` solver, re-exported as `spheres`.

mod engagement;
mod intake;
mod interface;
mod jam;
mod model;
pub mod multiscale;
mod params;
mod presets;
mod reduced;
pub mod rocks;

pub use engagement::{Coupling, Engagement, ResistanceLaws, Wrench};
pub use intake::Intake;
pub use interface::{Capture, Disc, Pile, Sweep};
pub use jam::JamParams;
pub(crate) use jam::Jams;
pub use loader_gym_spheres as spheres;
pub use model::{AnyPile, PileModel};
pub use multiscale::{CoarseSolver, MultiscaleParams, MultiscalePile};
pub use params::{FloorParams, PileParams};
pub use presets::{PILE_PRESETS, jam_preset, pile_preset};
pub use reduced::ReducedPile;
pub use rocks::{RockParams, RockPile};
