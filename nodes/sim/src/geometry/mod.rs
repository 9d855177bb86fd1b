//! Geometry of our own (nalgebra): closed spline paths with arc length and
//! nearest-point projection, used for lane centres and racing lines.

mod path;
mod spline;

pub use path::{wrap_angle, ClosedPath, PathProjection};
pub use spline::catmull_rom_closed;
