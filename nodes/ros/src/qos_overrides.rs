//! QoS overrides by parameter, as rclcpp's `QosOverridingOptions` reads them:
//! `qos_overrides.<topic>.<publisher|subscription>.<policy>` in the node's
//! section of the parameter file or as `-p`, with `<topic>` the fully
//! qualified name after remapping (`/odom`, `/car1/cmd`) and the policies
//! `reliability` (reliable, best_effort), `durability` (volatile,
//! transient_local), `history` (keep_last, keep_all) and `depth` (1 or more).
//! ros2-client has no parameter services, so they are read once, at start.
//!
//! What they are for here: a realtime graph on a lossy link subscribes
//! best effort to `/odom`, `/waypoints` and `/cmd`, so that one lost sample
//! does not hold back the next (a reliable reader delivers in order, and
//! waits for the repair), and the simulator's resent frames get through.

use crate::RosError;
use ros2_client::qos::{Durability, History, Reliability, WhenFull};
use ros2_client::QosProfile;
use serde_json::Value;

/// Which side of a topic an override is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Endpoint {
    /// A publisher (DDS writer).
    Publisher,
    /// A subscription (DDS reader).
    Subscription,
}

/// One policy's new value.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Policy {
    Reliability(bool),
    Durability(Durability),
    KeepAll,
    KeepLast,
    Depth(usize),
}

/// The overrides a node was given, by topic and endpoint.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct QosOverrides {
    rules: Vec<(String, Endpoint, Policy)>,
}

/// The parameter prefix that marks an override.
pub const PREFIX: &str = "qos_overrides.";

impl QosOverrides {
    /// No overrides.
    pub fn none() -> QosOverrides {
        QosOverrides::default()
    }

    /// True for a parameter name that is a QoS override (not the node's own, not a library's).
    pub fn is_override(name: &str) -> bool {
        name.starts_with(PREFIX)
    }

    /// Reads `(name, value, source)` parameters whose names start with
    /// `qos_overrides.`; a malformed name or value is an error naming the
    /// parameter and its source.
    pub fn parse<'a>(params: impl IntoIterator<Item = (&'a str, &'a Value, &'a str)>) -> Result<QosOverrides, RosError> {
        let mut rules = Vec::new();
        for (name, value, source) in params {
            let Some(rest) = name.strip_prefix(PREFIX) else { continue };
            let bad = |why: String| RosError::Args(format!("{source}: parameter `{name}`: {why}"));
            let mut parts = rest.rsplitn(3, '.');
            let (policy, endpoint, topic) = match (parts.next(), parts.next(), parts.next()) {
                (Some(p), Some(e), Some(t)) if t.starts_with('/') => (p, e, t),
                _ => return Err(bad("expected qos_overrides./TOPIC.publisher|subscription.POLICY (a fully qualified topic)".into())),
            };
            let endpoint = match endpoint {
                "publisher" => Endpoint::Publisher,
                "subscription" => Endpoint::Subscription,
                other => return Err(bad(format!("`{other}`: publisher or subscription"))),
            };
            let text = value.as_str().map(str::to_string).unwrap_or_else(|| value.to_string());
            let policy = match (policy, text.as_str()) {
                ("reliability", "reliable") => Policy::Reliability(true),
                ("reliability", "best_effort") => Policy::Reliability(false),
                ("durability", "volatile") => Policy::Durability(Durability::Volatile),
                ("durability", "transient_local") => Policy::Durability(Durability::TransientLocal),
                ("history", "keep_last") => Policy::KeepLast,
                ("history", "keep_all") => Policy::KeepAll,
                ("depth", d) => match d.parse::<usize>() {
                    Ok(d) if d >= 1 => Policy::Depth(d),
                    _ => return Err(bad(format!("`{d}`: a depth of 1 or more"))),
                },
                ("reliability", v) => return Err(bad(format!("`{v}`: reliable or best_effort"))),
                ("durability", v) => return Err(bad(format!("`{v}`: volatile or transient_local"))),
                ("history", v) => return Err(bad(format!("`{v}`: keep_last or keep_all"))),
                (p, _) => return Err(bad(format!("policy `{p}` cannot be overridden here: reliability, durability, history or depth"))),
            };
            rules.push((topic.to_string(), endpoint, policy));
        }
        Ok(QosOverrides { rules })
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.rules.is_empty()
    }

    /// `qos` with the overrides for `endpoint` on the resolved `topic` applied.
    pub fn apply(&self, topic: &str, endpoint: Endpoint, mut qos: QosProfile) -> QosProfile {
        for (_, _, policy) in self.rules.iter().filter(|(t, e, _)| t == topic && *e == endpoint) {
            match *policy {
                Policy::Reliability(true) if !matches!(qos.reliability, Reliability::Reliable { .. }) => {
                    qos = qos.reliability_reliable(WhenFull::DEFAULT);
                }
                Policy::Reliability(true) => {}
                Policy::Reliability(false) => qos = qos.reliability_best_effort(),
                Policy::Durability(d) => qos = qos.durability(d),
                Policy::KeepAll => qos = qos.history(History::KeepAll),
                Policy::KeepLast => {
                    if !matches!(qos.history, History::KeepLast { .. }) {
                        qos = qos.history(History::KeepLast { depth: 10 });
                    }
                }
                Policy::Depth(depth) => {
                    if matches!(qos.history, History::KeepLast { .. }) {
                        qos = qos.history(History::KeepLast { depth });
                    }
                }
            }
        }
        qos
    }

    /// The topics named, for a warning about overrides that matched nothing.
    pub fn topics(&self) -> impl Iterator<Item = (&str, Endpoint)> {
        self.rules.iter().map(|(t, e, _)| (t.as_str(), *e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn parse(pairs: &[(&str, Value)]) -> Result<QosOverrides, RosError> {
        QosOverrides::parse(pairs.iter().map(|(k, v)| (*k, v, "params.yaml")))
    }

    #[test]
    fn an_override_changes_only_its_topic_and_endpoint() {
        let o = parse(&[
            ("qos_overrides./odom.subscription.reliability", json!("best_effort")),
            ("qos_overrides./odom.subscription.depth", json!(3)),
            ("qos_overrides./cmd.publisher.durability", json!("transient_local")),
            ("rate_hz", json!(60)),
        ])
        .unwrap();
        let base = crate::qos::commands();
        let odom = o.apply("/odom", Endpoint::Subscription, base.clone());
        assert_eq!((odom.reliability, odom.history), (Reliability::BestEffort, History::KeepLast { depth: 3 }));
        assert_eq!(o.apply("/odom", Endpoint::Publisher, base.clone()), base, "the publisher is untouched");
        assert_eq!(o.apply("/waypoints", Endpoint::Subscription, base.clone()), base);
        assert_eq!(o.apply("/cmd", Endpoint::Publisher, base.clone()).durability, Durability::TransientLocal);
        let back = parse(&[("qos_overrides./odom.subscription.reliability", json!("reliable"))]).unwrap();
        assert!(matches!(back.apply("/odom", Endpoint::Subscription, crate::qos::sensor_data()).reliability, Reliability::Reliable { .. }));
    }

    #[test]
    fn a_malformed_override_is_refused_naming_the_parameter_and_its_source() {
        for (name, value, needle) in [
            ("qos_overrides./odom.subscription.reliability", json!("sometimes"), "`sometimes`: reliable or best_effort"),
            ("qos_overrides./odom.reader.reliability", json!("reliable"), "`reader`: publisher or subscription"),
            ("qos_overrides.odom.subscription.depth", json!(3), "fully qualified topic"),
            ("qos_overrides./odom.subscription.depth", json!(0), "a depth of 1 or more"),
            ("qos_overrides./odom.subscription.deadline", json!(1), "policy `deadline` cannot be overridden"),
        ] {
            let err = parse(&[(name, value)]).unwrap_err().to_string();
            assert!(err.contains("params.yaml: parameter `qos_overrides.") && err.contains(needle), "{err}");
        }
    }
}
