//! The rollout workers' messages and the jobs they carry: an
//! `oil_train::workers` job as an oil_msgs/RolloutRequest and back, a
//! result as an oil_msgs/RolloutResult and back, an announcement as an
//! oil_msgs/RolloutWorker. s1 travels as MessagePack (the simulator's state
//! has no ROS message); the labelled states and commands as float arrays, and
//! everything OIL's return is computed from in typed fields. Decoding checks
//! what came from outside and says what is wrong.

use oil_core::{Command, Observation, VehicleKind};
use oil_msgs::oil_msgs::{RolloutRequest, RolloutResult, RolloutWorker};
use oil_msgs::std_msgs::Header;
use oil_sim::reward::TrajectoryStats;
use oil_sim::SimState;
use oil_train::workers::{Announcement, JobDriver, JobError, RolloutJob, RolloutOutcome};

/// `job` for `worker`, stamped `header`.
pub fn request(job: &RolloutJob, worker: &str, header: Header) -> Result<RolloutRequest, String> {
    let (teacher, model_version) = match job.driver {
        JobDriver::Teacher(k) => (u8::try_from(k).map_err(|_| format!("teacher {k}"))?, 0),
        JobDriver::Learner(v) => (0, v),
    };
    let label_with = job.label_with.iter().map(|k| u8::try_from(*k).map_err(|_| format!("teacher {k}"))).collect::<Result<_, _>>()?;
    Ok(RolloutRequest {
        header,
        worker: worker.into(),
        job_id: job.id,
        track: job.track.clone(),
        snapshot: rmp_serde::to_vec(&job.s1).map_err(|e| format!("s1: {e}"))?,
        teacher,
        model_version,
        steps: u32::try_from(job.steps).map_err(|_| format!("{} steps", job.steps))?,
        label_with,
    })
}

/// Most steps a request may ask for (an hour of simulation at 60 Hz): a
/// larger number is a damaged request, not a rollout.
pub const MAX_STEPS: u32 = 216_000;

/// The job in a request, checked.
pub fn job(r: &RolloutRequest) -> Result<RolloutJob, String> {
    let s1: SimState = rmp_serde::from_slice(&r.snapshot).map_err(|e| format!("job {}: s1 is not a simulator state: {e}", r.job_id))?;
    if r.steps > MAX_STEPS {
        return Err(format!("job {}: {} steps, at most {MAX_STEPS}", r.job_id, r.steps));
    }
    let driver = match r.teacher {
        0 => JobDriver::Learner(r.model_version),
        k => JobDriver::Teacher(k as usize),
    };
    let label_with = r.label_with.iter().map(|k| *k as usize).collect();
    Ok(RolloutJob { id: r.job_id, track: r.track.clone(), s1, driver, steps: r.steps as usize, label_with })
}

/// `worker`'s answer to job `job_id`, stamped `header`.
pub fn result(worker: &str, job_id: u64, outcome: &Result<RolloutOutcome, JobError>, header: Header) -> RolloutResult {
    let base = RolloutResult { header, worker: worker.into(), job_id, ..RolloutResult::default() };
    let o = match outcome {
        Err(e) => return RolloutResult { ok: false, message: e.to_string(), ..base },
        Ok(o) => o,
    };
    // The states travel only with their labels.
    let states = if o.labels.is_empty() { Vec::new() } else { o.observations.iter().flat_map(|s| s.to_array()).collect() };
    let labels = o.labels.iter().flatten().flat_map(|c| c.to_vec()).collect();
    RolloutResult {
        ok: true,
        steps: o.stats.steps as u32,
        progress_m: o.stats.progress_m,
        error_sum_m: o.stats.error_sum_m,
        forward_speed_sum: o.stats.forward_speed_sum,
        terminal: o.stats.terminal,
        states,
        labels,
        ..base
    }
}

/// The outcome a result for a `vehicle` job carries, checked (a worker's refusal is a [`JobError::Refused`]).
pub fn outcome(r: &RolloutResult, vehicle: VehicleKind) -> Result<RolloutOutcome, JobError> {
    let refused = |why: String| JobError::Refused(format!("job {}: {why}", r.job_id));
    if !r.ok {
        return Err(JobError::Refused(r.message.clone()));
    }
    let stats = TrajectoryStats {
        steps: r.steps as usize,
        progress_m: r.progress_m,
        error_sum_m: r.error_sum_m,
        forward_speed_sum: r.forward_speed_sum,
        terminal: r.terminal,
    };
    if !stats.is_finite() {
        return Err(refused("non-finite trajectory statistics".into()));
    }
    if r.states.is_empty() && r.labels.is_empty() {
        return Ok(RolloutOutcome { stats, observations: Vec::new(), labels: Vec::new() });
    }
    let (n, per_command) = (stats.steps, vehicle.command_len());
    if r.states.len() != n * Observation::LEN {
        return Err(refused(format!("{} state values for {n} steps of {} each", r.states.len(), Observation::LEN)));
    }
    if n == 0 || r.labels.is_empty() || !r.labels.len().is_multiple_of(n * per_command) {
        return Err(refused(format!("{} label values for {n} states of {per_command}-value {vehicle} commands", r.labels.len())));
    }
    let observations = r
        .states
        .chunks_exact(Observation::LEN)
        .map(|c| c.try_into().map(Observation::from_array).map_err(|_| refused("a short state".into())))
        .collect::<Result<Vec<_>, _>>()?;
    let labels = r
        .labels
        .chunks_exact(n * per_command)
        .map(|set| set.chunks_exact(per_command).map(|c| Command::from_slice(vehicle, c).map_err(|e| refused(e.to_string()))).collect())
        .collect::<Result<Vec<Vec<Command>>, _>>()?;
    Ok(RolloutOutcome { stats, observations, labels })
}

/// The length of a message's CDR encoding (encapsulation header included),
/// computed from its fields: counting the bytes sent without encoding twice.
#[derive(Default)]
struct CdrLen(usize);

impl CdrLen {
    fn align(&mut self, n: usize) -> &mut Self {
        self.0 = self.0.div_ceil(n) * n;
        self
    }
    fn prim(&mut self, n: usize) -> &mut Self {
        self.align(n).0 += n;
        self
    }
    fn string(&mut self, s: &str) -> &mut Self {
        self.prim(4).0 += s.len() + 1;
        self
    }
    fn bytes(&mut self, n: usize) -> &mut Self {
        self.prim(4).0 += n;
        self
    }
    fn floats(&mut self, n: usize) -> &mut Self {
        self.prim(4).0 += 4 * n;
        self
    }
    fn header(&mut self, h: &Header) -> &mut Self {
        self.prim(4).prim(4).string(&h.frame_id)
    }
    fn total(&self) -> usize {
        4 + self.0
    }
}

/// The CDR length of `r`, as DDS sends it.
pub fn request_len(r: &RolloutRequest) -> usize {
    let mut n = CdrLen::default();
    n.header(&r.header)
        .string(&r.worker)
        .prim(8)
        .string(&r.track)
        .bytes(r.snapshot.len())
        .prim(1)
        .prim(4)
        .prim(4)
        .bytes(r.label_with.len());
    n.total()
}

/// The CDR length of `r`, as DDS sends it.
pub fn result_len(r: &RolloutResult) -> usize {
    let mut n = CdrLen::default();
    n.header(&r.header).string(&r.worker).prim(8).prim(1).string(&r.message).prim(4);
    n.prim(8).prim(8).prim(8).prim(1).floats(r.states.len()).floats(r.labels.len());
    n.total()
}

/// The announcement a RolloutWorker message makes (none for an unknown vehicle).
pub fn announcement(m: &RolloutWorker) -> Option<Announcement> {
    let vehicle: VehicleKind = m.vehicle.parse().ok()?;
    Some(Announcement { worker: m.worker.clone(), vehicle, config_digest: m.config_digest })
}

#[cfg(test)]
mod tests {
    use super::*;
    use oil_msgs::builtin_interfaces::Time;
    use oil_sim::{SimConfig, Simulator};

    fn sample_job() -> RolloutJob {
        let track = crate::tracks::load_tracks(VehicleKind::Car, &[], crate::tracks::Split::Train).unwrap().remove(0);
        let mut sim = Simulator::new(&track, SimConfig::for_vehicle(VehicleKind::Car));
        sim.step(Command::safe(VehicleKind::Car));
        RolloutJob { id: 9, track: track.name().into(), s1: sim.state(), driver: JobDriver::Learner(4), steps: 300, label_with: vec![1, 3] }
    }

    #[test]
    fn a_job_and_its_outcome_survive_their_messages_exactly() {
        let j = sample_job();
        let r = request(&j, "w1", Header::default()).unwrap();
        assert_eq!((r.teacher, r.model_version, r.label_with.as_slice()), (0, 4, [1u8, 3].as_slice()));
        let back = job(&oil_msgs::decode(&oil_msgs::encode(&r).unwrap()).unwrap()).unwrap();
        assert_eq!(format!("{back:?}"), format!("{j:?}"));
        assert_eq!(rmp_serde::to_vec(&back.s1).unwrap(), r.snapshot);
        let o = RolloutOutcome {
            stats: TrajectoryStats { steps: 2, progress_m: 1.25, error_sum_m: 0.1, forward_speed_sum: 3.0, terminal: true },
            observations: vec![Observation::default(); 2],
            labels: vec![vec![Command::safe(VehicleKind::Car); 2]; 2],
        };
        let m = result("w1", 9, &Ok(o.clone()), Header::default());
        assert_eq!(outcome(&oil_msgs::decode(&oil_msgs::encode(&m).unwrap()).unwrap(), VehicleKind::Car).unwrap(), o);
        let refused = result("w1", 9, &Err(JobError::ModelNotHeld { wanted: 4, held: None }), Header::default());
        assert_eq!(outcome(&refused, VehicleKind::Car).unwrap_err(), JobError::Refused("learner v4 not received (holding none)".into()));
    }

    #[test]
    fn the_computed_lengths_are_the_encodings_lengths() {
        let mut r = request(&sample_job(), "w1", Header::new(Time::from_secs_f64(3.5), "map")).unwrap();
        for worker in ["", "w", "w12", "a longer worker name"] {
            r.worker = worker.into();
            assert_eq!(request_len(&r), oil_msgs::encode(&r).unwrap().len(), "{worker:?}");
        }
        r.label_with = vec![1, 2, 3];
        assert_eq!(request_len(&r), oil_msgs::encode(&r).unwrap().len());
        let o = RolloutOutcome {
            observations: vec![Observation::default(); 3],
            labels: vec![vec![Command::safe(VehicleKind::Car); 3]],
            ..Default::default()
        };
        let mut m =
            result("w1", 9, &Ok(RolloutOutcome { stats: TrajectoryStats { steps: 3, ..Default::default() }, ..o }), Header::default());
        for message in ["", "x", "no track `y` here"] {
            m.message = message.into();
            assert_eq!(result_len(&m), oil_msgs::encode(&m).unwrap().len(), "{message:?}");
        }
    }

    #[test]
    fn damaged_requests_and_results_are_refused_with_the_reason() {
        let mut r = request(&sample_job(), "w1", Header::default()).unwrap();
        r.snapshot.truncate(r.snapshot.len() / 2);
        assert!(job(&r).unwrap_err().contains("job 9: s1 is not a simulator state"));
        let mut r = request(&sample_job(), "w1", Header::default()).unwrap();
        r.steps = u32::MAX;
        assert!(job(&r).unwrap_err().contains("at most 216000"));
        let o = RolloutOutcome {
            stats: TrajectoryStats { steps: 3, ..Default::default() },
            observations: vec![Observation::default(); 3],
            labels: vec![vec![Command::safe(VehicleKind::Car); 3]],
        };
        let good = result("w", 1, &Ok(o), Header::default());
        let err = outcome(&good, VehicleKind::Uav).unwrap_err().to_string();
        assert!(err.contains("job 1: 6 label values for 3 states of 4-value uav commands"), "{err}");
        let short = RolloutResult { states: good.states[1..].to_vec(), ..good.clone() };
        let err = outcome(&short, VehicleKind::Car).unwrap_err().to_string();
        assert!(err.contains("77 state values for 3 steps of 26 each"), "{err}");
        let nan = RolloutResult { progress_m: f64::NAN, ..good };
        assert!(outcome(&nan, VehicleKind::Car).unwrap_err().to_string().contains("non-finite"));
    }
}
