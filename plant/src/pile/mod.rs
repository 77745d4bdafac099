//! Piles: what the bucket digs. One interface, `Pile`, so the fast reduced-order pile,
//! the rigid-fragment pile (rapier3d) and the multiscale pile (a continuum with rigid
//! fragments in it) stand behind the same plant; one `Engagement` with three
//! couplings (resistance laws, a measured reaction, or both). `spheres` is a contact
//! solver of the project's own for a coarse layer of spheres, not yet behind a pile.

mod engagement;
mod interface;
mod model;
pub mod multiscale;
mod params;
mod presets;
mod reduced;
pub mod rocks;
pub mod spheres;

pub use engagement::{Coupling, Engagement, ResistanceLaws, Wrench};
pub use interface::{Capture, Disc, Pile, Sweep};
pub use model::{AnyPile, PileModel};
pub use multiscale::{CoarseSolver, MultiscaleParams, MultiscalePile};
pub use params::{FloorParams, PileParams};
pub use presets::{PILE_PRESETS, pile_preset};
pub use reduced::ReducedPile;
pub use rocks::{RockParams, RockPile};
