//! The flat parameter set of one node, and its conversion into typed configuration.

use crate::ParamError;
use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_json::{Map, Value};
use std::collections::BTreeMap;

/// Parameters of one node: dotted name -> value, each remembering its source.
#[derive(Debug, Clone, Default)]
pub struct Params {
    values: BTreeMap<String, (Value, String)>,
    origin: String,
}

impl Params {
    /// An empty set; `origin` names it in errors when nothing else does.
    pub fn new(origin: impl Into<String>) -> Params {
        Params { values: BTreeMap::new(), origin: origin.into() }
    }

    /// Sets `name` to `value`, remembering `source` for error messages.
    pub fn insert(&mut self, name: String, value: Value, source: &str) {
        self.values.insert(name, (value, source.to_string()));
    }

    /// Applies a command-line override `name:=value`; the value is read as YAML
    /// (`3` is an integer, `true` a bool, `[1, 2]` a list, anything else a string).
    pub fn apply_override(&mut self, assignment: &str) -> Result<(), ParamError> {
        let (name, raw) = assignment.split_once(":=").ok_or_else(|| ParamError::Override(assignment.to_string()))?;
        let name = name.trim();
        if name.is_empty() {
            return Err(ParamError::Override(assignment.to_string()));
        }
        let value = serde_norway::from_str::<serde_norway::Value>(raw)
            .ok()
            .and_then(|v| serde_json::to_value(v).ok())
            .unwrap_or_else(|| Value::String(raw.to_string()));
        self.insert(name.to_string(), value, "command line (-p)");
        Ok(())
    }

    /// The value of `name`, if set.
    pub fn get(&self, name: &str) -> Option<&Value> {
        self.values.get(name).map(|(v, _)| v)
    }

    /// Every parameter: name, value and where it was set.
    pub fn entries(&self) -> impl Iterator<Item = (&str, &Value, &str)> {
        self.values.iter().map(|(k, (v, source))| (k.as_str(), v, source.as_str()))
    }

    /// Names of every parameter set.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.values.keys().map(String::as_str)
    }

    /// Copies every parameter of `other` over this set.
    pub fn merge(&mut self, other: &Params) {
        for (k, v) in &other.values {
            self.values.insert(k.clone(), v.clone());
        }
    }

    /// The parameters whose name `keep` accepts (a node's own, out of a
    /// section that also configures its libraries).
    pub fn retain(&self, keep: impl Fn(&str) -> bool) -> Params {
        let values = self.values.iter().filter(|(k, _)| keep(k)).map(|(k, v)| (k.clone(), v.clone())).collect();
        Params { values, origin: self.origin.clone() }
    }

    /// The parameters under `prefix.` with the prefix removed.
    pub fn section(&self, prefix: &str) -> Params {
        let dotted = format!("{prefix}.");
        let values = self.values.iter().filter_map(|(k, v)| k.strip_prefix(&dotted).map(|rest| (rest.to_string(), v.clone()))).collect();
        Params { values, origin: self.origin.clone() }
    }

    /// Builds a typed configuration from these parameters: dotted names become
    /// nested fields. Fields the type does not know are an error only if the type
    /// says so (`#[serde(deny_unknown_fields)]`).
    pub fn deserialize<T: DeserializeOwned>(&self) -> Result<T, ParamError> {
        let mut root = Map::new();
        for (name, (value, _)) in &self.values {
            insert_nested(&mut root, name, value.clone());
        }
        serde_path_to_error::deserialize(Value::Object(root)).map_err(|e| {
            let name = e.path().to_string();
            let origin = self.values.get(&name).map(|(_, s)| s.clone()).unwrap_or_else(|| self.origin.clone());
            ParamError::Value { origin, name, message: e.into_inner().to_string() }
        })
    }
}

impl Params {
    /// Builds `T` from `defaults` with these parameters on top, so that a file
    /// may set only some fields of a configuration.
    pub fn overlay_on<T: Serialize + DeserializeOwned>(&self, defaults: &T) -> Result<T, ParamError> {
        let value = serde_json::to_value(defaults).map_err(|e| ParamError::Value {
            origin: "defaults".into(),
            name: String::new(),
            message: e.to_string(),
        })?;
        let mut base = Params::new(self.origin.clone());
        flatten_into(&mut base, "", &value);
        base.merge(self);
        base.deserialize()
    }
}

fn flatten_into(p: &mut Params, prefix: &str, v: &Value) {
    match v {
        Value::Object(m) => {
            for (k, child) in m {
                let name = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                flatten_into(p, &name, child);
            }
        }
        other => p.insert(prefix.to_string(), other.clone(), "defaults"),
    }
}

fn insert_nested(root: &mut Map<String, Value>, name: &str, value: Value) {
    match name.split_once('.') {
        None => {
            root.insert(name.to_string(), value);
        }
        Some((head, rest)) => {
            let child = root.entry(head.to_string()).or_insert_with(|| Value::Object(Map::new()));
            if !child.is_object() {
                *child = Value::Object(Map::new());
            }
            if let Value::Object(m) = child {
                insert_nested(m, rest, value);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, serde::Serialize, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct Camera {
        width: u32,
        height: u32,
    }
    #[derive(Debug, Deserialize, PartialEq)]
    struct Cfg {
        rate_hz: f64,
        camera: Camera,
    }

    fn sample() -> Params {
        let mut p = Params::new("test.yaml");
        p.insert("rate_hz".into(), Value::from(60.0), "test.yaml");
        p.insert("camera.width".into(), Value::from(320), "test.yaml");
        p.insert("camera.height".into(), Value::from(180), "test.yaml");
        p
    }

    #[test]
    fn nested_deserialize() {
        let cfg: Cfg = sample().deserialize().unwrap();
        assert_eq!(cfg, Cfg { rate_hz: 60.0, camera: Camera { width: 320, height: 180 } });
    }

    #[test]
    fn overrides_are_typed() {
        let mut p = sample();
        p.apply_override("camera.width:=640").unwrap();
        let cfg: Cfg = p.deserialize().unwrap();
        assert_eq!(cfg.camera.width, 640);
        assert!(p.apply_override("novalue").is_err());
    }

    #[test]
    fn bad_value_names_parameter_and_source() {
        let mut p = sample();
        p.apply_override("camera.width:=wide").unwrap();
        let e = p.deserialize::<Cfg>().unwrap_err().to_string();
        assert!(e.contains("camera.width") && e.contains("command line"), "{e}");
    }

    #[test]
    fn overlay_keeps_unset_defaults() {
        #[derive(Debug, serde::Serialize, Deserialize, PartialEq)]
        struct D {
            a: i32,
            b: Camera,
        }
        let mut p = Params::new("x.yaml");
        p.insert("b.width".into(), Value::from(7), "x.yaml");
        let d: D = p.overlay_on(&D { a: 1, b: Camera { width: 2, height: 3 } }).unwrap();
        assert_eq!(d, D { a: 1, b: Camera { width: 7, height: 3 } });
    }

    #[test]
    fn section_strips_prefix() {
        let cam: Camera = sample().section("camera").deserialize().unwrap();
        assert_eq!(cam.width, 320);
    }

    #[test]
    fn retain_keeps_the_named_parameters_and_their_sources() {
        let mut p = sample();
        p.apply_override("max_idle_s:=2.5").unwrap();
        let own = p.retain(|k| k == "max_idle_s");
        assert_eq!(own.names().collect::<Vec<_>>(), ["max_idle_s"]);
        #[derive(Debug, Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Own {
            #[allow(dead_code)]
            max_idle_s: u32,
        }
        let err = own.deserialize::<Own>().unwrap_err().to_string();
        assert!(err.starts_with("command line (-p): parameter `max_idle_s`"), "{err}");
    }
}
