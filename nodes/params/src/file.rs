//! One parameter file: its node sections, each flattened to dotted names.

use crate::{ParamError, Params};
use serde_json::Value;
use std::collections::BTreeMap;

/// A parsed ROS 2 parameter file.
#[derive(Debug, Clone, Default)]
pub struct ParamFile {
    origin: String,
    /// Node key as written (`/**`, `simulator`, `/oil/simulator`) -> flat parameters.
    sections: Vec<(String, BTreeMap<String, Value>)>,
}

impl ParamFile {
    /// Parses `text`; `origin` (usually the file path) is used in error messages.
    pub fn parse(text: &str, origin: &str) -> Result<ParamFile, ParamError> {
        let yaml: serde_norway::Value =
            serde_norway::from_str(text).map_err(|e| ParamError::Yaml { origin: origin.to_string(), message: e.to_string() })?;
        let layout = |message: String| ParamError::Layout { origin: origin.to_string(), message };
        let root: Value = serde_json::to_value(&yaml).map_err(|e| layout(format!("unsupported YAML value: {e}")))?;
        let mut file = ParamFile { origin: origin.to_string(), sections: Vec::new() };
        let nodes = match root {
            Value::Object(m) => m,
            Value::Null => return Ok(file),
            _ => return Err(layout("the top level must map node names to `ros__parameters`".into())),
        };
        for (node, body) in nodes {
            let Value::Object(mut body) = body else {
                return Err(layout(format!("node `{node}` must be a mapping with a `ros__parameters` key")));
            };
            let Some(params) = body.remove("ros__parameters") else {
                return Err(layout(format!("node `{node}` has no `ros__parameters` key")));
            };
            let Value::Object(params) = params else {
                return Err(layout(format!("`{node}.ros__parameters` must be a mapping")));
            };
            let mut flat = BTreeMap::new();
            flatten("", &Value::Object(params), &mut flat);
            file.sections.push((node, flat));
        }
        Ok(file)
    }

    /// Where this file came from.
    pub fn origin(&self) -> &str {
        &self.origin
    }

    /// The node keys present, in file order.
    pub fn nodes(&self) -> impl Iterator<Item = &str> {
        self.sections.iter().map(|(n, _)| n.as_str())
    }

    /// The parameters that apply to the node with fully qualified name `fqn`
    /// (e.g. `/simulator` or `/oil/teacher_1`): the wildcard sections first, then
    /// sections naming the node with or without its namespace.
    pub fn params_for(&self, fqn: &str) -> Params {
        let fqn = if fqn.starts_with('/') { fqn.to_string() } else { format!("/{fqn}") };
        let base = fqn.rsplit('/').next().unwrap_or("").to_string();
        let mut params = Params::new(self.origin.clone());
        let ranked = |key: &str| -> Option<u8> {
            if key == "/**" || key == "**" {
                Some(0)
            } else if let Some(name) = key.strip_prefix("/**/") {
                (name == base).then_some(1)
            } else if key == base {
                Some(1)
            } else {
                let k = if key.starts_with('/') { key.to_string() } else { format!("/{key}") };
                (k == fqn).then_some(2)
            }
        };
        for rank in 0..=2 {
            for (key, flat) in &self.sections {
                if ranked(key) == Some(rank) {
                    for (name, value) in flat {
                        params.insert(name.clone(), value.clone(), &self.origin);
                    }
                }
            }
        }
        params
    }
}

fn flatten(prefix: &str, v: &Value, out: &mut BTreeMap<String, Value>) {
    match v {
        Value::Object(m) => {
            for (k, child) in m {
                let name = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                flatten(&name, child, out);
            }
        }
        other => {
            out.insert(prefix.to_string(), other.clone());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "
/**:
  ros__parameters:
    rate_hz: 60.0
    camera:
      width: 320
simulator:
  ros__parameters:
    camera:
      width: 160
    mode: lockstep
/oil/teacher_1:
  ros__parameters:
    target_speed: 12.5
";

    #[test]
    fn wildcard_then_node_overrides() {
        let f = ParamFile::parse(TEXT, "car.yaml").unwrap();
        let p = f.params_for("/simulator");
        assert_eq!(p.get("camera.width"), Some(&Value::from(160)));
        assert_eq!(p.get("rate_hz"), Some(&Value::from(60.0)));
        assert_eq!(p.get("mode"), Some(&Value::from("lockstep")));
        assert_eq!(f.params_for("/oil/teacher_1").get("target_speed"), Some(&Value::from(12.5)));
        assert!(f.params_for("/teacher_1").get("target_speed").is_none());
    }

    #[test]
    fn layout_errors_name_the_file() {
        let e = ParamFile::parse("simulator:\n  rate: 3\n", "bad.yaml").unwrap_err().to_string();
        assert!(e.contains("bad.yaml") && e.contains("ros__parameters"), "{e}");
        let e = ParamFile::parse("a: [1,\n", "broken.yaml").unwrap_err().to_string();
        assert!(e.contains("broken.yaml") && e.contains("YAML"), "{e}");
    }
}
