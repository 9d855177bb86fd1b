//! The DDS environment of a ROS 2 process, read from ROS 2's own variables
//! (ros2-client reads none of them): `ROS_DOMAIN_ID` (0-232, default 0),
//! and whether discovery must stay on this host — `ROS_LOCALHOST_ONLY=1` or
//! `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST` (or `OFF`). `RMW_IMPLEMENTATION`
//! may name any DDS middleware (it picks the service mapping:
//! [`crate::node::service_mapping`]); one that names rmw_zenoh is refused
//! rather than answered with DDS, where no Zenoh peer would hear the node.

use crate::RosError;

/// Where DDS may talk.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DdsEnv {
    /// `ROS_DOMAIN_ID` (0 when unset).
    pub domain_id: u16,
    /// Bind to loopback only (127.0.0.1).
    pub localhost_only: bool,
}

impl DdsEnv {
    /// From the process environment.
    pub fn from_env() -> Result<DdsEnv, RosError> {
        DdsEnv::from_vars(|k| std::env::var(k).ok())
    }

    /// From any variable lookup (for tests).
    pub fn from_vars(get: impl Fn(&str) -> Option<String>) -> Result<DdsEnv, RosError> {
        let domain_id = match get("ROS_DOMAIN_ID").map(|s| s.trim().to_string()).filter(|s| !s.is_empty()) {
            None => 0,
            Some(s) => match s.parse::<u16>() {
                Ok(d) if d <= 232 => d,
                _ => return Err(RosError::Env(format!("ROS_DOMAIN_ID=`{s}` is not a domain ID (0 to 232)"))),
            },
        };
        if let Some(rmw) = get("RMW_IMPLEMENTATION").filter(|v| v.to_ascii_lowercase().contains("zenoh")) {
            return Err(RosError::Env(format!(
                "RMW_IMPLEMENTATION={rmw}: oil's nodes speak DDS only (as rmw_fastrtps_cpp or rmw_cyclonedds_cpp peers); \
                 unset it or name a DDS middleware"
            )));
        }
        let localhost_only = get("ROS_LOCALHOST_ONLY").is_some_and(|v| v.trim() == "1")
            || get("ROS_AUTOMATIC_DISCOVERY_RANGE").is_some_and(|v| matches!(v.trim().to_ascii_uppercase().as_str(), "LOCALHOST" | "OFF"));
        Ok(DdsEnv { domain_id, localhost_only })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn env(pairs: &[(&str, &str)]) -> Result<DdsEnv, RosError> {
        let m: HashMap<String, String> = pairs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
        DdsEnv::from_vars(|k| m.get(k).cloned())
    }

    #[test]
    fn reads_ros_variables() {
        assert_eq!(env(&[]).unwrap(), DdsEnv { domain_id: 0, localhost_only: false });
        assert_eq!(env(&[("ROS_DOMAIN_ID", "42"), ("ROS_LOCALHOST_ONLY", "1")]).unwrap(), DdsEnv { domain_id: 42, localhost_only: true });
        assert!(env(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "localhost")]).unwrap().localhost_only);
        assert!(!env(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")]).unwrap().localhost_only);
        assert!(env(&[("ROS_DOMAIN_ID", "300")]).unwrap_err().to_string().contains("300"));
        assert!(env(&[("ROS_DOMAIN_ID", "abc")]).is_err());
        assert!(env(&[("RMW_IMPLEMENTATION", "rmw_cyclonedds_cpp")]).is_ok());
        assert!(env(&[("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")]).is_ok());
    }

    #[test]
    fn a_zenoh_middleware_is_refused_instead_of_answered_with_dds() {
        let err = env(&[("RMW_IMPLEMENTATION", "rmw_zenoh_cpp")]).unwrap_err().to_string();
        assert!(err.contains("RMW_IMPLEMENTATION=rmw_zenoh_cpp") && err.contains("DDS only"), "{err}");
    }
}
