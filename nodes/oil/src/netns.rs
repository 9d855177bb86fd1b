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

/// Whether this process may make lossy namespaces, and the tools are there; the reason if not.
pub fn unavailable() -> Option<String> {
    unavailable_with(&[("ip", "-V", "iproute2"), ("nft", "--version", "nftables")])
}

/// Whether this process is root and has `tools` (name, version flag, Debian package); the reason if not.
fn unavailable_with(tools: &[(&str, &str, &str)]) -> Option<String> {
    // SAFETY: geteuid(2) has no preconditions and touches no memory.
    if unsafe { libc::geteuid() } != 0 {
        return Some("network namespaces need root (ip netns add)".into());
    }
    for &(tool, flag, package) in tools {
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

/// Namespaces on one private LAN; see the module doc. Removed on drop.
pub struct SimulatedHosts {
    bridge: String,
    hosts: Vec<String>,
}

impl SimulatedHosts {
    /// `n` hosts named `{prefix}{k}` (k from 0; at most 200) on a bridge in `{prefix}br`.
    pub fn create(prefix: &str, n: usize) -> Result<SimulatedHosts> {
        if let Some(why) = unavailable_with(&[("ip", "-V", "iproute2")]) {
            bail!("{why}");
        }
        if n > 200 {
            bail!("{n} hosts: at most 200");
        }
        let bridge = format!("{prefix}br");
        let hosts: Vec<String> = (0..n).map(|k| format!("{prefix}{k}")).collect();
        for ns in std::iter::once(&bridge).chain(&hosts) {
            let _ = Command::new("ip").args(["netns", "del", ns]).output();
        }
        run("ip", &["netns", "add", &bridge])?;
        // From here on, dropping `lan` removes whatever was made.
        let mut lan = SimulatedHosts { bridge, hosts: Vec::new() };
        let b = lan.bridge.clone();
        run("ip", &["-n", &b, "link", "add", "br0", "type", "bridge"])?;
        run("ip", &["-n", &b, "link", "set", "br0", "up"])?;
        for (k, host) in hosts.iter().enumerate() {
            run("ip", &["netns", "add", host])?;
            lan.hosts.push(host.clone());
            let port = format!("p{k}");
            run("ip", &["link", "add", "eth0", "netns", host, "type", "veth", "peer", "name", &port, "netns", &b])?;
            run("ip", &["-n", &b, "link", "set", &port, "master", "br0"])?;
            run("ip", &["-n", &b, "link", "set", &port, "up"])?;
            run("ip", &["-n", host, "link", "set", "lo", "up"])?;
            run("ip", &["-n", host, "addr", "add", &format!("10.77.0.{}/24", k + 1), "dev", "eth0"])?;
            run("ip", &["-n", host, "link", "set", "eth0", "up"])?;
            // DDS discovery multicasts (239.255.0.1): onto the LAN.
            run("ip", &["-n", host, "route", "add", "224.0.0.0/4", "dev", "eth0"])?;
        }
        Ok(lan)
    }

    /// `program` to be run on host `k`.
    pub fn command(&self, k: usize, program: &std::path::Path) -> Command {
        let mut c = Command::new("ip");
        c.args(["netns", "exec", &self.hosts[k]]).arg(program);
        c
    }

    /// The bytes host `k` sent onto the LAN and received from it so far (its bridge port's counters).
    pub fn traffic(&self, k: usize) -> Result<(u64, u64)> {
        let stat = |what: &str| -> Result<u64> {
            let path = format!("/sys/class/net/p{k}/statistics/{what}");
            let out =
                Command::new("ip").args(["netns", "exec", &self.bridge, "cat", &path]).output().context("reading the bridge's counters")?;
            String::from_utf8_lossy(&out.stdout).trim().parse().with_context(|| format!("{path} in {}", self.bridge))
        };
        // The bridge port receives what the host sends.
        Ok((stat("rx_bytes")?, stat("tx_bytes")?))
    }
}

impl Drop for SimulatedHosts {
    fn drop(&mut self) {
        for ns in self.hosts.iter().chain(std::iter::once(&self.bridge)) {
            let _ = Command::new("ip").args(["netns", "del", ns]).output();
        }
    }
}
