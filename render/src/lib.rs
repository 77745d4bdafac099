//! Pictures of the plant: a side view of the machine, its boom and bucket, the floor,
//! the pile (its surface, or its fragments on the rock pile) and the forces on the
//! bucket, drawn from a `loader_gym_plant::View` into a `Frame` of palette indices,
//! read as RGB bytes or written as an animated GIF. Flat colours, no anti-aliasing:
//! the picture shows what the plant does, cheaply enough for every control step.
//! `film_dig` runs a dig and writes it as an animation.

mod animation;
mod canvas;
mod dig;
mod palette;
mod scene;

pub use animation::Animation;
pub use canvas::Frame;
pub use dig::{Filming, film_dig};
pub use palette::{PALETTE, colour};
pub use scene::{Size, SizeError, draw};
