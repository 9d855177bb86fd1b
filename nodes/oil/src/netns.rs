//! A network namespace with packet loss on its loopback, for running a graph
//! on a lossy link (`oil bench loss`): `ip netns add`, loopback up with
//! multicast, and with Debian's `nftables` a rule on the input hook that
//! drops the given share of UDP datagrams at random (`numgen random mod 100
//! < P drop`; on the output hook `sendto` would fail with EPERM, which DDS
//! sees as an error, not as loss). Every process started through
//! [`LossyNamespace::command`] sees only this namespace's loopback, so
//! nothing leaves the machine. Needs root. Removed on drop.

use anyhow::{bail, Context, Result};
use std::process::Command;

/// A namespace that exists until dropped.
pub struct LossyNamespace {
    name: String,
}

/// Runs `program args` and fails with its stderr.
fn run(program: &str, args: &[&str]) -> Result<()> {
    let out = Command::new(program).args(args).output().with_context(|| format!("running {program}"))?;
    if !out.status.success() {
        bail!("`{program} {}` failed: {}", args.join(" "), String::from_utf8_lossy(&out.stderr).trim());
    }
    Ok(())
}

/// Whether this process may make namespaces, and the tools are there; the reason if not.
pub fn unavailable() -> Option<String> {
    // SAFETY: geteuid(2) has no preconditions and touches no memory.
    if unsafe { libc::geteuid() } != 0 {
        return Some("network namespaces need root (ip netns add)".into());
    }
    for (tool, flag, package) in [("ip", "-V", "iproute2"), ("nft", "--version", "nftables")] {
        let found = Command::new(tool).arg(flag).output().is_ok_and(|o| o.status.success());
        if !found {
            return Some(format!("`{tool}` not found: install Debian's {package} (tests/setup.sh does, as root)"));
        }
    }
    None
}

impl LossyNamespace {
    /// Creates namespace `name` (replacing a stale one of that name) dropping
    /// `loss_percent` % of the UDP datagrams its loopback receives.
    pub fn create(name: &str, loss_percent: u32) -> Result<LossyNamespace> {
        if let Some(why) = unavailable() {
            bail!("{why}");
        }
        if loss_percent > 100 {
            bail!("loss {loss_percent} %: at most 100");
        }
        let _ = Command::new("ip").args(["netns", "del", name]).output();
        run("ip", &["netns", "add", name])?;
        let ns = LossyNamespace { name: name.to_string() };
        let exec = |args: &[&str]| run("ip", &[&["netns", "exec", name], args].concat());
        exec(&["ip", "link", "set", "lo", "up"])?;
        // rustdds discovers at most ~12 participants on loopback without multicast (DESIGN.md).
        exec(&["ip", "link", "set", "lo", "multicast", "on"])?;
        exec(&["nft", "add", "table", "inet", "oil_loss"])?;
        exec(&["nft", "add", "chain", "inet", "oil_loss", "input", "{ type filter hook input priority 0; }"])?;
        // Counters on both rules: what arrived and what was dropped, to report the loss measured.
        exec(&["nft", "add", "rule", "inet", "oil_loss", "input", "meta", "l4proto", "udp", "counter"])?;
        if loss_percent > 0 {
            let pct = loss_percent.to_string();
            exec(&[
                "nft", "add", "rule", "inet", "oil_loss", "input", "meta", "l4proto", "udp", "numgen", "random", "mod", "100", "<", &pct,
                "counter", "drop",
            ])?;
        }
        Ok(ns)
    }

    /// `program` to be run inside the namespace.
    pub fn command(&self, program: &std::path::Path) -> Command {
        let mut c = Command::new("ip");
        c.args(["netns", "exec", &self.name]).arg(program);
        c
    }

    /// UDP datagrams received on the loopback and dropped by the rule so far.
    pub fn counters(&self) -> Result<(u64, u64)> {
        let out = Command::new("ip")
            .args(["netns", "exec", &self.name, "nft", "list", "chain", "inet", "oil_loss", "input"])
            .output()
            .context("running nft list chain")?;
        let text = String::from_utf8_lossy(&out.stdout);
        let packets: Vec<u64> = text
            .lines()
            .filter_map(|l| {
                let mut w = l.split_whitespace();
                w.position(|t| t == "packets")?;
                w.next()?.parse().ok()
            })
            .collect();
        match packets.as_slice() {
            [all] => Ok((*all, 0)),
            [all, dropped] => Ok((*all, *dropped)),
            _ => bail!("unexpected `nft list chain` output: {text}"),
        }
    }
}

impl Drop for LossyNamespace {
    fn drop(&mut self) {
        let _ = Command::new("ip").args(["netns", "del", &self.name]).output();
    }
}
