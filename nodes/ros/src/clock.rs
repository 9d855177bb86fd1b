//! A node's notion of now: the system clock, or — with `use_sim_time` — the
//! latest rosgraph_msgs/Clock on `/clock` (ros2-client's own sim-time
//! support subscribes with the wrong type, so this reads it itself).

use crate::node::RosNode;
use crate::RosError;
use crate::Subscription;
use oil_msgs::builtin_interfaces::Time;
use oil_msgs::rosgraph_msgs::Clock;
use oil_msgs::topics;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// System time or simulated time.
pub struct NodeClock {
    sim: Option<Subscription<Clock>>,
    latest: Option<Time>,
}

impl NodeClock {
    /// With `use_sim_time`, subscribes to `/clock` (resolved and remapped like any topic).
    pub fn new(node: &mut RosNode, use_sim_time: bool) -> Result<NodeClock, RosError> {
        let sim = if use_sim_time { Some(node.subscribe_to::<Clock>(&topics::CLOCK)?) } else { None };
        Ok(NodeClock { sim, latest: None })
    }

    /// True when following `/clock`.
    pub fn is_sim_time(&self) -> bool {
        self.sim.is_some()
    }

    /// Now: the system time, or the newest `/clock` seen (None before the first).
    pub fn now(&mut self) -> Option<Time> {
        match &self.sim {
            None => SystemTime::now().duration_since(UNIX_EPOCH).ok().map(|d| Time::from_nanos(d.as_nanos() as i64)),
            Some(sub) => {
                while let Ok(Some((c, _))) = sub.take() {
                    self.latest = Some(c.clock);
                }
                self.latest
            }
        }
    }

    /// Now, waiting up to `timeout` for the first `/clock` under sim time.
    pub fn wait_now(&mut self, timeout: Duration) -> Result<Time, RosError> {
        let start = Instant::now();
        loop {
            if let Some(t) = self.now() {
                return Ok(t);
            }
            if start.elapsed() > timeout {
                return Err(RosError::Dds(format!("use_sim_time: no rosgraph_msgs/Clock on /clock within {timeout:?}")));
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }
}
