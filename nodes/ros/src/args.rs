//! ROS 2 command-line arguments (`--ros-args ... [--]`), which ros2-client
//! does not read: remaps `-r from:=to` (`__ns` and `__node` included),
//! parameters `-p name:=value`, `--params-file FILE`, `--log-level LEVEL`,
//! the security enclave `-e` / `--enclave NAME`;
//! and topic-name resolution against the node's namespace and the remaps.

use crate::RosError;
use std::path::PathBuf;

/// What `--ros-args` said.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RosArgs {
    /// `-r from:=to` rules, in order (the first match wins, as in rcl).
    pub remaps: Vec<(String, String)>,
    /// `-r __ns:=/ns`.
    pub namespace: Option<String>,
    /// `-r __node:=name`.
    pub node_name: Option<String>,
    /// `-p name:=value`, as written (parsed by oil-params).
    pub params: Vec<String>,
    /// `--params-file FILE`, in order.
    pub params_files: Vec<PathBuf>,
    /// `--log-level LEVEL`.
    pub log_level: Option<String>,
    /// `--enclave NAME` (`-e`): the node's DDS Security enclave.
    pub enclave: Option<String>,
    /// The QoS overrides of the node's parameters (`qos_overrides.*`), set by
    /// whoever reads its parameter file and `-p` (oil-nodes' `NodeConfig`).
    pub qos_overrides: crate::QosOverrides,
}

fn split_rule(s: &str, flag: &str) -> Result<(String, String), RosError> {
    match s.split_once(":=") {
        Some((a, b)) if !a.is_empty() && !b.is_empty() => Ok((a.to_string(), b.to_string())),
        _ => Err(RosError::Args(format!("`{flag} {s}`: expected NAME:=VALUE"))),
    }
}

impl RosArgs {
    /// Parses `args` (without the program name): everything between each
    /// `--ros-args` and the next `--` (or the end) is ROS's; the rest is
    /// returned for the program.
    pub fn parse<S: AsRef<str>>(args: &[S]) -> Result<(RosArgs, Vec<String>), RosError> {
        let mut out = RosArgs::default();
        let mut rest = Vec::new();
        let mut ros = false;
        let mut it = args.iter().map(|s| s.as_ref());
        while let Some(a) = it.next() {
            if a == "--ros-args" {
                ros = true;
                continue;
            }
            if !ros {
                rest.push(a.to_string());
                continue;
            }
            let mut value = |flag: &str| it.next().map(str::to_string).ok_or_else(|| RosError::Args(format!("`{flag}` needs a value")));
            match a {
                "--" => ros = false,
                "-r" | "--remap" => {
                    let (from, to) = split_rule(&value(a)?, a)?;
                    match from.as_str() {
                        "__ns" => out.namespace = Some(normalise_namespace(&to)?),
                        "__node" | "__name" => out.node_name = Some(to),
                        _ => out.remaps.push((from, to)),
                    }
                }
                "-p" | "--param" => {
                    let v = value(a)?;
                    split_rule(&v, a)?;
                    out.params.push(v);
                }
                "--params-file" => out.params_files.push(PathBuf::from(value(a)?)),
                "--log-level" => out.log_level = Some(value(a)?),
                "-e" | "--enclave" => out.enclave = Some(value(a)?),
                "--enable-rosout-logs" | "--disable-rosout-logs" | "--enable-stdout-logs" | "--disable-stdout-logs" => {}
                other => return Err(RosError::Args(format!("unknown ROS argument `{other}`"))),
            }
        }
        Ok((out, rest))
    }

    /// The namespace, `/` when none was given.
    pub fn namespace_or_root(&self) -> &str {
        self.namespace.as_deref().unwrap_or("/")
    }

    /// The fully qualified name of topic `name` for this node: relative
    /// names are put in the namespace (`~/x` in the node's private one), then
    /// the first remap whose left side matches the name as written or as
    /// resolved gives the final name.
    pub fn resolve_topic(&self, node_name: &str, name: &str) -> String {
        let ns = self.namespace_or_root();
        let expand = |n: &str| -> String {
            if let Some(private) = n.strip_prefix("~/") {
                join(&join(ns, node_name), private)
            } else if n.starts_with('/') {
                n.to_string()
            } else {
                join(ns, n)
            }
        };
        let resolved = expand(name);
        for (from, to) in &self.remaps {
            if from == name || expand(from) == resolved {
                return expand(to);
            }
        }
        resolved
    }
}

fn join(ns: &str, name: &str) -> String {
    if ns == "/" {
        format!("/{name}")
    } else {
        format!("{}/{name}", ns.trim_end_matches('/'))
    }
}

fn normalise_namespace(ns: &str) -> Result<String, RosError> {
    let trimmed = ns.trim_start_matches('/').trim_end_matches('/');
    let ok = trimmed.is_empty() || trimmed.split('/').all(|p| !p.is_empty() && p.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'));
    if !ok {
        return Err(RosError::Args(format!("`{ns}` is not a valid namespace")));
    }
    Ok(format!("/{trimmed}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_ros_args_and_keeps_the_rest() {
        let args = [
            "--mode",
            "x",
            "--ros-args",
            "-r",
            "__ns:=/robot",
            "-r",
            "__node:=sim2",
            "-r",
            "/camera/image_raw:=/real_cam/image",
            "-p",
            "rate_hz:=30",
            "--params-file",
            "a.yaml",
            "--log-level",
            "debug",
            "--",
            "tail",
        ];
        let (r, rest) = RosArgs::parse(&args).unwrap();
        assert_eq!(rest, ["--mode", "x", "tail"]);
        assert_eq!(r.namespace.as_deref(), Some("/robot"));
        assert_eq!(r.node_name.as_deref(), Some("sim2"));
        assert_eq!(r.params, ["rate_hz:=30"]);
        assert_eq!(r.params_files, [PathBuf::from("a.yaml")]);
        assert_eq!(r.log_level.as_deref(), Some("debug"));
        assert_eq!(r.resolve_topic("sim2", "/camera/image_raw"), "/real_cam/image");
        assert_eq!(r.resolve_topic("sim2", "odom"), "/robot/odom");
        assert_eq!(r.resolve_topic("sim2", "~/status"), "/robot/sim2/status");
        assert_eq!(r.resolve_topic("sim2", "/odom"), "/odom");
    }

    #[test]
    fn relative_remaps_match_resolved_names() {
        let (r, _) = RosArgs::parse(&["--ros-args", "-r", "__ns:=ns1", "-r", "cmd:=/teacher_1/cmd"]).unwrap();
        assert_eq!(r.resolve_topic("n", "cmd"), "/teacher_1/cmd");
        assert_eq!(r.resolve_topic("n", "/ns1/cmd"), "/teacher_1/cmd");
        assert_eq!(r.resolve_topic("n", "other"), "/ns1/other");
    }

    #[test]
    fn bad_arguments_say_what_is_wrong() {
        for (args, needle) in [
            (vec!["--ros-args", "-r", "nonsense"], "NAME:=VALUE"),
            (vec!["--ros-args", "-p"], "needs a value"),
            (vec!["--ros-args", "--frobnicate"], "--frobnicate"),
            (vec!["--ros-args", "-r", "__ns:=/a//b"], "namespace"),
        ] {
            let e = RosArgs::parse(&args).unwrap_err().to_string();
            assert!(e.contains(needle), "{args:?}: {e}");
        }
    }
}
