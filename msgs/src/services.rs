//! Service types: the simulator's `oil_msgs/srv/ResetVehicle` and
//! `oil_msgs/srv/StepFrames` (their `.srv` files are in `msgs/srv/`, built by
//! a ROS install with the messages) and ROS 2's `std_srvs/srv/SetBool` (the
//! simulator's pause). Each request and response is a plain serde type, CDR
//! on the wire as any message; [`ServiceType`] names the service type.

use crate::builtin_interfaces::Time;
use crate::geometry_msgs::Pose;
use serde::{Deserialize, Serialize};

/// A service type: `package/srv/Name`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ServiceType {
    /// Its package.
    pub package: &'static str,
    /// Its name.
    pub name: &'static str,
    /// The `.srv` text (request, `---`, response).
    pub text: &'static str,
}

impl ServiceType {
    /// The request's and the response's definitions (the two halves of the `.srv` text).
    pub fn parts(&self) -> (&'static str, &'static str) {
        self.text.split_once("\n---\n").unwrap_or((self.text, ""))
    }
}

/// `oil_msgs/srv/ResetVehicle`.
pub const RESET_VEHICLE: ServiceType =
    ServiceType { package: "oil_msgs", name: "ResetVehicle", text: include_str!("../srv/ResetVehicle.srv") };
/// `oil_msgs/srv/StepFrames`.
pub const STEP_FRAMES: ServiceType = ServiceType { package: "oil_msgs", name: "StepFrames", text: include_str!("../srv/StepFrames.srv") };
/// `std_srvs/srv/SetBool`.
pub const SET_BOOL: ServiceType =
    ServiceType { package: "std_srvs", name: "SetBool", text: "bool data\n---\nbool success\nstring message\n" };

/// Puts the vehicle back on a track; see `msgs/srv/ResetVehicle.srv`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ResetVehicleRequest {
    /// The committed track (empty: the current one).
    pub track: String,
    /// Metres along the track.
    pub progress_m: f64,
    /// Metres to the left of its centre.
    pub lateral_m: f64,
    /// Radians from its direction, left positive.
    pub heading_offset_rad: f64,
    /// Place at `pose` instead.
    pub at_pose: bool,
    /// In `map`: the nearest track point to its position, with its yaw.
    pub pose: Pose,
}

/// The answer to a [`ResetVehicleRequest`].
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ResetVehicleResponse {
    /// Done (else `message` says why, and nothing changed).
    pub success: bool,
    /// Why not.
    pub message: String,
    /// The track now driven.
    pub track: String,
    /// Where along it, metres.
    pub progress_m: f64,
    /// Its lap length, metres.
    pub lap_length_m: f64,
}

/// Steps a paused simulation; see `msgs/srv/StepFrames.srv`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct StepFramesRequest {
    /// How many frames.
    pub frames: u32,
}

/// The answer to a [`StepFramesRequest`], once the frames are stepped.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct StepFramesResponse {
    /// Done (else `message` says why).
    pub success: bool,
    /// Why not.
    pub message: String,
    /// Frames stepped.
    pub stepped: u32,
    /// The stamp of the frame that follows them.
    pub stamp: Time,
}

/// `std_srvs/srv/SetBool` request.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct SetBoolRequest {
    /// The value to set.
    pub data: bool,
}

/// `std_srvs/srv/SetBool` response.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct SetBoolResponse {
    /// Done.
    pub success: bool,
    /// What happened, or why not.
    pub message: String,
}
