//! Loading controllers.
