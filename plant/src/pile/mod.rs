//! Piles: what the bucket digs. One interface, `Pile`, so the fast reduced-order pile
//! and the rigid-fragment pile (rapier3d) stand behind the same plant; one
//! `Engagement` with two couplings (resistance laws, or a measured reaction).

mod engagement;
mod interface;
mod model;
mod params;
mod presets;
mod reduced;
pub mod rocks;

pub use engagement::{Coupling, Engagement, ResistanceLaws, Wrench};
pub use interface::{Capture, Disc, Pile, Sweep};
pub use model::{AnyPile, PileModel};
pub use params::{FloorParams, PileParams};
pub use presets::{PILE_PRESETS, pile_preset};
pub use reduced::ReducedPile;
pub use rocks::{RockParams, RockPile};
