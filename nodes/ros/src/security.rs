//! DDS Security from ROS 2's own switches, read as rcl reads them (rustdds
//! reads none): `ROS_SECURITY_ENABLE=true` turns it on;
//! `ROS_SECURITY_KEYSTORE` is the SROS2 keystore; the node's enclave is
//! `ROS_SECURITY_ENCLAVE_OVERRIDE`, else `--ros-args --enclave NAME`, else
//! `/`, and its files are in `KEYSTORE/enclaves/NAME`;
//! `ROS_SECURITY_STRATEGY=Enforce` makes a missing or incomplete enclave an
//! error, anything else (`Permissive`, the default) runs the node open with
//! a warning, as rcl does.

use crate::RosError;
use std::path::PathBuf;

/// The files an enclave folder must hold (SROS2's names, which rustdds reads).
pub const ENCLAVE_FILES: [&str; 6] =
    ["identity_ca.cert.pem", "cert.pem", "key.pem", "permissions_ca.cert.pem", "governance.p7s", "permissions.p7s"];

/// What to do when security is on but the enclave cannot be used.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Strategy {
    /// Refuse to start.
    Enforce,
    /// Start without security, with a warning.
    Permissive,
}

/// ROS 2's security variables.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SecurityEnv {
    /// `ROS_SECURITY_ENABLE=true`.
    pub enabled: bool,
    /// `ROS_SECURITY_STRATEGY`.
    pub strategy: Strategy,
    /// `ROS_SECURITY_KEYSTORE`.
    pub keystore: Option<PathBuf>,
    /// `ROS_SECURITY_ENCLAVE_OVERRIDE`.
    pub enclave_override: Option<String>,
}

/// The enclave a secured node joins with.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Enclave {
    /// Its name, `/oil/simulator`.
    pub name: String,
    /// Its folder in the keystore.
    pub dir: PathBuf,
}

fn valid_enclave_name(name: &str) -> bool {
    name == "/"
        || (name.starts_with('/')
            && name[1..]
                .split('/')
                .all(|c| !c.is_empty() && c != "." && c != ".." && c.chars().all(|ch| ch.is_ascii_alphanumeric() || ch == '_')))
}

impl SecurityEnv {
    /// From the process environment.
    pub fn from_env() -> SecurityEnv {
        SecurityEnv::from_vars(|k| std::env::var(k).ok())
    }

    /// From any variable lookup (for tests).
    pub fn from_vars(get: impl Fn(&str) -> Option<String>) -> SecurityEnv {
        let set = |k: &str| get(k).map(|v| v.trim().to_string()).filter(|v| !v.is_empty());
        SecurityEnv {
            // rcl compares exactly: "true" turns it on, "True" or "1" do not.
            enabled: set("ROS_SECURITY_ENABLE").as_deref() == Some("true"),
            strategy: if set("ROS_SECURITY_STRATEGY").as_deref() == Some("Enforce") { Strategy::Enforce } else { Strategy::Permissive },
            keystore: set("ROS_SECURITY_KEYSTORE").map(PathBuf::from),
            enclave_override: set("ROS_SECURITY_ENCLAVE_OVERRIDE"),
        }
    }

    /// Security on under Enforce with `keystore`; each node's enclave from its `--enclave`.
    pub fn enforce(keystore: PathBuf) -> SecurityEnv {
        SecurityEnv { enabled: true, strategy: Strategy::Enforce, keystore: Some(keystore), enclave_override: None }
    }

    /// The ROS 2 variables that say the same to a child process (what
    /// [`SecurityEnv::from_vars`] reads back); none when security is off.
    pub fn vars(&self) -> Vec<(&'static str, String)> {
        if !self.enabled {
            return Vec::new();
        }
        let strategy = match self.strategy {
            Strategy::Enforce => "Enforce",
            Strategy::Permissive => "Permissive",
        };
        let mut v = vec![("ROS_SECURITY_ENABLE", "true".to_string()), ("ROS_SECURITY_STRATEGY", strategy.to_string())];
        if let Some(k) = &self.keystore {
            v.push(("ROS_SECURITY_KEYSTORE", k.display().to_string()));
        }
        if let Some(e) = &self.enclave_override {
            v.push(("ROS_SECURITY_ENCLAVE_OVERRIDE", e.clone()));
        }
        v
    }

    /// The enclave this node must join with (`from_args`: its `--enclave`),
    /// `None` to run open: security off, or (Permissive) an enclave that cannot
    /// be used, which is logged as a warning. Enforce makes that an error.
    pub fn enclave(&self, from_args: Option<&str>) -> Result<Option<Enclave>, RosError> {
        if !self.enabled {
            return Ok(None);
        }
        let name = self.enclave_override.as_deref().or(from_args).unwrap_or("/").to_string();
        let problem = match &self.keystore {
            None => Err("ROS_SECURITY_KEYSTORE is not set".to_string()),
            Some(_) if !valid_enclave_name(&name) => Err(format!("enclave `{name}` is not an absolute ROS name such as /oil/simulator")),
            Some(k) => {
                let dir = k.join("enclaves").join(name.trim_start_matches('/'));
                let missing: Vec<&str> = ENCLAVE_FILES.iter().copied().filter(|f| !dir.join(f).is_file()).collect();
                if missing.is_empty() {
                    Ok(Enclave { name: name.clone(), dir })
                } else {
                    Err(format!(
                        "enclave {name} ({}) lacks {} (make it with `oil security create-enclave {} {name}`)",
                        dir.display(),
                        missing.join(", "),
                        k.display()
                    ))
                }
            }
        };
        match (problem, self.strategy) {
            (Ok(e), _) => Ok(Some(e)),
            (Err(why), Strategy::Enforce) => Err(RosError::Security(format!("ROS_SECURITY_STRATEGY=Enforce: {why}"))),
            (Err(why), Strategy::Permissive) => {
                tracing::warn!("DDS Security is on but {why}: running WITHOUT security (set ROS_SECURITY_STRATEGY=Enforce to refuse)");
                Ok(None)
            }
        }
    }
}

/// `builder` with the builtin DDS Security plugins on `enclave`'s files.
#[cfg(feature = "security")]
pub fn secure(builder: rustdds::DomainParticipantBuilder, enclave: &Enclave) -> Result<rustdds::DomainParticipantBuilder, RosError> {
    use rustdds::DomainParticipantSecurityConfigFiles;
    // The key is unencrypted PKCS#8 (rustdds cannot decrypt one): no password.
    Ok(builder.builtin_security(DomainParticipantSecurityConfigFiles::with_ros_default_names(&enclave.dir, String::new())))
}

/// Without the `security` feature a secured node cannot start.
#[cfg(not(feature = "security"))]
pub fn secure(_: rustdds::DomainParticipantBuilder, enclave: &Enclave) -> Result<rustdds::DomainParticipantBuilder, RosError> {
    Err(RosError::Security(format!("enclave {}: this build has no DDS Security (cargo feature `security`)", enclave.name)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn env(pairs: &[(&str, &str)]) -> SecurityEnv {
        let m: HashMap<String, String> = pairs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
        SecurityEnv::from_vars(|k| m.get(k).cloned())
    }

    #[test]
    fn the_variables_written_for_a_child_read_back_the_same() {
        let mut on = SecurityEnv::enforce(PathBuf::from("/keys"));
        on.enclave_override = Some("/oil/x".into());
        let vars: HashMap<String, String> = on.vars().into_iter().map(|(k, v)| (k.to_string(), v)).collect();
        assert_eq!(SecurityEnv::from_vars(|k| vars.get(k).cloned()), on);
        let off = SecurityEnv { enabled: false, ..on };
        assert!(off.vars().is_empty());
    }

    #[test]
    fn security_is_read_from_the_ros_variables_as_rcl_reads_them() {
        assert!(!env(&[]).enabled);
        assert!(!env(&[("ROS_SECURITY_ENABLE", "True")]).enabled, "rcl wants exactly `true`");
        assert_eq!(env(&[]).enclave(Some("/oil/x")).unwrap(), None, "off: open");
        let on = env(&[("ROS_SECURITY_ENABLE", "true"), ("ROS_SECURITY_STRATEGY", "Enforce")]);
        assert_eq!(on.strategy, Strategy::Enforce);
        let err = on.enclave(None).unwrap_err().to_string();
        assert!(err.contains("ROS_SECURITY_KEYSTORE is not set"), "{err}");

        let tmp = std::env::temp_dir().join(format!("oil-ros-security-{}", std::process::id()));
        let dir = tmp.join("enclaves/oil/sim");
        std::fs::create_dir_all(&dir).unwrap();
        let ks = tmp.display().to_string();
        let enforce = env(&[("ROS_SECURITY_ENABLE", "true"), ("ROS_SECURITY_STRATEGY", "Enforce"), ("ROS_SECURITY_KEYSTORE", &ks)]);
        let err = enforce.enclave(Some("/oil/sim")).unwrap_err().to_string();
        assert!(err.contains("lacks identity_ca.cert.pem, cert.pem"), "{err}");
        assert!(err.contains("oil security create-enclave"), "{err}");
        let permissive = env(&[("ROS_SECURITY_ENABLE", "true"), ("ROS_SECURITY_KEYSTORE", &ks)]);
        assert_eq!(permissive.enclave(Some("/oil/sim")).unwrap(), None, "Permissive runs open");
        for f in ENCLAVE_FILES {
            std::fs::write(dir.join(f), "x").unwrap();
        }
        assert_eq!(enforce.enclave(Some("/oil/sim")).unwrap(), Some(Enclave { name: "/oil/sim".into(), dir: dir.clone() }));
        // The override wins over --enclave.
        let over = env(&[("ROS_SECURITY_ENABLE", "true"), ("ROS_SECURITY_KEYSTORE", &ks), ("ROS_SECURITY_ENCLAVE_OVERRIDE", "/oil/sim")]);
        assert_eq!(over.enclave(Some("/other")).unwrap().unwrap().dir, dir);
        for bad in ["oil/sim", "/oil/../sim", "/oil//sim", "/oil/s im"] {
            let err = enforce.enclave(Some(bad)).unwrap_err().to_string();
            assert!(err.contains("not an absolute ROS name"), "{bad}: {err}");
        }
        std::fs::remove_dir_all(&tmp).unwrap();
    }
}
