//! A node's configuration from its command line, as `ros2 run` gives it:
//! `--ros-args` (remaps, namespace, `-p`, `--params-file`), the parameter
//! file (the embedded params/<vehicle>.yaml by default), the node's own
//! parameters (`vehicle`, `use_sim_time` and its [`NodeParams`] struct's
//! fields) and the simulator configuration that any other `-p` sets
//! (`-p rate_hz:=30`, checked there); the QoS overrides
//! (`qos_overrides./TOPIC.subscription.reliability`, ROS 2's names) of the
//! node's section and `-p`, for its topics. Also the teachers, whose gains
//! are their sections of the file.

use crate::params::NodeParams;
use crate::NodeError;
use oil_core::{BoxedPolicy, VehicleKind};
use oil_params::{ParamFile, Params};
use oil_ros::parameters::value_of_json;
use oil_ros::{ParameterTable, QosOverrides, RosArgs};
use oil_sim::SimConfig;
use oil_teacher::{CarTeacher, CarTeacherConfig, UavTeacher, UavTeacherConfig};
use std::collections::BTreeMap;

/// Number of PID teachers per vehicle.
pub const NUM_TEACHERS: usize = 5;

/// The default parameter file of `vehicle`, compiled in: (path, text).
pub fn embedded_params(vehicle: VehicleKind) -> (&'static str, &'static str) {
    match vehicle {
        VehicleKind::Car => ("params/car.yaml", include_str!("../../../params/car.yaml")),
        VehicleKind::Uav => ("params/uav.yaml", include_str!("../../../params/uav.yaml")),
    }
}

/// The parameter file at `path`, or the embedded one of `vehicle`.
pub fn read_param_file(path: Option<&std::path::Path>, vehicle: VehicleKind) -> Result<ParamFile, NodeError> {
    let (origin, text) = match path {
        Some(p) => (
            p.display().to_string(),
            std::fs::read_to_string(p).map_err(|source| NodeError::Io { what: "reading parameter file", path: p.to_path_buf(), source })?,
        ),
        None => {
            let (path, text) = embedded_params(vehicle);
            (format!("{path} (embedded)"), text.to_string())
        }
    };
    Ok(ParamFile::parse(&text, &origin)?)
}

/// The parameters of node `name` in `file`, with `name.param:=value` of `overrides` applied.
pub fn node_params(file: &ParamFile, overrides: &[String], name: &str) -> Result<Params, NodeError> {
    let mut p = file.params_for(&format!("/{name}"));
    let prefix = format!("{name}.");
    for o in overrides {
        if let Some(rest) = o.strip_prefix(&prefix) {
            p.apply_override(rest)?;
        } else if !o.contains('.') || o.split_once(":=").is_none() {
            return Err(NodeError::Config(format!("override `{o}` must be node.param:=value")));
        }
    }
    Ok(p)
}

/// True for a parameter of a node's section that configures the library it
/// runs (the simulator, a teacher's gains): not one of the node's own
/// parameters `node_own`, not a QoS override.
fn configures_a_library(name: &str, node_own: &[String]) -> bool {
    !node_own.iter().any(|n| n == name) && !QosOverrides::is_override(name)
}

/// The simulator configuration of `vehicle` that `file` and `overrides` give, checked.
pub fn sim_config(file: &ParamFile, overrides: &[String], vehicle: VehicleKind) -> Result<SimConfig, NodeError> {
    // The section also holds the simulator node's own parameters (mode, track, ...).
    let node_own = crate::simulator_params::SimulatorParams::names();
    let sim = node_params(file, overrides, "simulator")?
        .retain(|name| configures_a_library(name, &node_own))
        .overlay_on(&SimConfig::for_vehicle(vehicle))?;
    sim.validate().map_err(|e| NodeError::Config(format!("{}: simulator: {e}", file.origin())))?;
    Ok(sim)
}

/// Teacher `k` (1-based) of `vehicle`, its gains from its section of `file`.
pub fn teacher(file: &ParamFile, overrides: &[String], vehicle: VehicleKind, k: usize) -> Result<BoxedPolicy, NodeError> {
    if !(1..=NUM_TEACHERS).contains(&k) {
        return Err(NodeError::Config(format!("teacher {k} does not exist: teachers are 1 to {NUM_TEACHERS}")));
    }
    // The section also holds the teacher node's own parameters (max_idle_s, ...): not gains.
    let params = teacher_gains(file, overrides, k)?;
    if params.names().next().is_none() {
        return Err(NodeError::Config(format!("{}: no `teacher_{k}` section", file.origin())));
    }
    teacher_from(&params, vehicle, &format!("{}: teacher_{k}", file.origin()))
}

/// Teacher `k`'s section of `file`: its gains, speeds, name and character
/// (not the node's own parameters, not QoS overrides).
pub fn teacher_gains(file: &ParamFile, overrides: &[String], k: usize) -> Result<Params, NodeError> {
    let node_own = crate::teacher::TeacherParams::names();
    Ok(node_params(file, overrides, &format!("teacher_{k}"))?.retain(|name| configures_a_library(name, &node_own)))
}

/// A teacher of `vehicle` from its section's `params`, checked; errors start with `origin`.
pub fn teacher_from(params: &Params, vehicle: VehicleKind, origin: &str) -> Result<BoxedPolicy, NodeError> {
    let refused = |e: String| NodeError::Config(format!("{origin}: {e}"));
    Ok(match vehicle {
        VehicleKind::Car => {
            let cfg = params.deserialize::<CarTeacherConfig>()?;
            cfg.check().map_err(refused)?;
            Box::new(CarTeacher::new(cfg))
        }
        VehicleKind::Uav => {
            let cfg = params.deserialize::<UavTeacherConfig>()?;
            cfg.check().map_err(refused)?;
            Box::new(UavTeacher::new(cfg))
        }
    })
}

/// Everything a node's command line configures.
pub struct NodeConfig {
    /// `--ros-args` as parsed.
    pub ros: RosArgs,
    /// `-p vehicle:=` (default car).
    pub vehicle: VehicleKind,
    /// The parameter file.
    pub file: ParamFile,
    /// The node's own `-p` parameters, by name.
    pub own: BTreeMap<String, String>,
    /// Every other `-p`, as `simulator.name:=value`.
    pub overrides: Vec<String>,
    /// `-p qos_overrides.…:=value`, as written.
    pub qos: Vec<String>,
    /// The simulator configuration (a node's control period is its step).
    pub sim: SimConfig,
}

/// The JSON text of a configuration (for a digest: serde_json writes floats exactly).
fn json<T: serde::Serialize>(value: &T) -> String {
    serde_json::to_string(value).unwrap_or_default()
}

impl NodeConfig {
    /// Splits `-p` into the node's `own_keys` (and `vehicle`, `use_sim_time`)
    /// and simulator parameters, and reads the parameter file.
    pub fn from_args(args: &[String], own_keys: &[&str]) -> Result<NodeConfig, NodeError> {
        let (ros, rest) = RosArgs::parse(args)?;
        if !rest.is_empty() {
            return Err(NodeError::Config(format!("unexpected arguments {rest:?}: node arguments go after --ros-args")));
        }
        let mut own = BTreeMap::new();
        let mut overrides = Vec::new();
        let mut qos = Vec::new();
        for p in &ros.params {
            let Some((k, v)) = p.split_once(":=") else { return Err(NodeError::Config(format!("`-p {p}`: expected name:=value"))) };
            if QosOverrides::is_override(k) {
                qos.push(p.clone());
            } else if k == "vehicle" || k == "use_sim_time" || own_keys.contains(&k) {
                own.insert(k.to_string(), v.to_string());
            } else {
                overrides.push(format!("simulator.{p}"));
            }
        }
        let vehicle = match own.get("vehicle") {
            Some(v) => v.parse().map_err(|e| NodeError::Config(format!("-p vehicle: {e}")))?,
            None => VehicleKind::Car,
        };
        if ros.params_files.len() > 1 {
            return Err(NodeError::Config(format!("one --params-file at most (got {})", ros.params_files.len())));
        }
        let file = read_param_file(ros.params_files.first().map(std::path::PathBuf::as_path), vehicle)?;
        let sim = sim_config(&file, &overrides, vehicle)?;
        Ok(NodeConfig { ros, vehicle, file, own, overrides, qos, sim })
    }

    /// The same for a node whose own parameters are `P`'s fields.
    pub fn for_node<P: NodeParams>(args: &[String]) -> Result<NodeConfig, NodeError> {
        let names = P::names();
        NodeConfig::from_args(args, &names.iter().map(String::as_str).collect::<Vec<_>>())
    }

    /// The node's own parameters `P`: its section `node` of the parameter
    /// file (in the namespace `--ros-args` gives), then `-p`.
    pub fn params<P: NodeParams>(&self, node: &str) -> Result<P, NodeError> {
        let mut p = self.file.params_for(&self.fqn(node));
        let mut cli = Params::new("command line (-p)");
        for (k, v) in &self.own {
            cli.apply_override(&format!("{k}:={v}"))?;
        }
        p.merge(&cli);
        Ok(P::from_params(&p)?)
    }

    fn fqn(&self, node: &str) -> String {
        format!("{}/{node}", self.ros.namespace_or_root().trim_end_matches('/'))
    }

    /// `--ros-args` with the QoS overrides of section `node` of the parameter
    /// file and of `-p` (which wins), checked: what the node joins DDS with.
    pub fn ros_for(&self, node: &str) -> Result<RosArgs, NodeError> {
        let mut p = self.file.params_for(&self.fqn(node)).retain(QosOverrides::is_override);
        let mut cli = Params::new("command line (-p)");
        for a in &self.qos {
            cli.apply_override(a)?;
        }
        p.merge(&cli);
        let mut ros = self.ros.clone();
        ros.qos_overrides = QosOverrides::parse(p.entries())?;
        Ok(ros)
    }

    /// Own parameter `key` parsed, or `default`.
    pub fn get<T: std::str::FromStr>(&self, key: &str, default: T) -> Result<T, NodeError>
    where
        T::Err: std::fmt::Display,
    {
        match self.own.get(key) {
            None => Ok(default),
            Some(v) => v.parse().map_err(|e| NodeError::Config(format!("parameter {key}:=`{v}`: {e}"))),
        }
    }

    /// A digest of what a rollout depends on besides its job: the vehicle,
    /// the feature layout, the simulator's configuration and every teacher's
    /// gains (FNV-1a over their JSON). A supervisor and a rollout worker with
    /// the same digest roll out the same world.
    pub fn rollout_digest(&self) -> Result<u64, NodeError> {
        let mut text = format!("{} {} {}", self.vehicle, oil_learn::FEATURE_VERSION, json(&self.sim));
        for k in 1..=NUM_TEACHERS {
            let gains = teacher_gains(&self.file, &self.overrides, k)?;
            text += &match self.vehicle {
                VehicleKind::Car => json(&gains.deserialize::<CarTeacherConfig>()?),
                VehicleKind::Uav => json(&gains.deserialize::<UavTeacherConfig>()?),
            };
        }
        Ok(text.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)))
    }

    /// Teacher `k` of this node's vehicle.
    pub fn teacher(&self, k: usize) -> Result<BoxedPolicy, NodeError> {
        teacher(&self.file, &self.overrides, self.vehicle, k)
    }

    /// What node `node` answers on ROS 2's parameter services: its own
    /// parameters `own` as it runs with them (defaults included), every other
    /// entry of its section of the parameter file (a teacher's gains, the
    /// simulator's configuration, QoS overrides), `vehicle` and
    /// `use_sim_time`; each described by where its value came from. `live`
    /// names those that take effect at once; the rest are read only.
    pub fn parameter_table<P: NodeParams>(&self, node: &str, own: &P, live: &dyn Fn(&str) -> bool) -> Result<ParameterTable, NodeError> {
        let mut section = self.file.params_for(&self.fqn(node));
        if node == "simulator" {
            // The simulator's configuration as `-p` changed it (other nodes' `-p` configure the simulator too, not them).
            section.merge(
                &node_params(&self.file, &self.overrides, node)?
                    .retain(|n| self.overrides.iter().any(|o| o.starts_with(&format!("simulator.{n}:=")))),
            );
        }
        let mut values: BTreeMap<String, serde_json::Value> =
            section.entries().map(|(name, value, _)| (name.to_string(), value.clone())).collect();
        if let Ok(serde_json::Value::Object(fields)) = serde_json::to_value(own) {
            values.extend(fields);
        }
        values.insert("vehicle".into(), self.vehicle.as_str().into());
        values.insert("use_sim_time".into(), self.own.get("use_sim_time").is_some_and(|v| v == "true").into());
        let mut table = ParameterTable::new();
        for (name, value) in &values {
            let source = if self.own.contains_key(name) {
                "set by -p".to_string()
            } else {
                section.entries().find(|(n, _, _)| n == name).map_or("the node's default".to_string(), |(_, _, s)| format!("set in {s}"))
            };
            if let Some(v) = value_of_json(value) {
                table.declare(name, v, live(name), &format!("{name}: {source}"));
            }
        }
        Ok(table)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(a: &[&str]) -> Vec<String> {
        a.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn own_parameters_and_simulator_parameters_are_told_apart() {
        let c = NodeConfig::from_args(
            &args(&["--ros-args", "-p", "vehicle:=uav", "-p", "teacher_id:=2", "-p", "rate_hz:=30"]),
            &["teacher_id"],
        )
        .unwrap();
        assert_eq!(
            (c.vehicle, c.own["teacher_id"].as_str(), c.overrides.as_slice()),
            (VehicleKind::Uav, "2", &["simulator.rate_hz:=30".to_string()][..])
        );
        assert!((c.sim.dt() - 1.0 / 30.0).abs() < 1e-6);
        assert_eq!(c.teacher(2).unwrap().name(), "teacher2");
        assert!(c.teacher(6).err().unwrap().to_string().contains("teacher 6 does not exist"));
    }

    #[test]
    fn qos_overrides_come_from_the_nodes_section_and_the_command_line_and_configure_nothing_else() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("p.yaml");
        let (_, car) = embedded_params(VehicleKind::Car);
        let section = "teacher_2:\n  ros__parameters:\n";
        let qos = "    qos_overrides:\n      /odom:\n        subscription:\n          reliability: best_effort\n          depth: 2\n";
        assert!(car.contains(section));
        std::fs::write(&file, car.replacen(section, &format!("{section}{qos}"), 1)).unwrap();
        let f = file.to_str().unwrap();
        let c = NodeConfig::from_args(
            &args(&["--ros-args", "--params-file", f, "-p", "teacher_id:=2", "-p", "qos_overrides./odom.subscription.depth:=4"]),
            &["teacher_id"],
        )
        .unwrap();
        // Neither the simulator's configuration nor teacher 2's gains take them for theirs.
        assert_eq!(c.teacher(2).unwrap().name(), "teacher2");
        let qos = c.ros_for("teacher_2").unwrap().qos_overrides;
        let odom = qos.apply("/odom", oil_ros::qos_overrides::Endpoint::Subscription, oil_ros::qos::commands());
        assert_eq!(odom.reliability, ros2_client::qos::Reliability::BestEffort);
        assert_eq!(odom.history, ros2_client::qos::History::KeepLast { depth: 4 }, "-p wins over the file");
        assert!(
            c.ros_for("teacher_1").unwrap().qos_overrides.topics().all(|(t, _)| t == "/odom"),
            "the command line's applies to every node"
        );
        let err = NodeConfig::from_args(&args(&["--ros-args", "-p", "qos_overrides./odom.subscription.reliability:=maybe"]), &[])
            .unwrap()
            .ros_for("teacher_1")
            .unwrap_err()
            .to_string();
        assert!(err.contains("command line (-p): parameter `qos_overrides./odom.subscription.reliability`: `maybe`"), "{err}");
    }

    #[test]
    fn a_parameter_file_with_a_negative_elevator_limit_is_refused_not_a_teacher_panic() {
        // oil-fuzz's finding (params, seed 2, input 939660): the file loaded and the teacher panicked later.
        let (_, uav) = embedded_params(VehicleKind::Uav);
        let bad = uav.replacen("max_elevator: 0.6", "max_elevator: -16", 1);
        assert_ne!(bad, uav);
        let file = ParamFile::parse(&bad, "bad.yaml").unwrap();
        let errors: Vec<String> =
            (1..=NUM_TEACHERS).filter_map(|k| teacher(&file, &[], VehicleKind::Uav, k).err().map(|e| e.to_string())).collect();
        assert_eq!(errors.len(), 1, "{errors:?}");
        assert!(
            errors[0].starts_with("bad.yaml: teacher_") && errors[0].contains("max_elevator -16: a fraction of full stick"),
            "{errors:?}"
        );
    }

    #[test]
    fn a_simulator_parameter_that_does_not_exist_is_refused() {
        let err = NodeConfig::from_args(&args(&["--ros-args", "-p", "rate_hx:=30"]), &[]).err().unwrap().to_string();
        assert!(err.contains("rate_hx"), "{err}");
        let err = NodeConfig::from_args(&args(&["stray", "--ros-args"]), &[]).err().unwrap().to_string();
        assert!(err.contains("node arguments go after --ros-args"), "{err}");
    }
}
