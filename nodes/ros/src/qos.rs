//! Explicit QoS presets (ros2-client's default subscription QoS is
//! best-effort depth 1, not ROS's reliable depth 10, so nothing here relies
//! on defaults).

use oil_msgs::topics::QosClass;
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::QosProfile;

/// The profile of a catalogue QoS class (`oil_msgs::topics`).
pub fn of(class: QosClass) -> QosProfile {
    match class {
        QosClass::SensorData => sensor_data(),
        QosClass::Lockstep => lockstep(),
        QosClass::Commands => commands(),
        QosClass::Latched => latched(),
        QosClass::Clock => clock(),
        QosClass::Jobs => jobs(),
    }
}

/// Sensor data (camera, odometry, waypoints): best effort, keep last 5.
pub fn sensor_data() -> QosProfile {
    QosProfile::publisher_default().reliability_best_effort().durability(Durability::Volatile).history(History::KeepLast { depth: 5 })
}

/// Commands and status: reliable, keep last 10, volatile (ROS's default).
pub fn commands() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// Work handed out and its results: reliable, keep last 100, volatile.
pub fn jobs() -> QosProfile {
    commands().history(History::KeepLast { depth: QosClass::Jobs.depth() as usize })
}

/// Lockstep exchange (observations and commands of a simulator stepping on
/// each command): reliable, so that no frame is lost and none waits forever.
pub fn lockstep() -> QosProfile {
    commands()
}

/// Models and other latched data: reliable, transient local, keep last 1,
/// so that a node started later still receives the current one.
pub fn latched() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
}

/// `/clock`: best effort, keep last 1 (a late clock tick is useless).
pub fn clock() -> QosProfile {
    QosProfile::publisher_default().reliability_best_effort().durability(Durability::Volatile).history(History::KeepLast { depth: 1 })
}
