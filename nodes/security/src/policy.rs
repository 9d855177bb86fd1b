//! SROS2 access-control policies (`policy.xml`, the format of `ros2
//! security generate_artifacts -p`): per enclave, the nodes' profiles with
//! the topics each may publish or subscribe and the services each may call or
//! serve, `ALLOW` or `DENY`. Names are ROS names, resolved here as SROS2 does
//! against the profile's namespace (`~/` against the node) and turned into
//! DDS topic names: `rt/…` for topics, `rq/…Request` and `rr/…Reply` for
//! services. XInclude and actions are not read: a policy that uses them is
//! refused with the reason rather than half applied.

use crate::SecurityError;
use std::path::Path;

/// Allow or deny.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// `ALLOW`.
    Allow,
    /// `DENY`.
    Deny,
}

/// What an endpoint does with a DDS topic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    /// Writes it.
    Publish,
    /// Reads it.
    Subscribe,
}

/// One DDS topic name (fnmatch patterns allowed), allowed or denied for publishing or subscribing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rule {
    /// Allow or deny.
    pub verdict: Verdict,
    /// Publish or subscribe.
    pub access: Access,
    /// The DDS topic name: `rt/odom`, `rq/simulator/get_parametersRequest`.
    pub dds_topic: String,
}

/// One enclave of a policy: its path (`/oil/simulator`) and every rule of its profiles.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EnclavePolicy {
    /// The enclave's path, which is also its identity's common name.
    pub path: String,
    /// The DDS rules of all its profiles, in document order.
    pub rules: Vec<Rule>,
}

impl EnclavePolicy {
    /// An enclave allowed every topic and service, SROS2's default for `create_enclave`.
    pub fn allow_all(path: &str) -> EnclavePolicy {
        let rules = ["rt/*", "rq/*", "rr/*", "ros_discovery_info"]
            .into_iter()
            .flat_map(|t| {
                [Access::Publish, Access::Subscribe].map(|access| Rule { verdict: Verdict::Allow, access, dds_topic: t.to_string() })
            })
            .collect();
        EnclavePolicy { path: path.to_string(), rules }
    }

    /// The DDS topics with `verdict` for `access`, each once, in order.
    pub fn topics(&self, verdict: Verdict, access: Access) -> Vec<&str> {
        let mut out: Vec<&str> = Vec::new();
        for r in self.rules.iter().filter(|r| r.verdict == verdict && r.access == access) {
            if !out.contains(&r.dds_topic.as_str()) {
                out.push(&r.dds_topic);
            }
        }
        out
    }
}

/// A whole policy: its enclaves in document order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Policy {
    /// One entry per `<enclave>`.
    pub enclaves: Vec<EnclavePolicy>,
}

impl Policy {
    /// Reads a policy file.
    pub fn read(path: &Path) -> Result<Policy, SecurityError> {
        let text = std::fs::read_to_string(path).map_err(|source| SecurityError::Io { path: path.to_path_buf(), source })?;
        Policy::parse(&text).map_err(|e| SecurityError::Policy(format!("{}: {e}", path.display())))
    }

    /// Parses a policy document.
    pub fn parse(text: &str) -> Result<Policy, String> {
        let doc = roxmltree::Document::parse(text).map_err(|e| format!("not XML: {e}"))?;
        let root = doc.root_element();
        if root.tag_name().name() != "policy" {
            return Err(format!("the root element is <{}>, not <policy>", root.tag_name().name()));
        }
        let mut enclaves = Vec::new();
        for e in elements(root) {
            match e.tag_name().name() {
                "enclaves" => {
                    for enclave in elements(e) {
                        expect(enclave, "enclave")?;
                        enclaves.push(parse_enclave(enclave)?);
                    }
                }
                other => return Err(unsupported(other, e)),
            }
        }
        if enclaves.is_empty() {
            return Err("no <enclave> in <enclaves>".into());
        }
        for (i, a) in enclaves.iter().enumerate() {
            if enclaves[i + 1..].iter().any(|b| b.path == a.path) {
                return Err(format!("enclave {} is given twice", a.path));
            }
        }
        Ok(Policy { enclaves })
    }

    /// The enclave at `path`.
    pub fn enclave(&self, path: &str) -> Option<&EnclavePolicy> {
        self.enclaves.iter().find(|e| e.path == path)
    }
}

fn elements<'a, 'i>(n: roxmltree::Node<'a, 'i>) -> impl Iterator<Item = roxmltree::Node<'a, 'i>> {
    n.children().filter(|c| c.is_element())
}

fn unsupported(tag: &str, n: roxmltree::Node) -> String {
    let what = if n.tag_name().namespace() == Some("http://www.w3.org/2001/XInclude") {
        "XInclude is not supported: write the included profile out".to_string()
    } else if tag == "actions" {
        "actions are not supported (the graph has none)".to_string()
    } else {
        format!("unexpected element <{tag}>")
    };
    let parent = n.parent_element().map(|p| p.tag_name().name().to_string()).unwrap_or_default();
    format!("{what} (in <{parent}>)")
}

fn expect(n: roxmltree::Node, tag: &str) -> Result<(), String> {
    if n.tag_name().name() == tag && n.tag_name().namespace().is_none() {
        Ok(())
    } else {
        Err(unsupported(n.tag_name().name(), n))
    }
}

fn attr<'a>(n: roxmltree::Node<'a, '_>, name: &str) -> Result<&'a str, String> {
    n.attribute(name).ok_or_else(|| format!("<{}> needs the attribute {name}", n.tag_name().name()))
}

fn verdict(v: &str, n: roxmltree::Node) -> Result<Verdict, String> {
    match v {
        "ALLOW" => Ok(Verdict::Allow),
        "DENY" => Ok(Verdict::Deny),
        other => Err(format!("<{}>: `{other}` is neither ALLOW nor DENY", n.tag_name().name())),
    }
}

/// A ROS name of the policy as the absolute name it stands for.
fn resolve(name: &str, ns: &str, node: &str) -> Result<String, String> {
    let join = |a: &str, b: &str| if a.ends_with('/') { format!("{a}{b}") } else { format!("{a}/{b}") };
    let full = if let Some(private) = name.strip_prefix("~/") {
        join(&join(ns, node), private)
    } else if name.starts_with('/') {
        name.to_string()
    } else {
        join(ns, name)
    };
    let ok = full.len() > 1
        && !full.ends_with('/')
        && !full.contains("//")
        && full.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '/' | '*' | '?' | '[' | ']'));
    if ok {
        Ok(full)
    } else {
        Err(format!("`{name}` is not a ROS name (in namespace {ns}, node {node})"))
    }
}

/// An enclave path a node can use: `/`, or an absolute ROS name (`/a/b`: letters, digits, `_`).
pub fn is_enclave_path(path: &str) -> bool {
    path.starts_with('/')
        && (path == "/" || !path.ends_with('/'))
        && !path.contains("//")
        && path.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '/')
}

fn parse_enclave(n: roxmltree::Node) -> Result<EnclavePolicy, String> {
    let path = attr(n, "path")?.to_string();
    if !is_enclave_path(&path) {
        return Err(format!("enclave path `{path}`: an absolute ROS name (/a/b, letters, digits, _)"));
    }
    let mut rules = Vec::new();
    for profiles in elements(n) {
        expect(profiles, "profiles")?;
        for profile in elements(profiles) {
            expect(profile, "profile")?;
            let ns = attr(profile, "ns")?;
            let node = attr(profile, "node")?;
            for group in elements(profile) {
                parse_group(group, ns, node, &mut rules).map_err(|e| format!("enclave {path}, node {node}: {e}"))?;
            }
        }
    }
    Ok(EnclavePolicy { path, rules })
}

fn parse_group(group: roxmltree::Node, ns: &str, node: &str, rules: &mut Vec<Rule>) -> Result<(), String> {
    let (child, kinds): (&str, &[&str]) = match group.tag_name().name() {
        "topics" if group.tag_name().namespace().is_none() => ("topic", &["publish", "subscribe"]),
        "services" if group.tag_name().namespace().is_none() => ("service", &["reply", "request"]),
        other => return Err(unsupported(other, group)),
    };
    let given: Vec<(&str, Verdict)> =
        kinds.iter().filter_map(|k| group.attribute(*k).map(|v| verdict(v, group).map(|v| (*k, v)))).collect::<Result<_, _>>()?;
    if given.is_empty() {
        return Err(format!("<{}> needs {}", group.tag_name().name(), kinds.join(" or ")));
    }
    for item in elements(group) {
        expect(item, child)?;
        let name = item.text().map(str::trim).unwrap_or_default();
        let full = resolve(name, ns, node)?;
        for (kind, v) in &given {
            let mut push = |access, dds_topic: String| rules.push(Rule { verdict: *v, access, dds_topic });
            match *kind {
                "publish" => push(Access::Publish, format!("rt{full}")),
                "subscribe" => push(Access::Subscribe, format!("rt{full}")),
                // A server reads requests and writes replies; a client the other way round.
                "reply" => {
                    push(Access::Subscribe, format!("rq{full}Request"));
                    push(Access::Publish, format!("rr{full}Reply"));
                }
                _ => {
                    push(Access::Publish, format!("rq{full}Request"));
                    push(Access::Subscribe, format!("rr{full}Reply"));
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const POLICY: &str = r#"<?xml version="1.0"?>
<policy version="0.2.0">
  <enclaves>
    <enclave path="/oil/simulator">
      <profiles>
        <profile ns="/" node="simulator">
          <topics publish="ALLOW"><topic>/odom</topic><topic>camera/image_raw</topic></topics>
          <topics subscribe="ALLOW"><topic>/cmd</topic></topics>
          <topics publish="DENY" subscribe="DENY"><topic>secret</topic></topics>
          <services reply="ALLOW"><service>~/get_parameters</service></services>
          <services request="ALLOW"><service>/other/reset</service></services>
        </profile>
      </profiles>
    </enclave>
  </enclaves>
</policy>"#;

    #[test]
    fn a_policy_becomes_dds_topic_rules_resolved_as_sros2_resolves_them() {
        let p = Policy::parse(POLICY).unwrap();
        let e = p.enclave("/oil/simulator").unwrap();
        assert_eq!(
            e.topics(Verdict::Allow, Access::Publish),
            ["rt/odom", "rt/camera/image_raw", "rr/simulator/get_parametersReply", "rq/other/resetRequest"]
        );
        assert_eq!(e.topics(Verdict::Allow, Access::Subscribe), ["rt/cmd", "rq/simulator/get_parametersRequest", "rr/other/resetReply"]);
        assert_eq!(e.topics(Verdict::Deny, Access::Publish), ["rt/secret"]);
        assert_eq!(e.topics(Verdict::Deny, Access::Subscribe), ["rt/secret"]);
    }

    #[test]
    fn a_bad_policy_is_refused_with_the_reason() {
        let bad = |text: &str, says: &str| {
            let err = Policy::parse(text).unwrap_err();
            assert!(err.contains(says), "`{err}` should say `{says}`");
        };
        bad("<policy", "not XML");
        bad("<enclaves/>", "not <policy>");
        bad("<policy><enclaves/></policy>", "no <enclave>");
        bad(r#"<policy><enclaves><enclave path="x"/></enclaves></policy>"#, "enclave path `x`");
        let profile = |body: &str| {
            format!(
                r#"<policy><enclaves><enclave path="/a"><profiles><profile ns="/" node="n">{body}</profile></profiles></enclave></enclaves></policy>"#
            )
        };
        bad(&profile(r#"<topics publish="MAYBE"><topic>x</topic></topics>"#), "neither ALLOW nor DENY");
        bad(&profile(r#"<topics><topic>x</topic></topics>"#), "needs publish or subscribe");
        bad(&profile(r#"<topics publish="ALLOW"><topic>a b</topic></topics>"#), "`a b` is not a ROS name");
        bad(&profile(r#"<actions call="ALLOW"><action>x</action></actions>"#), "actions are not supported");
        bad(&profile(r#"<xi:include xmlns:xi="http://www.w3.org/2001/XInclude" href="common/node.xml"/>"#), "XInclude is not supported");
        let twice = r#"<policy><enclaves><enclave path="/a"/><enclave path="/a"/></enclaves></policy>"#;
        bad(twice, "enclave /a is given twice");
    }

    #[test]
    fn the_default_enclave_is_allowed_everything() {
        let e = EnclavePolicy::allow_all("/x");
        assert_eq!(e.topics(Verdict::Allow, Access::Publish), ["rt/*", "rq/*", "rr/*", "ros_discovery_info"]);
        assert!(e.topics(Verdict::Deny, Access::Subscribe).is_empty());
    }
}
