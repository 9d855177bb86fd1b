//! DDS Security for OIL's ROS 2 graph, the SROS2 way: keystores and
//! enclaves on disk ([`keystore`]), made from SROS2 access-control policies
//! ([`policy`]) into the signed governance and permissions documents that
//! DDS Security's builtin plugins read ([`documents`]). The nodes take an
//! enclave through ROS 2's own variables (`ROS_SECURITY_*`, read by
//! `oil-ros`); rustdds does the authentication, access control and
//! encryption.
//!
//! # Example
//!
//! ```
//! use oil_security::{Keystore, Policy};
//!
//! let dir = tempfile::tempdir().unwrap();
//! let keystore = Keystore::create(&dir.path().join("keys")).unwrap();
//! let policy = Policy::parse(oil_security::GRAPH_POLICY).unwrap();
//! let simulator = policy.enclave("/oil/simulator").unwrap();
//! let folder = keystore.create_enclave(simulator).unwrap();
//! assert!(folder.join("permissions.p7s").is_file());
//! ```

#![warn(missing_docs)]

pub mod documents;
pub mod keystore;
pub mod policy;

pub use keystore::Keystore;
pub use policy::{EnclavePolicy, Policy};
use std::path::PathBuf;

/// The access-control policy of `oil launch`'s graph (params/security/policy.xml):
/// one enclave per node, `/oil/<node>`, each allowed only the topics its node uses.
pub const GRAPH_POLICY: &str = include_str!("../../../params/security/policy.xml");

/// What can go wrong making or reading a keystore.
#[derive(Debug, thiserror::Error)]
pub enum SecurityError {
    /// Reading or writing a file.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// OpenSSL refused (keys, certificates, signatures).
    #[error("{what}: {source}")]
    Crypto {
        /// What was being done.
        what: String,
        /// OpenSSL's errors.
        source: openssl::error::ErrorStack,
    },
    /// A policy file that cannot be used.
    #[error("policy: {0}")]
    Policy(String),
    /// A folder that is not (or is already) a keystore.
    #[error("keystore {}: {reason}", path.display())]
    Keystore {
        /// The folder.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}

/// Makes the keystore `root` if it is not one yet, then every enclave of
/// `policy` in it (again, with new identities, where they exist):
/// `ros2 security generate_artifacts`. Returns the enclaves' folders.
pub fn generate_artifacts(root: &std::path::Path, policy: &Policy) -> Result<Vec<PathBuf>, SecurityError> {
    let keystore = if root.join("public/ca.cert.pem").exists() { Keystore::open(root)? } else { Keystore::create(root)? };
    policy.enclaves.iter().map(|e| keystore.create_enclave(e)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use policy::{Access, Verdict};

    #[test]
    fn in_the_graph_policy_only_the_control_node_and_the_supervisor_publish_cmd_and_only_the_simulator_odom() {
        let p = Policy::parse(GRAPH_POLICY).unwrap();
        let publishers = |topic: &str| -> Vec<&str> {
            p.enclaves.iter().filter(|e| e.topics(Verdict::Allow, Access::Publish).contains(&topic)).map(|e| e.path.as_str()).collect()
        };
        assert_eq!(publishers("rt/cmd"), ["/oil/control", "/oil/supervisor"]);
        assert_eq!(publishers("rt/odom"), ["/oil/simulator"]);
        assert_eq!(publishers("rt/camera/image_raw"), ["/oil/simulator"]);
        assert_eq!(publishers("rt/tf"), ["/oil/simulator"]);
        assert_eq!(publishers("rt/tf_static"), ["/oil/simulator"]);
        assert_eq!(publishers("rt/track/markers"), ["/oil/simulator"]);
        assert_eq!(publishers("rt/perception/waypoints/markers"), ["/oil/perception"]);
        for e in &p.enclaves {
            assert!(e.topics(Verdict::Allow, Access::Publish).contains(&"rt/rosout"), "{} logs", e.path);
            assert!(e.topics(Verdict::Allow, Access::Publish).contains(&"rt/diagnostics"), "{} reports its health", e.path);
        }
    }
}
