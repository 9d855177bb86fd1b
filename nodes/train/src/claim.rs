//! The paper's comparison as a plan and a verdict: which learners
//! `oil reproduce` trains ([`plan`]: BC and DAgger from the best teacher and
//! from all, DDPG, OIL from the best and from all, the ablations), and
//! whether the claim holds on a set of tracks ([`claim`]: OIL (all) beats
//! every teacher on both metrics of the track average, and no baseline is
//! better than it on both).

use crate::Algorithm;
use oil_sim::protocol::{beats, mean_score, EpisodeResult, TrackScore};

/// One learner to train.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// Its name in the tables (`oil_all`, `dagger_best`, `oil_N60`, ...).
    pub name: String,
    /// How it learns.
    pub algo: Algorithm,
    /// `all`, `none` or teacher numbers (`3`, `1,3,4`).
    pub teachers: String,
    /// OIL's N for an ablation; none = the configured one.
    pub rollout_steps: Option<usize>,
    /// An ablation: in the tables, not a baseline the claim is judged against.
    pub ablation: bool,
}

impl Job {
    /// A job named `name`.
    pub fn new(name: &str, algo: Algorithm, teachers: &str, rollout_steps: Option<usize>, ablation: bool) -> Job {
        Job { name: name.into(), algo, teachers: teachers.into(), rollout_steps, ablation }
    }
}

/// The paper's learners, with `best` the best teacher's number; DDPG and the
/// ablations (N in {60, 180, 300, 600}, teachers {1, 3, 4}) when asked for.
pub fn plan(best: usize, ddpg: bool, ablations: bool) -> Vec<Job> {
    let best = best.to_string();
    let mut jobs = vec![
        Job::new("bc_best", Algorithm::Bc, &best, None, false),
        Job::new("bc_all", Algorithm::Bc, "all", None, false),
        Job::new("dagger_best", Algorithm::Dagger, &best, None, false),
        Job::new("dagger_all", Algorithm::Dagger, "all", None, false),
    ];
    if ddpg {
        jobs.push(Job::new("ddpg", Algorithm::Ddpg, "none", None, false));
    }
    jobs.extend([Job::new("oil_best", Algorithm::Oil, &best, None, false), Job::new("oil_all", Algorithm::Oil, "all", None, false)]);
    if ablations {
        for n in [60, 180, 300, 600] {
            jobs.push(Job::new(&format!("oil_N{n}"), Algorithm::Oil, "all", Some(n), true));
        }
        jobs.push(Job::new("oil_teachers_1_3_4", Algorithm::Oil, "1,3,4", None, true));
    }
    jobs
}

/// The claim on one set of tracks (issue 22's reading of the paper's).
#[derive(Debug, Clone, PartialEq)]
pub struct Claim {
    /// Teachers OIL (all) does not beat on both metrics.
    pub teachers_not_beaten: Vec<String>,
    /// Baselines better than OIL (all) on both metrics.
    pub dominated_by: Vec<String>,
    /// Baselines OIL (all) does not beat on both metrics (the strictest
    /// reading: better than every policy on both).
    pub baselines_not_beaten: Vec<String>,
    /// No OIL (all) run to judge.
    pub missing: bool,
}

impl Claim {
    /// OIL (all) beats every teacher and no baseline beats it.
    pub fn holds(&self) -> bool {
        !self.missing && self.teachers_not_beaten.is_empty() && self.dominated_by.is_empty()
    }

    /// OIL (all) beats every teacher on both metrics.
    pub fn beats_every_teacher(&self) -> bool {
        !self.missing && self.teachers_not_beaten.is_empty()
    }

    /// The verdict for `seed` as one line; `on` names the track set (", 4 unseen tracks").
    pub fn line(&self, seed: u64, on: &str) -> String {
        if self.missing {
            return format!("seed {seed}{on}: no OIL (all teachers) run to judge");
        }
        let list = |v: &[String]| if v.is_empty() { String::new() } else { format!(" (not: {})", v.join(", ")) };
        let yes = |b: bool| if b { "yes" } else { "no" };
        format!(
            "seed {seed}{on}: OIL (all teachers) beats every teacher on both metrics: {}{}; no baseline better on both: {}{} => claim {}; better than every baseline on both too: {}{}",
            yes(self.beats_every_teacher()),
            list(&self.teachers_not_beaten),
            yes(self.dominated_by.is_empty()),
            list(&self.dominated_by),
            if self.holds() { "holds" } else { "does not hold" },
            yes(self.baselines_not_beaten.is_empty()),
            list(&self.baselines_not_beaten),
        )
    }
}

/// Judges the claim from every policy's runs on one track set: `jobs` says
/// which are ablations, `teacher_names` which are teachers.
pub fn claim(all: &[(String, Vec<EpisodeResult>)], jobs: &[Job], teacher_names: &[&str]) -> Claim {
    let means: Vec<(String, TrackScore)> = all
        .iter()
        .filter(|(n, _)| !jobs.iter().any(|j| j.ablation && &j.name == n))
        .filter_map(|(n, r)| mean_score(&r.iter().map(|e| e.score.clone()).collect::<Vec<_>>()).map(|m| (n.clone(), m)))
        .collect();
    let Some(oil) = means.iter().find(|(n, _)| n == "oil_all").map(|(_, m)| m.clone()) else {
        return Claim { teachers_not_beaten: Vec::new(), dominated_by: Vec::new(), baselines_not_beaten: Vec::new(), missing: true };
    };
    let others = means.iter().filter(|(n, _)| n != "oil_all");
    let (teachers, baselines): (Vec<_>, Vec<_>) = others.partition(|(n, _)| teacher_names.contains(&n.as_str()));
    let names = |v: Vec<&(String, TrackScore)>| v.into_iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
    Claim {
        teachers_not_beaten: names(teachers.iter().copied().filter(|(_, t)| !beats(&oil, t)).collect()),
        dominated_by: names(baselines.iter().copied().filter(|(_, b)| beats(b, &oil)).collect()),
        baselines_not_beaten: names(baselines.iter().copied().filter(|(_, b)| !beats(&oil, b)).collect()),
        missing: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(name: &str, error_m: f64, time_s: f64) -> (String, Vec<EpisodeResult>) {
        let score = TrackScore::Car { name: "t".into(), error_m, time_s, resets: 0 };
        let r = EpisodeResult { score, trajectory: Vec::new(), steps: 0, rejected_commands: 0, terminals: Vec::new(), gates: Vec::new() };
        (name.to_string(), vec![r])
    }

    #[test]
    fn the_claim_needs_every_teacher_beaten_and_no_baseline_better_on_both() {
        let jobs =
            vec![Job::new("dagger_all", Algorithm::Dagger, "all", None, false), Job::new("oil_N60", Algorithm::Oil, "all", Some(60), true)];
        let teachers = ["teacher1", "teacher2"];
        let mut all =
            vec![run("teacher1", 0.13, 66.0), run("teacher2", 0.47, 53.5), run("oil_all", 0.10, 51.3), run("dagger_all", 0.24, 45.4)];
        all.push(run("oil_N60", 0.01, 10.0)); // an ablation is not a baseline
        let c = claim(&all, &jobs, &teachers);
        assert!(c.holds() && c.beats_every_teacher(), "{c:?}");
        assert_eq!(c.baselines_not_beaten, ["dagger_all"], "faster, less precise: not dominated, not beaten");
        assert!(c.line(0, "").contains("claim holds"));
        // a baseline better on both breaks it
        all[3] = run("dagger_all", 0.09, 45.4);
        let c = claim(&all, &jobs, &teachers);
        assert!(!c.holds() && c.beats_every_teacher() && c.dominated_by == ["dagger_all"], "{c:?}");
        // so does a teacher not beaten on both
        all[3] = run("dagger_all", 0.24, 45.4);
        all[1] = run("teacher2", 0.47, 50.0);
        let c = claim(&all, &jobs, &teachers);
        assert!(!c.holds() && c.teachers_not_beaten == ["teacher2"], "{c:?}");
        assert!(claim(&all[..2], &jobs, &teachers).missing);
    }

    #[test]
    fn the_plan_has_the_papers_learners_and_the_ablations_only_when_asked() {
        let names = |jobs: Vec<Job>| jobs.into_iter().map(|j| j.name).collect::<Vec<_>>();
        assert_eq!(names(plan(3, false, false)), ["bc_best", "bc_all", "dagger_best", "dagger_all", "oil_best", "oil_all"]);
        let full = plan(3, true, true);
        assert_eq!(full.len(), 12);
        assert!(full.iter().filter(|j| j.ablation).all(|j| j.algo == Algorithm::Oil));
        assert_eq!(full.iter().find(|j| j.name == "dagger_best").unwrap().teachers, "3");
    }
}
