//! Message schemas: ROS type name (`sensor_msgs/msg/Image`), DDS type name
//! (`sensor_msgs::msg::dds_::Image_`) and the `.msg` definition text, with
//! every dependency appended the way rosbag2 writes `ros2msg` MCAP schemas:
//! a line of 80 `=`, then `MSG: pkg/Name`, then that type's text.

use serde::de::DeserializeOwned;
use serde::Serialize;

/// One message type's schema.
#[derive(Debug)]
pub struct Schema {
    /// ROS 2 name, `package/msg/Name`.
    pub name: &'static str,
    /// The `.msg` text of this type alone.
    pub text: &'static str,
    /// The message types its fields use (not the builtin ones).
    pub dependencies: &'static [&'static Schema],
}

impl Schema {
    /// `package`, `Name` of `package/msg/Name`.
    pub fn package_and_name(&self) -> (&'static str, &'static str) {
        let package = self.name.split('/').next().unwrap_or_default();
        let name = self.name.rsplit('/').next().unwrap_or_default();
        (package, name)
    }

    /// The DDS type name ROS 2 uses on the wire: `package::msg::dds_::Name_`.
    pub fn dds_name(&self) -> String {
        let (package, name) = self.package_and_name();
        format!("{package}::msg::dds_::{name}_")
    }

    /// The name in rosbag2's dependency headers: `package/Name`.
    pub fn short_name(&self) -> String {
        let (package, name) = self.package_and_name();
        format!("{package}/{name}")
    }

    /// Every dependency, transitively, each once, depth first in field order.
    pub fn all_dependencies(&self) -> Vec<&'static Schema> {
        fn walk(s: &Schema, out: &mut Vec<&'static Schema>) {
            for d in s.dependencies {
                if !out.iter().any(|o| o.name == d.name) {
                    out.push(d);
                    walk(d, out);
                }
            }
        }
        let mut out = Vec::new();
        walk(self, &mut out);
        out
    }

    /// The full definition: this type's text, then each dependency.
    pub fn full_text(&self) -> String {
        let mut s = self.text.trim_end().to_string();
        s.push('\n');
        for d in self.all_dependencies() {
            s.push_str(&"=".repeat(80));
            s.push_str(&format!("\nMSG: {}\n", d.short_name()));
            s.push_str(d.text.trim_end());
            s.push('\n');
        }
        s
    }
}

/// A ROS 2 message type.
pub trait Message: Serialize + DeserializeOwned {
    /// Its schema.
    const SCHEMA: &'static Schema;
}

/// Implements [`Message`] for a type with a static schema.
macro_rules! message {
    ($ty:ty, $schema:ident, $name:literal, $text:expr, [$($dep:expr),* $(,)?]) => {
        #[doc = concat!("Schema of `", $name, "`.")]
        pub static $schema: $crate::schema::Schema =
            $crate::schema::Schema { name: $name, text: $text, dependencies: &[$(&$dep),*] };
        impl $crate::schema::Message for $ty {
            const SCHEMA: &'static $crate::schema::Schema = &$schema;
        }
    };
}
pub(crate) use message;
