//! Every fuzz target for a bounded budget (the long run is docs/fuzzing.md's):
//! no input panics or hangs.

use oil_fuzz::runner::{self, Budget};
use oil_fuzz::targets::Target;
use std::time::Duration;

fn fuzz(target: Target, inputs: u64) {
    let corpus = target.corpus(&oil_fuzz::repository_root(), false).expect("corpus");
    assert!(!corpus.is_empty());
    let budget = Budget { seed: 20261220, from: 0, inputs, time: Duration::from_secs(4), hang: Duration::from_secs(3), save_to: None };
    let r = runner::run(target, &corpus, &budget, &mut |_| {});
    eprintln!("{}: {} inputs, {} refused, {:.0}/s", target.name(), r.inputs, r.refused, r.rate());
    assert!(r.panics.is_empty() && r.hangs.is_empty(), "{}: panics {:?}, hangs {:?}", target.name(), r.panics, r.hangs);
    assert!(r.inputs >= corpus.len() as u64 || r.inputs == inputs, "{}: ran {} inputs", target.name(), r.inputs);
}

#[test]
fn cdr_decoding_survives_mutated_messages() {
    fuzz(Target::Cdr, 20_000);
}

#[test]
fn the_bag_reader_survives_mutated_bags() {
    fuzz(Target::Bag, 3_000);
}

#[test]
fn track_files_survive_mutation() {
    fuzz(Target::Track, 3_000);
}

#[test]
fn parameter_files_survive_mutation() {
    fuzz(Target::Params, 3_000);
}

#[test]
fn node_command_lines_survive_mutation() {
    fuzz(Target::RosArgs, 5_000);
}

#[test]
fn control_networks_survive_mutation() {
    fuzz(Target::ControlOnnx, 1_000);
}

#[test]
fn perception_networks_survive_mutation() {
    fuzz(Target::PerceptionOnnx, 200);
}

#[test]
fn sim_control_requests_survive_mutation() {
    fuzz(Target::SimControl, 2_000);
}

#[test]
fn security_policies_survive_mutation() {
    fuzz(Target::SecurityPolicy, 5_000);
}

#[test]
fn rollout_requests_and_results_survive_mutation() {
    fuzz(Target::Rollout, 1_000);
}
