//! The bag description rosbag2 keeps in an MCAP file's `rosbag2` metadata
//! record (key `serialized_metadata`): the same YAML as a bag folder's
//! `metadata.yaml` (version 9, as Jazzy writes it), so that `ros2 bag
//! reindex`-free tools find topics, counts and times without reading chunks.

use crate::writer::{ChannelSpec, Compression};

/// A topic and how many messages it got.
#[derive(Debug, Clone)]
pub struct TopicCount {
    /// The topic's channel.
    pub spec: ChannelSpec,
    /// Messages written to it.
    pub count: u64,
}

/// rosbag2's `metadata.yaml` text for one file.
pub fn serialized_metadata(topics: &[TopicCount], span: Option<(u64, u64)>, compression: Compression, file_name: &str) -> String {
    let (start, end) = span.unwrap_or((0, 0));
    let duration = end - start;
    let total: u64 = topics.iter().map(|t| t.count).sum();
    let mut y = String::new();
    y.push_str("rosbag2_bagfile_information:\n  version: 9\n  storage_identifier: mcap\n");
    y.push_str(&format!("  duration:\n    nanoseconds: {duration}\n  starting_time:\n    nanoseconds_since_epoch: {start}\n"));
    y.push_str(&format!("  message_count: {total}\n  topics_with_message_count:\n"));
    for t in topics {
        y.push_str(&format!(
            "    - topic_metadata:\n        name: {}\n        type: {}\n        serialization_format: cdr\n        offered_qos_profiles:\n",
            quote(&t.spec.topic),
            t.spec.type_name
        ));
        for line in t.spec.offered_qos.lines() {
            y.push_str("          ");
            y.push_str(line);
            y.push('\n');
        }
        y.push_str(&format!("        type_description_hash: \"\"\n      message_count: {}\n", t.count));
    }
    // rosbag2 records chunk compression in the MCAP itself, not as file compression.
    let _ = compression;
    y.push_str("  compression_format: \"\"\n  compression_mode: \"\"\n");
    y.push_str(&format!("  relative_file_paths:\n    - {}\n", quote(file_name)));
    y.push_str(&format!(
        "  files:\n    - path: {}\n      starting_time:\n        nanoseconds_since_epoch: {start}\n      duration:\n        nanoseconds: {duration}\n      message_count: {total}\n",
        quote(file_name)
    ));
    y.push_str(&format!("  custom_data: ~\n  ros_distro: {}\n", crate::ROS_DISTRO));
    y
}

/// A YAML double-quoted scalar.
fn quote(s: &str) -> String {
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::QosDescription;

    #[test]
    fn lists_topics_with_counts_and_qos() {
        let spec = ChannelSpec {
            topic: "/odom".into(),
            type_name: "nav_msgs/msg/Odometry".into(),
            definition: String::new(),
            offered_qos: QosDescription { reliable: true, transient_local: false, depth: 10 }.to_rosbag2_yaml(),
        };
        let y = serialized_metadata(&[TopicCount { spec, count: 7 }], Some((100, 350)), Compression::Zstd, "run.mcap");
        assert!(y.contains("  duration:\n    nanoseconds: 250\n"), "{y}");
        assert!(y.contains("name: \"/odom\"\n        type: nav_msgs/msg/Odometry\n"), "{y}");
        assert!(y.contains("          - history: 1\n            depth: 10\n"), "{y}");
        assert!(y.contains("      message_count: 7\n"), "{y}");
        assert!(y.contains("  message_count: 7\n"), "{y}");
    }
}
