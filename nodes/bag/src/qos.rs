//! The QoS a topic was offered with, as rosbag2 stores it in a channel's
//! `offered_qos_profiles` metadata: a YAML list of profiles with integer
//! enums (history 1 = keep last; reliability 1 = reliable, 2 = best effort;
//! durability 1 = transient local, 2 = volatile; liveliness 1 = automatic)
//! and durations as {sec, nsec} — the form Humble and Jazzy rosbag2 and the
//! rosbags reader accept.

/// The parts of a QoS profile that differ between our topics.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct QosDescription {
    /// Reliable (else best effort).
    pub reliable: bool,
    /// Transient local (latched; else volatile).
    pub transient_local: bool,
    /// History depth (keep last).
    pub depth: u32,
}

impl QosDescription {
    /// The QoS of a catalogue class (`oil_msgs::topics`), as our nodes offer it.
    pub fn of(class: oil_msgs::topics::QosClass) -> QosDescription {
        QosDescription { reliable: class.reliable(), transient_local: class.transient_local(), depth: class.depth() }
    }

    /// rosbag2's `offered_qos_profiles` YAML for one publisher with this QoS.
    pub fn to_rosbag2_yaml(&self) -> String {
        let infinite = "\n    sec: 2147483647\n    nsec: 4294967295";
        format!(
            "- history: 1\n  depth: {}\n  reliability: {}\n  durability: {}\n  deadline:{infinite}\n  lifespan:{infinite}\n  liveliness: 1\n  liveliness_lease_duration:{infinite}\n  avoid_ros_namespace_conventions: false\n",
            self.depth,
            if self.reliable { 1 } else { 2 },
            if self.transient_local { 1 } else { 2 },
        )
    }
}

impl QosDescription {
    /// The first profile of an `offered_qos_profiles` YAML (ours or
    /// rosbag2's); `None` when it has no reliability and durability.
    pub fn from_rosbag2_yaml(yaml: &str) -> Option<QosDescription> {
        let field = |key: &str| -> Option<String> {
            yaml.lines()
                .map(|l| l.trim().trim_start_matches("- "))
                .find_map(|l| l.strip_prefix(key)?.strip_prefix(':').map(|v| v.trim().to_string()))
        };
        let reliability = field("reliability")?;
        let durability = field("durability")?;
        let depth = field("depth").and_then(|d| d.parse().ok()).filter(|d| *d > 0).unwrap_or(10);
        Some(QosDescription {
            reliable: matches!(reliability.as_str(), "1" | "reliable"),
            transient_local: matches!(durability.as_str(), "1" | "transient_local"),
            depth,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaml_uses_integer_enums() {
        let y = QosDescription { reliable: false, transient_local: false, depth: 5 }.to_rosbag2_yaml();
        assert!(y.starts_with("- history: 1\n  depth: 5\n  reliability: 2\n  durability: 2\n"), "{y}");
        let y = QosDescription { reliable: true, transient_local: true, depth: 1 }.to_rosbag2_yaml();
        assert!(y.contains("reliability: 1\n  durability: 1\n"), "{y}");
    }

    #[test]
    fn yaml_reads_back() {
        for q in [
            QosDescription { reliable: false, transient_local: false, depth: 5 },
            QosDescription { reliable: true, transient_local: true, depth: 1 },
        ] {
            assert_eq!(QosDescription::from_rosbag2_yaml(&q.to_rosbag2_yaml()), Some(q));
        }
        let named = "- history: keep_last\n  depth: 0\n  reliability: best_effort\n  durability: volatile\n";
        assert_eq!(QosDescription::from_rosbag2_yaml(named), Some(QosDescription { reliable: false, transient_local: false, depth: 10 }));
        assert_eq!(QosDescription::from_rosbag2_yaml(""), None);
    }
}
