//! Typed node parameters: each node's own parameters are one serde struct
//! (`#[serde(default, deny_unknown_fields)]`), read through `oil-params`
//! from the node's section of the parameter file and from `-p name:=value`
//! alike, so a wrong value names the parameter and where it came from.

use oil_params::{ParamError, Params};
use serde::de::DeserializeOwned;
use serde::Serialize;

/// A node's own parameters.
pub trait NodeParams: Serialize + DeserializeOwned + Default {
    /// The names it has: its fields.
    fn names() -> Vec<String> {
        match serde_json::to_value(Self::default()) {
            Ok(serde_json::Value::Object(m)) => m.keys().cloned().collect(),
            _ => Vec::new(),
        }
    }

    /// Its values out of `params` (the node's file section and `-p`), the
    /// defaults for the rest. Names it does not have are left to the
    /// configuration of the libraries the node runs (a teacher's gains).
    fn from_params(params: &Params) -> Result<Self, ParamError> {
        let names = Self::names();
        params.retain(|k| names.iter().any(|n| n == k)).overlay_on(&Self::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::ControlParams;
    use crate::perception::PerceptionParams;
    use crate::publish_model::PublishModelParams;
    use crate::teacher::TeacherParams;

    #[test]
    fn every_node_names_its_parameters() {
        assert_eq!(TeacherParams::names(), ["max_idle_s", "teacher_id"]);
        assert_eq!(ControlParams::names(), ["max_idle_s", "model"]);
        assert_eq!(PerceptionParams::names(), ["fit_frames", "kernels", "max_idle_s", "model"]);
        assert_eq!(PublishModelParams::names(), ["hold_s", "model", "version"]);
    }

    #[test]
    fn a_node_reads_its_own_parameters_typed_and_names_a_wrong_one() {
        let mut p = Params::new("params/car.yaml");
        p.insert("kp".into(), serde_json::json!(0.5), "params/car.yaml");
        p.apply_override("teacher_id:=3").unwrap();
        let t = TeacherParams::from_params(&p).unwrap();
        assert_eq!(t, TeacherParams { teacher_id: 3, max_idle_s: 0.0 }, "the gains are the teacher's, not the node's");
        p.apply_override("max_idle_s:=soon").unwrap();
        let err = TeacherParams::from_params(&p).unwrap_err().to_string();
        assert!(err.starts_with("command line (-p): parameter `max_idle_s`"), "{err}");
    }
}
