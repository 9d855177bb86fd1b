//! The simulator's ROS 2 services and its event topic, what a ROS user
//! reaches for beside `/sim/control`: `/sim/reset` (oil_msgs/srv/ResetVehicle:
//! a track, a place along it or a pose), `/sim/pause` (std_srvs/srv/SetBool)
//! and `/sim/step_frames` (oil_msgs/srv/StepFrames: a paused simulation
//! steps N frames, answered when they are stepped), and `/sim/events`
//! (oil_msgs/SimEvent: crashes and leaving the road, laps, resets, pauses).
//! A bad request is answered with the reason and changes nothing.

use crate::simulator::SimulatorNode;
use crate::NodeError;
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::geometry_msgs::Point;
use oil_msgs::oil_msgs::SimEvent;
use oil_msgs::services::{
    self, ResetVehicleRequest, ResetVehicleResponse, SetBoolRequest, SetBoolResponse, StepFramesRequest, StepFramesResponse,
};
use oil_msgs::std_msgs::Header;
use oil_msgs::topics;
use oil_ros::{Executor, RosNode, Srv};
use oil_ros::{Publisher, RequestId, Server};

/// The most frames one `/sim/step_frames` asks for (an hour at 60 Hz).
pub const MAX_STEP_FRAMES: u32 = 216_000;

/// A `/sim/step_frames` request being carried out.
struct Stepping {
    id: RequestId,
    asked: u32,
    left: u32,
}

/// The services, the event topic and the pause state; see the module doc.
pub struct SimServices {
    reset: Server<Srv<ResetVehicleRequest>, Srv<ResetVehicleResponse>>,
    pause: Server<Srv<SetBoolRequest>, Srv<SetBoolResponse>>,
    step: Server<Srv<StepFramesRequest>, Srv<StepFramesResponse>>,
    events: Publisher<SimEvent>,
    paused: bool,
    stepping: Option<Stepping>,
}

/// Takes every waiting request of `server`; unreadable ones are logged and skipped.
fn requests<
    Req: Clone + serde::Serialize + serde::de::DeserializeOwned + 'static,
    Resp: serde::Serialize + serde::de::DeserializeOwned + 'static,
>(
    server: &Server<Srv<Req>, Srv<Resp>>,
) -> Vec<(RequestId, Req)> {
    server.take_requests().into_iter().map(|(id, Srv(req))| (id, req)).collect()
}

fn reply<
    Req: Clone + serde::Serialize + serde::de::DeserializeOwned + 'static,
    Resp: serde::Serialize + serde::de::DeserializeOwned + 'static,
>(
    server: &Server<Srv<Req>, Srv<Resp>>,
    id: RequestId,
    resp: Resp,
) {
    if let Err(e) = server.respond(id, Srv(resp)) {
        tracing::warn!(error = %e, "service reply not sent");
    }
}

impl SimServices {
    /// Offers the services through `node`, woken by `exec`.
    pub fn new(node: &mut RosNode, exec: &mut Executor) -> Result<SimServices, NodeError> {
        let mut s = SimServices {
            reset: node.service("/sim/reset", &services::RESET_VEHICLE)?,
            pause: node.service("/sim/pause", &services::SET_BOOL)?,
            step: node.service("/sim/step_frames", &services::STEP_FRAMES)?,
            events: node.publish_on(&topics::SIM_EVENTS)?,
            paused: false,
            stepping: None,
        };
        exec.watch(&mut s.reset)?;
        exec.watch(&mut s.pause)?;
        exec.watch(&mut s.step)?;
        Ok(s)
    }

    /// Answers every waiting request; true when a reset started a new episode.
    pub fn serve(&mut self, logic: &mut SimulatorNode) -> bool {
        let mut changed = false;
        for (id, req) in requests(&self.reset) {
            let (resp, c) = logic.on_reset(&req);
            if resp.success {
                self.event(logic, "reset", "/sim/reset");
            } else {
                tracing::warn!(reason = %resp.message, "reset refused");
            }
            changed |= c;
            reply(&self.reset, id, resp);
        }
        for (id, req) in requests(&self.pause) {
            let resp = self.set_paused(logic, req.data);
            reply(&self.pause, id, resp);
        }
        for (id, req) in requests(&self.step) {
            let refused = |message: String| StepFramesResponse { success: false, message, stepped: 0, stamp: logic.stamp() };
            let resp = if !self.paused {
                Some(refused("the simulation runs: pause it first (/sim/pause true), then step".into()))
            } else if self.stepping.is_some() {
                Some(refused("already stepping: wait for the answer to the last /sim/step_frames".into()))
            } else if req.frames == 0 || req.frames > MAX_STEP_FRAMES {
                Some(refused(format!("frames {}: 1 to {MAX_STEP_FRAMES}", req.frames)))
            } else {
                self.stepping = Some(Stepping { id, asked: req.frames, left: req.frames });
                None
            };
            if let Some(r) = resp {
                reply(&self.step, id, r);
            }
        }
        changed
    }

    fn set_paused(&mut self, logic: &SimulatorNode, paused: bool) -> SetBoolResponse {
        if paused == self.paused {
            return SetBoolResponse { success: true, message: format!("already {}", if paused { "paused" } else { "running" }) };
        }
        self.paused = paused;
        if !paused {
            // Resuming ends a step request: its frames are the running simulation's now.
            if let Some(s) = self.stepping.take() {
                let message = "resumed before all its frames were stepped".to_string();
                reply(&self.step, s.id, StepFramesResponse { success: false, message, stepped: s.asked - s.left, stamp: logic.stamp() });
            }
        }
        let kind = if paused { "paused" } else { "resumed" };
        tracing::info!(stamp = logic.stamp().as_secs_f64(), "simulation {kind}");
        self.event(logic, kind, "/sim/pause");
        SetBoolResponse { success: true, message: kind.to_string() }
    }

    /// True when the simulation may step the next frame: it runs, or a step request has frames left.
    pub fn may_step(&self) -> bool {
        !self.paused || self.stepping.as_ref().is_some_and(|s| s.left > 0)
    }

    /// A frame was stepped: counted against a step request, answered when it has its frames.
    pub fn stepped(&mut self, logic: &SimulatorNode) {
        let Some(s) = &mut self.stepping else { return };
        s.left = s.left.saturating_sub(1);
        if s.left == 0 {
            if let Some(done) = self.stepping.take() {
                let resp = StepFramesResponse { success: true, message: String::new(), stepped: done.asked, stamp: logic.stamp() };
                reply(&self.step, done.id, resp);
            }
        }
    }

    /// Publishes an event of `kind` at the current frame.
    pub fn event(&self, logic: &SimulatorNode, kind: &str, reason: &str) {
        self.event_at(logic, logic.stamp(), kind, reason);
    }

    /// Publishes an event of `kind` for the frame stamped `stamp`.
    pub fn event_at(&self, logic: &SimulatorNode, stamp: Time, kind: &str, reason: &str) {
        let p = logic.sim().position();
        let e = SimEvent {
            header: Header::new(stamp, "map"),
            kind: kind.into(),
            reason: reason.into(),
            progress_m: logic.sim().track_position().progress,
            position: Point { x: p[0] as f64, y: p[1] as f64, z: p[2] as f64 },
        };
        if let Err(err) = self.events.publish(e) {
            tracing::warn!(error = %err, "could not publish /sim/events");
        }
    }
}
