//! One module per subcommand.

pub mod bench;
pub mod eval;
pub mod render;
pub mod reproduce;
pub mod track;
pub mod train;
