//! The two XML documents of DDS Security's access control, written as SROS2
//! writes them (before they are signed): the domain **governance** (how
//! every participant of the domains must protect itself: authenticated
//! joins only, encrypted discovery, liveliness and data, access control on
//! every topic) and an enclave's **permissions** (one grant for the
//! enclave's identity, `CN=<enclave path>`: its allowed and denied topics,
//! default DENY).

use crate::policy::{Access, EnclavePolicy, Verdict};

/// Topics whose samples exceed one RTPS fragment (camera images, the track's
/// markers): protected submessage by submessage rather than payload by
/// payload (see the governance).
pub const LARGE_SAMPLE_TOPICS: &[&str] = &["rt/*image_raw", "rt/*markers"];

/// The domains the documents cover: every ROS 2 domain ID.
const DOMAINS: &str = "<id_range><min>0</min><max>232</max></id_range>";

/// The governance document (SROS2's default: `rtps_protection_kind` SIGN,
/// discovery and liveliness ENCRYPT, every topic with read and write access
/// control and encrypted data and metadata).
pub fn governance_xml() -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        {DOMAINS}
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>SIGN</rtps_protection_kind>
      <topic_access_rules>
        <!-- Camera images and the track's markers are larger than one RTPS fragment. rustdds 0.15 decrypts a fragmented
             sample fragment by fragment, so payload encryption (data_protection_kind) loses every
             image; their submessages are encrypted instead (metadata_protection_kind ENCRYPT):
             AES-GCM over each DATA_FRAG, with the same access control as every topic. -->{large}{rest}
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
"#,
        large = LARGE_SAMPLE_TOPICS.iter().map(|t| topic_rule(t, "NONE")).collect::<String>(),
        rest = topic_rule("*", "ENCRYPT"),
    )
}

/// One governance topic rule: discovery and liveliness protected, read and
/// write access control, metadata encrypted, data as `data_protection`.
fn topic_rule(expression: &str, data_protection: &str) -> String {
    format!(
        r#"
        <topic_rule>
          <topic_expression>{expression}</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>{data_protection}</data_protection_kind>
        </topic_rule>"#
    )
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

fn criteria(tag: &str, topics: &[&str]) -> String {
    if topics.is_empty() {
        return String::new();
    }
    let list: String = topics.iter().map(|t| format!("\n              <topic>{}</topic>", escape(t))).collect();
    format!("\n          <{tag}>\n            <topics>{list}\n            </topics>\n          </{tag}>")
}

fn rule(tag: &str, e: &EnclavePolicy, verdict: Verdict) -> String {
    let mut publish = e.topics(verdict, Access::Publish);
    let mut subscribe = e.topics(verdict, Access::Subscribe);
    if verdict == Verdict::Allow {
        // Every ROS 2 participant announces its nodes on ros_discovery_info (SROS2 adds it too).
        for list in [&mut publish, &mut subscribe] {
            if !list.contains(&"ros_discovery_info") {
                list.push("ros_discovery_info");
            }
        }
    }
    if publish.is_empty() && subscribe.is_empty() {
        return String::new();
    }
    format!(
        "\n      <{tag}>\n        <domains>\n          {DOMAINS}\n        </domains>{}{}\n      </{tag}>",
        criteria("publish", &publish),
        criteria("subscribe", &subscribe)
    )
}

/// The subject name of enclave `path`'s identity certificate, as the grant names it.
pub fn subject_name(path: &str) -> String {
    format!("CN={path}")
}

/// The permissions document of enclave `e`, valid from `not_before` to
/// `not_after` (`YYYY-MM-DDTHH:MM:SS`, UTC). Denials come first, so that a
/// DENY of a topic wins over an ALLOW pattern that also matches it.
pub fn permissions_xml(e: &EnclavePolicy, not_before: &str, not_after: &str) -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="{name}">
      <subject_name>{subject}</subject_name>
      <validity>
        <not_before>{not_before}</not_before>
        <not_after>{not_after}</not_after>
      </validity>{deny}{allow}
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
"#,
        name = escape(&e.path),
        subject = escape(&subject_name(&e.path)),
        deny = rule("deny_rule", e, Verdict::Deny),
        allow = rule("allow_rule", e, Verdict::Allow),
    )
}

/// `unix` seconds as `YYYY-MM-DDTHH:MM:SS` (UTC), the documents' date format.
pub fn xsd_datetime(unix: i64) -> String {
    let (days, secs) = (unix.div_euclid(86_400), unix.rem_euclid(86_400));
    // Days since 1970-01-01 to a civil date (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1_460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}", secs / 3600, secs / 60 % 60, secs % 60)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::Policy;

    #[test]
    fn dates_are_written_in_the_documents_format() {
        assert_eq!(xsd_datetime(0), "1970-01-01T00:00:00");
        assert_eq!(xsd_datetime(951_782_400), "2000-02-29T00:00:00");
        assert_eq!(xsd_datetime(1_797_806_096), "2026-12-20T22:34:56");
        assert_eq!(xsd_datetime(-1), "1969-12-31T23:59:59");
    }

    #[test]
    fn camera_images_larger_than_a_fragment_are_protected_by_submessage_not_by_payload() {
        // Regression: with payload encryption, rustdds 0.15 (which decrypts a fragmented sample
        // fragment by fragment) delivered no 320x180 image to a secured subscriber.
        let xml = governance_xml();
        let doc = roxmltree::Document::parse(&xml).unwrap();
        let rules: Vec<_> = doc.descendants().filter(|n| n.has_tag_name("topic_rule")).collect();
        let field =
            |rule: roxmltree::Node, tag: &str| rule.children().find(|c| c.has_tag_name(tag)).and_then(|c| c.text()).unwrap().to_string();
        assert_eq!(field(rules[0], "topic_expression"), "rt/*image_raw", "the camera's rule comes before the catch-all");
        assert_eq!(field(rules[0], "data_protection_kind"), "NONE");
        assert_eq!(field(rules[0], "metadata_protection_kind"), "ENCRYPT");
        assert_eq!(field(rules[0], "enable_read_access_control"), "true");
        assert_eq!(field(rules[1], "topic_expression"), "rt/*markers", "the track's markers too");
        assert_eq!(field(rules[1], "data_protection_kind"), "NONE");
        assert_eq!(field(rules[2], "topic_expression"), "*");
        assert_eq!(field(rules[2], "data_protection_kind"), "ENCRYPT");
        let unauthenticated = doc.descendants().find(|n| n.has_tag_name("allow_unauthenticated_participants")).unwrap();
        assert_eq!(unauthenticated.text(), Some("false"));
    }

    #[test]
    fn permissions_grant_the_policy_to_the_enclave_identity_and_deny_the_rest() {
        let p = Policy::parse(
            r#"<policy><enclaves><enclave path="/oil/control"><profiles><profile ns="/" node="control">
            <topics publish="ALLOW"><topic>/cmd</topic></topics>
            <topics subscribe="DENY"><topic>/camera/image_raw</topic></topics>
            </profile></profiles></enclave></enclaves></policy>"#,
        )
        .unwrap();
        let xml = permissions_xml(p.enclave("/oil/control").unwrap(), "2026-01-01T00:00:00", "2036-01-01T00:00:00");
        let doc = roxmltree::Document::parse(&xml).unwrap();
        let text = |tag: &str| doc.descendants().find(|n| n.has_tag_name(tag)).and_then(|n| n.text()).unwrap().to_string();
        assert_eq!(text("subject_name"), "CN=/oil/control");
        assert_eq!(text("default"), "DENY");
        let rules: Vec<_> = doc.descendants().filter(|n| n.has_tag_name("deny_rule") || n.has_tag_name("allow_rule")).collect();
        assert_eq!(rules[0].tag_name().name(), "deny_rule", "denials come first");
        let topics = |rule: roxmltree::Node, what: &str| -> Vec<String> {
            rule.children()
                .filter(|c| c.has_tag_name(what))
                .flat_map(|c| {
                    c.descendants().filter(|t| t.has_tag_name("topic")).map(|t| t.text().unwrap().to_string()).collect::<Vec<_>>()
                })
                .collect()
        };
        assert_eq!(topics(rules[0], "subscribe"), ["rt/camera/image_raw"]);
        assert_eq!(topics(rules[1], "publish"), ["rt/cmd", "ros_discovery_info"]);
        assert_eq!(topics(rules[1], "subscribe"), ["ros_discovery_info"]);
        assert!(roxmltree::Document::parse(&governance_xml()).is_ok());
    }
}
