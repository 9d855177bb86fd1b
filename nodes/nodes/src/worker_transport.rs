//! The supervisor's way to its rollout workers over DDS (`rollouts:=workers`):
//! an `oil_train::workers::WorkerTransport` that publishes each job on
//! `/oil/rollout/requests`, each network on `/control_model` (latched, so a
//! worker that joins later gets the current one), and hears the workers'
//! announcements and results while it waits in the node's executor —
//! answering the supervisor's parameter services meanwhile. It counts the
//! messages and their CDR bytes both ways, for `oil bench rollouts`.

use crate::publish_model::ModelRelease;
use crate::rollout_messages;
use oil_core::VehicleKind;
use oil_learn::MlpPolicy;
use oil_msgs::oil_msgs::{ControlModel, RolloutRequest, RolloutResult, RolloutWorker};
use oil_msgs::std_msgs::Header;
use oil_msgs::topics;
use oil_ros::executor::drain;
use oil_ros::{Executor, ParameterServices, ParameterTable, RosNode, Wake};
use oil_ros::{Publisher, Subscription};
use oil_train::workers::{JobError, RolloutJob, WorkerMessage, WorkerTransport};
use oil_train::WorldError;
use std::cell::RefCell;
use std::rc::Rc;
use std::time::Instant;

/// Messages and bytes exchanged with the workers.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct TransportCounts {
    /// Requests published.
    pub requests: u64,
    /// Their CDR bytes.
    pub request_bytes: u64,
    /// Results received (duplicates included).
    pub results: u64,
    /// Their CDR bytes.
    pub result_bytes: u64,
    /// Announcements received.
    pub announcements: u64,
    /// Messages that could not be read.
    pub unreadable: u64,
}

/// See the module doc.
pub struct DdsWorkers {
    vehicle: VehicleKind,
    requests: Publisher<RolloutRequest>,
    results: Subscription<RolloutResult>,
    workers: Subscription<RolloutWorker>,
    models: Publisher<ControlModel>,
    exec: Executor,
    on_model: Box<dyn FnMut(&ControlModel)>,
    parameters: Option<(ParameterServices, ParameterTable)>,
    counts: Rc<RefCell<TransportCounts>>,
}

impl DdsWorkers {
    /// Joins the graph through `node`; `on_model` sees every network before it is published.
    pub fn new(
        node: &mut RosNode,
        vehicle: VehicleKind,
        mut exec: Executor,
        on_model: Box<dyn FnMut(&ControlModel)>,
        counts: Rc<RefCell<TransportCounts>>,
    ) -> Result<DdsWorkers, crate::NodeError> {
        let mut results = node.subscribe_to::<RolloutResult>(&topics::ROLLOUT_RESULTS)?;
        let mut workers = node.subscribe_to::<RolloutWorker>(&topics::ROLLOUT_WORKERS)?;
        exec.watch(&mut results)?;
        exec.watch(&mut workers)?;
        Ok(DdsWorkers {
            vehicle,
            requests: node.publish_on(&topics::ROLLOUT_REQUESTS)?,
            models: node.publish_on(&topics::CONTROL_MODEL)?,
            results,
            workers,
            exec,
            on_model,
            parameters: None,
            counts,
        })
    }

    /// Answers `services` (the supervisor's, read only) from `table` while it waits.
    pub fn serving(mut self, services: ParameterServices, table: ParameterTable) -> DdsWorkers {
        self.parameters = Some((services, table));
        self
    }

    fn take(&mut self) -> Vec<WorkerMessage> {
        if let Some((services, table)) = &mut self.parameters {
            services.serve(table, &mut |_| Err("the supervisor's parameters take effect when it starts".into()));
        }
        let mut out = Vec::new();
        let vehicle = self.vehicle;
        let mut counts = self.counts.borrow_mut();
        let mut bad = 0;
        drain(
            || self.workers.take(),
            |(m, _)| {
                counts.announcements += 1;
                out.extend(rollout_messages::announcement(&m).map(WorkerMessage::Announce));
            },
            &mut bad,
        );
        drain(
            || self.results.take(),
            |(r, _)| {
                counts.results += 1;
                counts.result_bytes += rollout_messages::result_len(&r) as u64;
                let outcome: Result<_, JobError> = rollout_messages::outcome(&r, vehicle);
                out.push(WorkerMessage::Result { worker: r.worker, job: r.job_id, outcome });
            },
            &mut bad,
        );
        counts.unreadable += bad;
        out
    }
}

impl WorkerTransport for DdsWorkers {
    fn publish_model(&mut self, policy: &MlpPolicy, version: u32) -> Result<(), WorldError> {
        let model = ModelRelease::trained(policy.weights(), self.vehicle, version)
            .map_err(|e| WorldError::Failed(format!("exporting the network: {e}")))?
            .message(version, crate::wall_clock());
        (self.on_model)(&model);
        self.models.publish(model).map_err(|e| WorldError::Failed(format!("publishing the model: {e}")))
    }

    fn send(&mut self, worker: &str, job: &RolloutJob) -> Result<(), WorldError> {
        let r = rollout_messages::request(job, worker, Header::new(crate::wall_clock(), "")).map_err(WorldError::Failed)?;
        let mut counts = self.counts.borrow_mut();
        counts.requests += 1;
        counts.request_bytes += rollout_messages::request_len(&r) as u64;
        // A request lost here is sent again after its timeout.
        if let Err(e) = self.requests.publish(r) {
            tracing::warn!(error = %e, worker, "rollout request not sent");
        }
        Ok(())
    }

    fn receive(&mut self, until: Instant) -> Result<Vec<WorkerMessage>, WorldError> {
        loop {
            let out = self.take();
            if !out.is_empty() || Instant::now() >= until {
                return Ok(out);
            }
            match self.exec.wait(Some(until)) {
                Ok(Wake::Stop) => return Err(WorldError::Stopped),
                Ok(_) => {}
                Err(e) => return Err(WorldError::Failed(e.to_string())),
            }
        }
    }
}
