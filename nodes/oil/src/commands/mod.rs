//! One module per subcommand.

pub mod bag;
pub mod bench;
pub mod bench_bag;
pub mod bench_graph;
pub mod bench_lockstep;
pub mod bench_loss;
pub mod bench_perception;
pub mod bench_race;
pub mod bench_rollouts;
pub mod eval;
pub mod launch;
pub mod perception;
pub mod render;
pub mod reproduce;
#[cfg(feature = "security")]
pub mod security;
pub mod track;
pub mod train;
pub mod tune;
