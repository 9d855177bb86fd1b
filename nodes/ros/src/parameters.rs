//! ROS 2's parameter services for a node (`ros2 param list | get | set |
//! describe /NODE`): the six rcl_interfaces services on `~/list_parameters`,
//! `~/get_parameters`, `~/get_parameter_types`, `~/describe_parameters`,
//! `~/set_parameters` and `~/set_parameters_atomically`, served by the
//! node's own thread, woken by the [`Executor`] like any input.
//!
//! [`ParameterTable`] holds the node's parameters as it runs with them
//! (from its parameter file and `-p`) and which may change while it runs.
//! A set is refused with the reason — a parameter that does not exist, one
//! that only takes effect at start (`restart the node with -p NAME:=VALUE`),
//! a change of type — before the node's own `apply` sees it; `apply` checks
//! the value the way the node's typed parameters do and puts it into effect
//! at once, or refuses it with its reason. An atomic set applies all or none.
//!
//! Requests and replies use the service mapping of the ROS 2 middleware the
//! peers use ([`crate::node::service_mapping`]).

use crate::service::Server;
use crate::{Executor, RosError, RosNode};
use ros2_client::parameters::raw;
use ros2_client::parameters::ParameterValue;
use ros2_client::rcl_interfaces::*;
use ros2_client::Message;
use std::collections::BTreeMap;

/// A parameter's name and its new value.
pub type Change = (String, ParameterValue);

/// What a node does with accepted changes: puts them into effect, or refuses them with the reason.
pub type Apply<'a> = dyn FnMut(&[Change]) -> Result<(), String> + 'a;

/// One parameter of a node.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Its value now.
    pub value: ParameterValue,
    /// True when a set takes effect while the node runs; otherwise it is read only.
    pub live: bool,
    /// What it is, for `ros2 param describe`.
    pub description: String,
}

/// A node's parameters; see the module doc.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ParameterTable {
    entries: BTreeMap<String, Parameter>,
}

/// The ROS 2 type number of a value (rcl_interfaces/ParameterType).
fn type_of(v: &ParameterValue) -> u8 {
    raw::ParameterValue::from(v.clone()).ptype
}

fn type_name(t: u8) -> &'static str {
    ["not set", "bool", "integer", "double", "string", "byte array", "bool array", "integer array", "double array", "string array"]
        .get(t as usize)
        .copied()
        .unwrap_or("unknown type")
}

/// A JSON value (as a parameter file or `-p` gives it) as a ROS 2 parameter value:
/// numbers that are integers stay integers, homogeneous lists become arrays.
pub fn value_of_json(v: &serde_json::Value) -> Option<ParameterValue> {
    use serde_json::Value as J;
    Some(match v {
        J::Bool(b) => ParameterValue::Boolean(*b),
        J::Number(n) => match n.as_i64() {
            Some(i) => ParameterValue::Integer(i),
            None => ParameterValue::Double(n.as_f64()?),
        },
        J::String(s) => ParameterValue::String(s.clone()),
        J::Array(a) if a.is_empty() => ParameterValue::StringArray(Vec::new()),
        J::Array(a) if a.iter().all(J::is_boolean) => ParameterValue::BooleanArray(a.iter().filter_map(J::as_bool).collect()),
        J::Array(a) if a.iter().all(|x| x.as_i64().is_some()) => ParameterValue::IntegerArray(a.iter().filter_map(J::as_i64).collect()),
        J::Array(a) if a.iter().all(J::is_number) => ParameterValue::DoubleArray(a.iter().filter_map(J::as_f64).collect()),
        J::Array(a) if a.iter().all(J::is_string) => {
            ParameterValue::StringArray(a.iter().filter_map(|x| x.as_str().map(String::from)).collect())
        }
        J::Null | J::Array(_) | J::Object(_) => return None,
    })
}

/// A ROS 2 parameter value as JSON, what the node's typed parameters are read from.
pub fn json_of_value(v: &ParameterValue) -> serde_json::Value {
    use serde_json::Value as J;
    match v {
        ParameterValue::NotSet => J::Null,
        ParameterValue::Boolean(b) => J::from(*b),
        ParameterValue::Integer(i) => J::from(*i),
        ParameterValue::Double(d) => serde_json::Number::from_f64(*d).map_or(J::Null, J::Number),
        ParameterValue::String(s) => J::from(s.clone()),
        ParameterValue::ByteArray(a) => J::from(a.clone()),
        ParameterValue::BooleanArray(a) => J::from(a.clone()),
        ParameterValue::IntegerArray(a) => J::from(a.clone()),
        ParameterValue::DoubleArray(a) => J::Array(a.iter().map(|d| json_of_value(&ParameterValue::Double(*d))).collect()),
        ParameterValue::StringArray(a) => J::from(a.clone()),
    }
}

impl ParameterTable {
    /// An empty table.
    pub fn new() -> ParameterTable {
        ParameterTable::default()
    }

    /// Adds `name` with `value`; `live` when a set takes effect while running.
    pub fn declare(&mut self, name: &str, value: ParameterValue, live: bool, description: &str) {
        self.entries.insert(name.to_string(), Parameter { value, live, description: description.to_string() });
    }

    /// The value of `name`.
    pub fn get(&self, name: &str) -> Option<&ParameterValue> {
        self.entries.get(name).map(|p| &p.value)
    }

    /// `list_parameters`: the names under `prefixes` (all when none), at most
    /// `depth` dot-separated levels below the prefix (0: any depth), and the
    /// prefixes of the names found, as rclcpp answers.
    pub fn list(&self, prefixes: &[String], depth: u64) -> ListParametersResult {
        let mut names = Vec::new();
        let mut found = Vec::<String>::new();
        for name in self.entries.keys() {
            let under = |p: &String| name == p || name.starts_with(&format!("{p}."));
            let rest_depth = |base: usize| name[base..].split('.').filter(|s| !s.is_empty()).count() as u64;
            let ok = if prefixes.is_empty() {
                depth == 0 || rest_depth(0) <= depth
            } else {
                prefixes.iter().any(|p| under(p) && (depth == 0 || rest_depth(p.len()) <= depth))
            };
            if ok {
                names.push(name.clone());
                if let Some((prefix, _)) = name.rsplit_once('.') {
                    if !found.iter().any(|f| f == prefix) {
                        found.push(prefix.to_string());
                    }
                }
            }
        }
        ListParametersResult { names, prefixes: found }
    }

    /// The table's rules for setting `name` to `value`: it exists, it may change while running, the type stays.
    pub fn check(&self, name: &str, value: &ParameterValue) -> Result<(), String> {
        let Some(p) = self.entries.get(name) else {
            return Err(format!("no parameter `{name}` on this node (`ros2 param list` shows them)"));
        };
        if !p.live {
            return Err(format!("`{name}` takes effect only when the node starts: restart it with -p {name}:=VALUE"));
        }
        let (was, now) = (type_of(&p.value), type_of(value));
        let widened = was == raw::ParameterType::DOUBLE && now == raw::ParameterType::INTEGER;
        if was != now && !widened {
            return Err(format!("`{name}` is a {}, not a {}", type_name(was), type_name(now)));
        }
        Ok(())
    }

    /// Stores an accepted value (an integer given for a double stays a double).
    fn store(&mut self, name: &str, value: ParameterValue) {
        if let Some(p) = self.entries.get_mut(name) {
            p.value = match (&p.value, value) {
                (ParameterValue::Double(_), ParameterValue::Integer(i)) => ParameterValue::Double(i as f64),
                (_, v) => v,
            };
        }
    }

    /// Sets `changes` all or none: each passes [`ParameterTable::check`], then
    /// `apply` takes them together (the node's own check, and the change
    /// itself); stored when it accepts them.
    pub fn set(&mut self, changes: &[Change], apply: &mut Apply) -> Result<(), String> {
        for (name, value) in changes {
            self.check(name, value)?;
        }
        let widened: Vec<(String, ParameterValue)> = changes
            .iter()
            .map(|(n, v)| match (self.get(n), v) {
                (Some(ParameterValue::Double(_)), ParameterValue::Integer(i)) => (n.clone(), ParameterValue::Double(*i as f64)),
                _ => (n.clone(), v.clone()),
            })
            .collect();
        apply(&widened)?;
        for (name, value) in widened {
            tracing::info!(parameter = %name, value = %json_of_value(&value), "parameter changed");
            self.store(&name, value);
        }
        Ok(())
    }

    fn describe(&self, name: &str) -> raw::ParameterDescriptor {
        let p = self.entries.get(name);
        raw::ParameterDescriptor {
            name: name.to_string(),
            r#type: p.map_or(raw::ParameterType::NOT_SET, |p| type_of(&p.value)),
            description: p.map_or_else(|| "no such parameter".to_string(), |p| p.description.clone()),
            additional_constraints: match p {
                Some(p) if p.live => "takes effect at once".to_string(),
                Some(_) => "takes effect when the node starts (-p NAME:=VALUE)".to_string(),
                None => String::new(),
            },
            read_only: p.is_none_or(|p| !p.live),
            dynamic_typing: false,
            floating_point_range: Vec::new(),
            integer_range: Vec::new(),
        }
    }
}

/// The six services; see the module doc.
pub struct ParameterServices {
    list: Server<ListParametersRequest, ListParametersResponse>,
    get: Server<GetParametersRequest, GetParametersResponse>,
    types: Server<GetParameterTypesRequest, GetParameterTypesResponse>,
    describe: Server<DescribeParametersRequest, DescribeParametersResponse>,
    set: Server<SetParametersRequest, SetParametersResponse>,
    set_atomically: Server<SetParametersRequest, SetParametersAtomicallyResponse>,
}

/// Answers every waiting request of `server` with `answer`.
fn answer_all<Req: Message + Clone + 'static, Resp: Message + 'static>(server: &Server<Req, Resp>, mut answer: impl FnMut(Req) -> Resp) {
    for (id, req) in server.take_requests() {
        if let Err(e) = server.respond(id, answer(req)) {
            tracing::warn!(error = %e, "parameter service reply not sent");
        }
    }
}

impl ParameterServices {
    /// Offers the services of `node`, woken by `exec`.
    pub fn new(node: &mut RosNode, exec: &mut Executor) -> Result<ParameterServices, RosError> {
        let mut s = ParameterServices {
            list: node.parameter_server("list_parameters", "ListParameters")?,
            get: node.parameter_server("get_parameters", "GetParameters")?,
            types: node.parameter_server("get_parameter_types", "GetParameterTypes")?,
            describe: node.parameter_server("describe_parameters", "DescribeParameters")?,
            set: node.parameter_server("set_parameters", "SetParameters")?,
            set_atomically: node.parameter_server("set_parameters_atomically", "SetParametersAtomically")?,
        };
        exec.watch(&mut s.list)?;
        exec.watch(&mut s.get)?;
        exec.watch(&mut s.types)?;
        exec.watch(&mut s.describe)?;
        exec.watch(&mut s.set)?;
        exec.watch(&mut s.set_atomically)?;
        Ok(s)
    }

    /// Answers every waiting request against `table`; sets go through
    /// [`ParameterTable::set`] with the node's `apply`. True when a value changed.
    pub fn serve(&mut self, table: &mut ParameterTable, apply: &mut Apply) -> bool {
        answer_all(&self.list, |r| ListParametersResponse { result: table.list(&r.prefixes, r.depth) });
        answer_all(&self.get, |r| GetParametersResponse {
            values: r.names.iter().map(|name| table.get(name).cloned().unwrap_or(ParameterValue::NotSet).into()).collect(),
        });
        answer_all(&self.types, |r| GetParameterTypesResponse {
            values: r.names.iter().map(|name| table.get(name).map_or(raw::ParameterType::NOT_SET, type_of)).collect(),
        });
        answer_all(&self.describe, |r| DescribeParametersResponse { values: r.names.iter().map(|name| table.describe(name)).collect() });
        let mut changed = false;
        let mut result = |r: Result<(), String>| {
            changed |= r.is_ok();
            if let Err(reason) = &r {
                tracing::warn!(%reason, "parameter change refused");
            }
            raw::SetParametersResult { successful: r.is_ok(), reason: r.err().unwrap_or_default() }
        };
        let change = |p: &raw::Parameter| (p.name.clone(), ParameterValue::from(p.value.clone()));
        answer_all(&self.set, |r| SetParametersResponse {
            results: r.parameter.iter().map(|p| result(table.set(&[change(p)], apply))).collect(),
        });
        answer_all(&self.set_atomically, |r| SetParametersAtomicallyResponse {
            result: result(table.set(&r.parameter.iter().map(change).collect::<Vec<_>>(), apply)),
        });
        changed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> ParameterTable {
        let mut t = ParameterTable::new();
        t.declare("steer_kp", ParameterValue::Double(2.4), true, "steering gain");
        t.declare("teacher_id", ParameterValue::Integer(1), false, "which teacher");
        t.declare("qos_overrides./odom.subscription.depth", ParameterValue::Integer(10), false, "");
        t.declare("name", ParameterValue::String("teacher1".into()), false, "");
        t
    }

    #[test]
    fn sets_are_refused_with_the_reason_and_a_live_one_goes_through_the_nodes_apply() {
        let mut t = table();
        let seen = std::cell::RefCell::new(Vec::new());
        let mut apply = |c: &[Change]| {
            seen.borrow_mut().extend_from_slice(c);
            match c[0].1 {
                ParameterValue::Double(d) if d < 0.0 => Err(format!("steer_kp:={d}: a gain is not negative")),
                _ => Ok(()),
            }
        };
        let err = t.set(&[("teacher_id".into(), ParameterValue::Integer(2))], &mut apply).unwrap_err();
        assert!(err.contains("restart it with -p teacher_id:=VALUE"), "{err}");
        let err = t.set(&[("steer_kp".into(), ParameterValue::String("fast".into()))], &mut apply).unwrap_err();
        assert_eq!(err, "`steer_kp` is a double, not a string");
        let err = t.set(&[("steer_kd".into(), ParameterValue::Double(1.0))], &mut apply).unwrap_err();
        assert!(err.contains("no parameter `steer_kd`"), "{err}");
        assert!(seen.borrow().is_empty(), "the node never saw a change the table refused");
        let err = t.set(&[("steer_kp".into(), ParameterValue::Double(-1.0))], &mut apply).unwrap_err();
        assert!(err.contains("not negative"), "{err}");
        assert_eq!(t.get("steer_kp"), Some(&ParameterValue::Double(2.4)), "refused: unchanged");
        // `ros2 param set /teacher_1 steer_kp 3` sends an integer: taken as the double it is.
        t.set(&[("steer_kp".into(), ParameterValue::Integer(3))], &mut apply).unwrap();
        assert_eq!(t.get("steer_kp"), Some(&ParameterValue::Double(3.0)));
        assert_eq!(seen.borrow().last().unwrap().1, ParameterValue::Double(3.0));
    }

    #[test]
    fn an_atomic_set_changes_all_or_nothing() {
        let mut t = table();
        t.declare("steer_ki", ParameterValue::Double(0.1), true, "");
        let both = [("steer_kp".to_string(), ParameterValue::Double(1.0)), ("teacher_id".to_string(), ParameterValue::Integer(3))];
        assert!(t.set(&both, &mut |_| Ok(())).is_err());
        assert_eq!(t.get("steer_kp"), Some(&ParameterValue::Double(2.4)));
        let both = [("steer_kp".to_string(), ParameterValue::Double(1.0)), ("steer_ki".to_string(), ParameterValue::Double(0.2))];
        t.set(&both, &mut |c| if c.len() == 2 { Ok(()) } else { Err("one at a time".into()) }).unwrap();
        assert_eq!((t.get("steer_kp"), t.get("steer_ki")), (Some(&ParameterValue::Double(1.0)), Some(&ParameterValue::Double(0.2))));
    }

    #[test]
    fn listing_follows_prefixes_and_depth_as_rclcpp_does() {
        let t = table();
        let all = t.list(&[], 0);
        assert_eq!(all.names.len(), 4);
        assert_eq!(all.prefixes, ["qos_overrides./odom.subscription"]);
        assert_eq!(t.list(&[], 1).names, ["name", "steer_kp", "teacher_id"], "one level: no dotted names");
        assert_eq!(t.list(&["qos_overrides".to_string()], 0).names, ["qos_overrides./odom.subscription.depth"]);
        let d = t.describe("teacher_id");
        assert!(d.read_only && d.r#type == raw::ParameterType::INTEGER && d.description == "which teacher");
        assert!(!t.describe("steer_kp").read_only);
        assert_eq!(t.describe("nothing").r#type, raw::ParameterType::NOT_SET);
    }

    #[test]
    fn json_values_become_parameter_values_and_back() {
        use serde_json::json;
        for (j, p) in [
            (json!(true), ParameterValue::Boolean(true)),
            (json!(3), ParameterValue::Integer(3)),
            (json!(2.5), ParameterValue::Double(2.5)),
            (json!("lockstep"), ParameterValue::String("lockstep".into())),
            (json!([1, 2]), ParameterValue::IntegerArray(vec![1, 2])),
            (json!([1.5, 2]), ParameterValue::DoubleArray(vec![1.5, 2.0])),
            (json!(["a", "b"]), ParameterValue::StringArray(vec!["a".into(), "b".into()])),
        ] {
            assert_eq!(value_of_json(&j).as_ref(), Some(&p), "{j}");
        }
        assert_eq!(json_of_value(&ParameterValue::Double(0.08)), json!(0.08));
        assert_eq!(value_of_json(&json!({"a": 1})), None, "nested maps are flattened before");
        assert_eq!(value_of_json(&json!([1, "a"])), None, "a mixed list has no ROS 2 type");
    }
}
