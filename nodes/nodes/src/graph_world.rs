//! OIL's world over a ROS 2 graph: what the supervisor node trains in when
//! `-p rollouts:=graph`. The simulator, the PID teachers and the control node
//! are other nodes; this world
//!
//! * keeps s1 in the simulator (`/sim/control` snapshot / restore / reset,
//!   answered on `/sim/control_result`);
//! * lets one driver at a time reach the simulator: every teacher
//!   (`/teacher_K/cmd`) and the control node (`/control/cmd`) answer every
//!   frame, and the world forwards the driver's command for that frame to
//!   `/cmd` (lockstep: the simulator steps on it);
//! * scores the trajectory from `/sim/step`;
//! * labels the learner's states with t*'s own commands on them: after a
//!   restore the clock skips ahead, every teacher restarts its PID state on
//!   the gap and sees the learner's frames in order — the same shadowing the
//!   in-process world does;
//! * hands each new network to the control node as an oil_msgs/ControlModel
//!   and waits until `/control/model_status` says it drives.
//!
//! Everything is matched by stamp, and stamps never repeat (the simulator's
//! clock skips ahead on a restore), so a late message of an earlier rollout
//! can never be taken for one of this rollout.

use crate::command_topics::{CommandPub, CommandSub};
use crate::publish_model::ModelRelease;
use oil_core::{Command, Observation, VehicleKind};
use oil_learn::MlpPolicy;
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::nav_msgs::{Odometry, Path};
use oil_msgs::oil_msgs::{ControlModel, ModelStatus, SimControl, SimControlResult, SimStep};
use oil_msgs::std_msgs::Header;
use oil_msgs::topics;
use oil_ros::executor::drain;
use oil_ros::{convert, RosNode};
use oil_ros::{Executor, ParameterServices, ParameterTable, Wake};
use oil_ros::{Publisher, Subscription};
use oil_sim::StepInfo;
use oil_train::{Drive, Driver, OilWorld, WorldError};
use std::cell::RefCell;
use std::collections::BTreeMap;
use std::rc::Rc;
use std::time::{Duration, Instant};

/// The simulator's slot for s1.
const S1: u32 = 1;
/// A request not answered within this long is sent again (the simulator answers a repeat without redoing it).
const RESEND: Duration = Duration::from_millis(500);

/// The graph's topics, as this world uses them.
struct Topics {
    requests: Publisher<SimControl>,
    results: Subscription<SimControlResult>,
    paths: Subscription<Path>,
    odoms: Subscription<Odometry>,
    steps: Subscription<SimStep>,
    teachers: Vec<CommandSub>,
    learner: CommandSub,
    drive: CommandPub,
    models: Publisher<ControlModel>,
    model_status: Subscription<ModelStatus>,
}

/// Messages received, by stamp, until they are used or too old.
#[derive(Default)]
struct Inbox {
    paths: BTreeMap<Time, Path>,
    odoms: BTreeMap<Time, Odometry>,
    steps: BTreeMap<Time, SimStep>,
    /// Per teacher, then the learner last.
    commands: Vec<BTreeMap<Time, Command>>,
    results: BTreeMap<u32, SimControlResult>,
    model_status: BTreeMap<u32, ModelStatus>,
    /// Nothing older than this is kept.
    floor: Time,
}

/// Counts for the supervisor's summary.
#[derive(Debug, Default, Clone, serde::Serialize)]
pub struct GraphCounts {
    /// Steps driven over the graph.
    pub steps: u64,
    /// Requests to the simulator.
    pub requests: u64,
    /// Networks the control node swapped in.
    pub models: u64,
    /// Seconds spent waiting for the graph.
    pub wait_s: f64,
}

/// Who takes part and how long to wait for them.
pub struct GraphPlan {
    /// The teachers' node numbers (`/teacher_K/cmd`), in the run's teacher order.
    pub teacher_ids: Vec<usize>,
    /// The training tracks (committed names), driven lap after lap in turn.
    pub tracks: Vec<String>,
    /// How long to wait for any node's answer.
    pub timeout: Duration,
}

/// OIL's world over DDS.
pub struct GraphWorld {
    vehicle: VehicleKind,
    topics: Topics,
    /// The teachers' node numbers, for messages.
    teacher_ids: Vec<usize>,
    inbox: Inbox,
    /// The training tracks, laps in turn.
    tracks: Vec<String>,
    laps: usize,
    /// Where s1 is along its lap, and the lap's length (none before the first round).
    s1: Option<(f64, f64)>,
    next_request: u32,
    timeout: Duration,
    exec: Executor,
    unreadable: u64,
    on_model: Box<dyn FnMut(&ControlModel)>,
    counts: Rc<RefCell<GraphCounts>>,
    /// The supervisor's parameter services, answered while it waits (read only).
    parameters: Option<(ParameterServices, ParameterTable)>,
}

impl GraphWorld {
    /// Joins the graph through `node` as `plan` says. `on_model` sees every
    /// network before it is published.
    pub fn new(
        node: &mut RosNode,
        vehicle: VehicleKind,
        plan: GraphPlan,
        mut exec: Executor,
        on_model: Box<dyn FnMut(&ControlModel)>,
        counts: Rc<RefCell<GraphCounts>>,
    ) -> Result<GraphWorld, crate::NodeError> {
        let GraphPlan { teacher_ids, tracks, timeout } = plan;
        let teachers =
            teacher_ids.iter().map(|k| CommandSub::new(node, vehicle, &topics::teacher_cmd(*k))).collect::<Result<Vec<_>, _>>()?;
        let mut topics = Topics {
            requests: node.publish_on(&topics::SIM_CONTROL)?,
            results: node.subscribe_to(&topics::SIM_CONTROL_RESULT)?,
            paths: node.subscribe_to(&topics::WAYPOINTS)?,
            odoms: node.subscribe_to(&topics::ODOM)?,
            steps: node.subscribe_to(&topics::SIM_STEP)?,
            learner: CommandSub::new(node, vehicle, topics::CONTROL_CMD.name)?,
            drive: CommandPub::new(node, vehicle, topics::CMD.name)?,
            models: node.publish_on(&topics::CONTROL_MODEL)?,
            model_status: node.subscribe_to(&topics::CONTROL_MODEL_STATUS)?,
            teachers,
        };
        exec.watch(&mut topics.results)?;
        exec.watch(&mut topics.paths)?;
        exec.watch(&mut topics.odoms)?;
        exec.watch(&mut topics.steps)?;
        exec.watch(&mut topics.model_status)?;
        for sub in topics.teachers.iter_mut().chain(std::iter::once(&mut topics.learner)) {
            sub.watch(&mut exec)?;
        }
        let inbox = Inbox { commands: vec![BTreeMap::new(); teacher_ids.len() + 1], ..Inbox::default() };
        Ok(GraphWorld {
            vehicle,
            topics,
            teacher_ids,
            inbox,
            tracks,
            laps: 0,
            s1: None,
            next_request: 1,
            timeout,
            exec,
            unreadable: 0,
            on_model,
            counts,
            parameters: None,
        })
    }

    /// Answers `services` (the supervisor's, read only) from `table` while it waits on the graph.
    pub fn serving(mut self, services: ParameterServices, table: ParameterTable) -> GraphWorld {
        self.parameters = Some((services, table));
        self
    }

    /// Moves everything waiting into the inbox.
    fn pump(&mut self) {
        if let Some((services, table)) = &mut self.parameters {
            services.serve(table, &mut |_| Err("the supervisor's parameters take effect when it starts".into()));
        }
        let (t, inbox, bad) = (&self.topics, &mut self.inbox, &mut self.unreadable);
        let health = self.exec.health();
        let floor = inbox.floor;
        drain(
            || t.paths.take(),
            |(p, _)| {
                if p.header.stamp >= floor {
                    inbox.paths.insert(p.header.stamp, p);
                }
            },
            bad,
        );
        drain(
            || t.odoms.take(),
            |(o, _)| {
                if o.header.stamp >= floor {
                    inbox.odoms.insert(o.header.stamp, o);
                }
            },
            bad,
        );
        drain(
            || t.steps.take(),
            |(s, _)| {
                if s.header.stamp >= floor {
                    inbox.steps.insert(s.header.stamp, s);
                }
            },
            bad,
        );
        for (k, sub) in t.teachers.iter().chain(std::iter::once(&t.learner)).enumerate() {
            for (c, stamp) in sub.drain(bad, health) {
                if stamp >= floor {
                    inbox.commands[k].insert(stamp, c);
                }
            }
        }
        drain(
            || t.results.take(),
            |(r, _)| {
                inbox.results.insert(r.request_id, r);
            },
            bad,
        );
        drain(
            || t.model_status.take(),
            |(m, _)| {
                inbox.model_status.insert(m.version, m);
            },
            bad,
        );
    }

    /// Forgets everything stamped before `floor`.
    fn raise_floor(&mut self, floor: Time) {
        let i = &mut self.inbox;
        i.floor = floor;
        i.paths = i.paths.split_off(&floor);
        i.odoms = i.odoms.split_off(&floor);
        i.steps = i.steps.split_off(&floor);
        for c in &mut i.commands {
            *c = c.split_off(&floor);
        }
    }

    /// Polls the graph until `ready` gives a value; `what` names it in the timeout error.
    fn wait<T>(&mut self, what: &str, timeout: Duration, mut ready: impl FnMut(&mut GraphWorld) -> Option<T>) -> Result<T, WorldError> {
        let start = Instant::now();
        loop {
            self.pump();
            if let Some(v) = ready(self) {
                self.counts.borrow_mut().wait_s += start.elapsed().as_secs_f64();
                return Ok(v);
            }
            if start.elapsed() > timeout {
                return Err(WorldError::Failed(format!("no {what} within {:.1} s", timeout.as_secs_f64())));
            }
            match self.exec.wait(Some(start + timeout)) {
                Ok(Wake::Stop) => return Err(WorldError::Stopped),
                Ok(_) => {}
                Err(e) => return Err(WorldError::Failed(e.to_string())),
            }
        }
    }

    /// Sends a request to the simulator and waits for its answer.
    fn request(&mut self, op: &str, track: &str) -> Result<SimControlResult, WorldError> {
        let id = self.next_request;
        self.next_request += 1;
        self.counts.borrow_mut().requests += 1;
        let req =
            SimControl { header: Header::default(), request_id: id, op: op.into(), snapshot_id: S1, track: track.into(), progress_m: 0.0 };
        let start = Instant::now();
        let timeout = self.timeout;
        loop {
            if let Err(e) = self.topics.requests.publish(req.clone()) {
                tracing::warn!(error = %e, "simulator request not sent");
            }
            let answer = self.wait(&format!("answer to `{op}` from the simulator"), RESEND, |w| w.inbox.results.remove(&id));
            // Answers to resent requests that came late are of no use any more.
            self.inbox.results.retain(|k, _| *k > id);
            match answer {
                Ok(r) if r.ok => return Ok(r),
                Ok(r) => return Err(WorldError::Failed(format!("the simulator refused `{op}`: {}", r.message))),
                Err(WorldError::Failed(_)) if start.elapsed() < timeout => continue,
                Err(e) => return Err(e),
            }
        }
    }

    /// Restores s1; returns the stamp of its first frame.
    fn restore(&mut self) -> Result<Time, WorldError> {
        let r = self.request("restore", "")?;
        self.raise_floor(r.header.stamp);
        Ok(r.header.stamp)
    }

    /// What did not arrive for the frame stamped `stamp`, for a timeout error.
    fn missing(&self, stamp: Time, by: usize, label_with: Option<usize>, timeout: Duration) -> String {
        let i = &self.inbox;
        let name = |k: usize| {
            if k == self.topics.teachers.len() {
                "the control node (/control/cmd)".to_string()
            } else {
                format!("teacher_{0} (/teacher_{0}/cmd)", self.teacher_ids[k])
            }
        };
        let mut gone = Vec::new();
        if !i.paths.contains_key(&stamp) {
            gone.push("the simulator (/waypoints)".to_string());
        }
        if !i.odoms.contains_key(&stamp) {
            gone.push("the simulator (/odom)".to_string());
        }
        for k in std::iter::once(by).chain(label_with) {
            if !i.commands[k].contains_key(&stamp) {
                gone.push(name(k));
            }
        }
        format!("frame at {:.3} s: nothing from {} within {:.1} s", stamp.as_secs_f64(), gone.join(", "), timeout.as_secs_f64())
    }

    /// The source index of `driver` in the inbox.
    fn source(&self, driver: Driver) -> usize {
        match driver {
            Driver::Teacher(k) => k,
            Driver::Learner => self.topics.teachers.len(),
        }
    }

    /// `driver` drives from the frame stamped `first` for up to `steps`
    /// steps (to a terminal state at most), optionally labelled.
    fn drive_from(&mut self, first: Time, driver: Driver, steps: usize, label_with: Option<usize>) -> Result<Drive, WorldError> {
        let by = self.source(driver);
        let timeout = self.timeout;
        let mut drive = Drive::default();
        let mut stamp = first;
        for i in 0..steps {
            let (path, odom, cmd, label) = match self.wait("frame and commands", timeout, |w| {
                let i = &w.inbox;
                let ready = i.paths.contains_key(&stamp)
                    && i.odoms.contains_key(&stamp)
                    && i.commands[by].contains_key(&stamp)
                    && label_with.is_none_or(|k| i.commands[k].contains_key(&stamp));
                if !ready {
                    return None;
                }
                let label = label_with.and_then(|k| w.inbox.commands[k].get(&stamp).copied());
                Some((w.inbox.paths.remove(&stamp)?, w.inbox.odoms.remove(&stamp)?, w.inbox.commands[by].remove(&stamp)?, label))
            }) {
                Err(WorldError::Failed(_)) => return Err(WorldError::Failed(self.missing(stamp, by, label_with, timeout))),
                other => other?,
            };
            self.topics.drive.send(&cmd, stamp, self.exec.health());
            if let Some(a) = label {
                let obs: Observation =
                    convert::observation(&path, &odom).map_err(|e| WorldError::Failed(format!("the simulator's own waypoints: {e}")))?;
                drive.labels.push((obs, a));
            }
            let step = self.wait("step result", timeout, |w| w.inbox.steps.remove(&stamp))?;
            drive.stats.push(&step_info(&step));
            self.counts.borrow_mut().steps += 1;
            if step.terminal || i + 1 == steps {
                break;
            }
            // The next frame is the first one after this stamp.
            let after = stamp;
            stamp = self.wait("next frame", timeout, |w| {
                let next = w.inbox.paths.range(after..).map(|(t, _)| *t).find(|t| *t > after)?;
                Some(next)
            })?;
            self.raise_floor(stamp);
        }
        Ok(drive)
    }
}

impl OilWorld for GraphWorld {
    fn teachers(&self) -> usize {
        self.topics.teachers.len()
    }

    fn begin_round(&mut self) -> Result<(), WorldError> {
        if self.tracks.is_empty() {
            return Err(WorldError::Failed("no training tracks".into()));
        }
        let lap_over = self.s1.is_none_or(|(progress, lap)| progress >= lap);
        if lap_over {
            let track = self.tracks[self.laps % self.tracks.len()].clone();
            self.laps += 1;
            self.request("reset", &track)?;
            let r = self.request("snapshot", "")?;
            self.s1 = Some((r.progress_m, r.lap_length_m));
            tracing::info!(track = %track, "lap started");
        }
        Ok(())
    }

    fn set_learner(&mut self, policy: &MlpPolicy, version: u32) -> Result<(), WorldError> {
        let model = ModelRelease::trained(policy.weights(), self.vehicle, version)
            .map_err(|e| WorldError::Failed(format!("exporting the network: {e}")))?
            .message(version, Time::default());
        (self.on_model)(&model);
        if let Err(e) = self.topics.models.publish(model) {
            return Err(WorldError::Failed(format!("publishing the model: {e}")));
        }
        let status = self
            .wait(&format!("model status for v{version} from the control node"), self.timeout, |w| w.inbox.model_status.remove(&version))?;
        if !status.active {
            return Err(WorldError::Failed(format!("the control node refused model v{version}: {}", status.message)));
        }
        self.inbox.model_status.retain(|v, _| *v > version);
        self.counts.borrow_mut().models += 1;
        Ok(())
    }

    fn rollout(&mut self, driver: Driver, steps: usize, label_with: Option<usize>) -> Result<Drive, WorldError> {
        let first = self.restore()?;
        self.drive_from(first, driver, steps, label_with)
    }

    fn act(&mut self, steps: usize) -> Result<u64, WorldError> {
        let first = self.restore()?;
        let d = self.drive_from(first, Driver::Learner, steps, None)?;
        let r = self.request("snapshot", "")?;
        self.s1 = Some((r.progress_m, r.lap_length_m));
        Ok(d.stats.steps as u64)
    }
}

/// A `/sim/step` message as the simulator library's step record.
fn step_info(step: &SimStep) -> StepInfo {
    StepInfo {
        terminal: step.terminal,
        reason: None,
        error_m: step.error_m,
        progress_m: step.progress_m,
        forward_speed: step.forward_speed,
        rejected: None,
    }
}
