//! `oil security`: SROS2 keystores and enclaves for the secured graph, as
//! `ros2 security` makes them — `create-keystore DIR`, `create-enclave DIR
//! NAME` (permissions from a policy's enclave of that name, or allowed
//! everything without `--policy`, as SROS2's default), `generate-artifacts
//! DIR` (the keystore if missing, then every enclave of the policy; default
//! the graph's own, params/security/policy.xml) and `list DIR`.

use anyhow::{bail, Context, Result};
use clap::Subcommand;
use oil_security::{generate_artifacts, EnclavePolicy, Keystore, Policy, GRAPH_POLICY};
use std::path::{Path, PathBuf};

#[derive(Subcommand)]
pub enum SecurityCommand {
    /// Make a new keystore: the CA (identity and permissions) and the signed governance.
    CreateKeystore {
        /// The keystore's folder (created; must be empty or absent).
        dir: PathBuf,
    },
    /// Make (or renew) one enclave: an identity `CN=NAME` and its signed permissions.
    CreateEnclave {
        /// The keystore.
        dir: PathBuf,
        /// The enclave's name, e.g. /oil/simulator.
        name: String,
        /// SROS2 policy whose enclave NAME gives the permissions (default: the
        /// graph's policy when it has NAME, else every topic allowed).
        #[arg(long)]
        policy: Option<PathBuf>,
    },
    /// Make the keystore if needed and every enclave of a policy (`ros2 security generate_artifacts`).
    GenerateArtifacts {
        /// The keystore.
        dir: PathBuf,
        /// SROS2 policy file (default: the graph's, params/security/policy.xml).
        #[arg(long)]
        policy: Option<PathBuf>,
    },
    /// List a keystore's enclaves.
    List {
        /// The keystore.
        dir: PathBuf,
    },
}

fn policy(file: Option<&Path>) -> Result<Policy> {
    match file {
        Some(f) => Ok(Policy::read(f)?),
        None => Policy::parse(GRAPH_POLICY).map_err(|e| anyhow::anyhow!("the embedded graph policy: {e}")),
    }
}

/// Every enclave folder under `dir/enclaves` (one holding a cert.pem), as enclave names.
fn enclaves(dir: &Path) -> Result<Vec<String>> {
    fn walk(base: &Path, here: &Path, out: &mut Vec<String>) -> Result<()> {
        if here.join("cert.pem").is_file() {
            let rel = here.strip_prefix(base).unwrap_or(here);
            out.push(format!("/{}", rel.display()));
        }
        for e in std::fs::read_dir(here).with_context(|| format!("reading {}", here.display()))? {
            let e = e?;
            if e.file_type()?.is_dir() {
                walk(base, &e.path(), out)?;
            }
        }
        Ok(())
    }
    let base = dir.join("enclaves");
    let mut out = Vec::new();
    walk(&base, &base, &mut out)?;
    out.sort();
    Ok(out)
}

pub fn run(c: SecurityCommand) -> Result<()> {
    match c {
        SecurityCommand::CreateKeystore { dir } => {
            Keystore::create(&dir)?;
            println!("keystore {}: CA public/ca.cert.pem, governance enclaves/governance.p7s", dir.display());
        }
        SecurityCommand::CreateEnclave { dir, name, policy: file } => {
            let keystore = Keystore::open(&dir)?;
            let chosen = match &file {
                Some(f) => match Policy::read(f)?.enclave(&name) {
                    Some(e) => e.clone(),
                    None => bail!("{} has no enclave {name}", f.display()),
                },
                None => policy(None)?.enclave(&name).cloned().unwrap_or_else(|| EnclavePolicy::allow_all(&name)),
            };
            let folder = keystore.create_enclave(&chosen)?;
            println!("enclave {name}: {}", folder.display());
        }
        SecurityCommand::GenerateArtifacts { dir, policy: file } => {
            let p = policy(file.as_deref())?;
            for (e, folder) in p.enclaves.iter().zip(generate_artifacts(&dir, &p)?) {
                println!("enclave {}: {}", e.path, folder.display());
            }
        }
        SecurityCommand::List { dir } => {
            Keystore::open(&dir)?;
            for e in enclaves(&dir)? {
                println!("{e}");
            }
        }
    }
    Ok(())
}
