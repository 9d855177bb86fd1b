//! DDS Security end to end: a keystore made by `oil security`, the graph
//! secured by it, and participants that must be kept out — rustdds and
//! Cyclone DDS without security, a participant with an identity from another
//! keystore, and an authenticated node without permission for `/cmd`.

mod common;

// The tests take turns: a secured participant's handshakes take seconds when
// the two cores are shared with another graph, and rustdds 0.15 matches late.
use common::{cyclone_peer, finish, interrupt, oil_node, oil_ok, oil_on, turn};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::Duration;

fn temp(tag: &str) -> tempfile::TempDir {
    tempfile::Builder::new().prefix(&format!("oil-security-{tag}-")).tempdir().unwrap()
}

/// A keystore with every enclave of the graph's policy.
fn keystore(dir: &Path) -> PathBuf {
    let k = dir.join("keystore");
    let out = oil_ok(&["security", "generate-artifacts", k.to_str().unwrap()]);
    assert!(out.contains("enclave /oil/simulator:") && out.contains("enclave /oil/control:"), "{out}");
    k
}

/// `cmd` secured as ROS 2 secures a node: Enforce, the keystore, and its enclave.
fn secured(mut cmd: Command, keystore: &Path, enclave: &str) -> Command {
    cmd.env("ROS_SECURITY_ENABLE", "true")
        .env("ROS_SECURITY_STRATEGY", "Enforce")
        .env("ROS_SECURITY_KEYSTORE", keystore)
        .env("ROS_SECURITY_ENCLAVE_OVERRIDE", enclave);
    cmd
}

fn simulator_summary(stdout: &str) -> Value {
    let line = stdout.lines().find(|l| l.contains("\"node\":\"simulator\"")).unwrap_or_else(|| panic!("no simulator summary: {stdout}"));
    serde_json::from_str(&line[line.find('{').unwrap()..]).unwrap()
}

#[test]
fn the_secured_graph_drives_as_the_open_one_does_and_its_recorder_records_it() {
    let _turn = turn();
    let d = temp("graph");
    let keys = keystore(d.path());
    let model = d.path().join("model");
    oil_ok(&["train", "--vehicle", "car", "--algo", "bc", "--steps", "1000", "--out", model.to_str().unwrap()]);
    let driver = format!("model:{}", model.display());
    let bag = d.path().join("secured.mcap");
    let run = |domain: &str, extra: &[&str]| -> Value {
        simulator_summary(&common::launch(domain, &[&["--steps", "300", "--driver", &driver], extra].concat()))
    };
    let open = run("85", &[]);
    let secure = run("86", &["--secure", keys.to_str().unwrap(), "--record", bag.to_str().unwrap()]);
    assert_eq!(secure["steps"], 300);
    assert_eq!(secure["safe_commands"], 0, "{secure}");
    assert_eq!(open["progress_m"], secure["progress_m"], "lockstep: the same drive, secured or not");
    assert_eq!(open["mean_error_m"], secure["mean_error_m"]);
    let info = oil_ok(&["bag", "info", bag.to_str().unwrap()]);
    // The recorder starts first and the simulator after it: every frame is recorded. The nodes
    // started later are recorded once their handshake with the recorder is done, which on a busy
    // machine can be after this 3 s run has ended (CI recorded 96 of 300 /cmd, and once none):
    // docs/security.md, "Known limits".
    assert!(count(&info, 0, "/odom") >= 250, "the secured recorder records the secured graph: {info}");
    assert!(count(&info, 0, "/waypoints") >= 250, "{info}");
}

/// The intruders against a realtime simulator with its camera on `domain`
/// (secured by `keys` when given): an unauthenticated rustdds recorder, an
/// unauthenticated rustdds teacher on `/cmd`, a teacher with an identity
/// from `foreign` (another keystore) on `/cmd`, and the Cyclone peer.
/// Returns the simulator's summary, the recorder's bag info, and the
/// Cyclone peer's counts.
fn intrude(domain: u16, keys: Option<&Path>, foreign: &Path, dir: &Path) -> (Value, String, Value) {
    let sim_args = ["simulator", "--ros-args", "-p", "mode:=realtime", "-p", "camera:=true", "-p", "max_steps:=600"];
    let mut sim = match keys {
        Some(k) => secured(oil_node(domain, &sim_args), k, "/oil/simulator"),
        None => oil_node(domain, &sim_args),
    };
    let bag = dir.join(format!("intruder-{domain}.mcap"));
    let recorder = oil_on(domain).args(["bag", "record", "-o", bag.to_str().unwrap()]).spawn().unwrap();
    // The graph's own recorder, secured with its enclave: it must get what the intruders do not.
    let own_bag = dir.join(format!("own-{domain}.mcap"));
    let own =
        keys.map(|k| secured(oil_on(domain), k, "/oil/recorder").args(["bag", "record", "-o", own_bag.to_str().unwrap()]).spawn().unwrap());
    let teacher_on_cmd = ["teacher_pid", "--ros-args", "-p", "teacher_id:=1", "-p", "max_idle_s:=0", "-r", "/teacher_1/cmd:=/cmd"];
    let plain = oil_node(domain, &teacher_on_cmd).spawn().unwrap();
    let forged = secured(oil_node(domain, &teacher_on_cmd), foreign, "/oil/control").spawn().unwrap();
    let cyclone = cyclone_peer("cyclone_intruder.py", &[domain.to_string(), "12".to_string()]);
    std::thread::sleep(Duration::from_millis(1500));
    let sim = sim.spawn().unwrap();
    let summary = finish(sim, Duration::from_secs(60), "simulator");
    let peer = finish(cyclone, Duration::from_secs(60), "cyclone intruder");
    for c in [&recorder, &plain, &forged].into_iter().chain(own.as_ref()) {
        interrupt(c);
    }
    let stop = |mut c: Child| {
        c.wait().unwrap();
    };
    stop(recorder);
    stop(plain);
    stop(forged);
    let mut info = oil_ok(&["bag", "info", bag.to_str().unwrap()]);
    if let Some(own) = own {
        stop(own);
        info.push_str("\n[the graph's own recorder]\n");
        info.push_str(&oil_ok(&["bag", "info", own_bag.to_str().unwrap()]));
    }
    (summary, info, peer)
}

/// The count `oil bag info` printed for `topic` in its `section`-th listing (0: the first).
fn count(info: &str, section: usize, topic: &str) -> u64 {
    info.split("[the graph's own recorder]")
        .nth(section)
        .and_then(|s| s.lines().find(|l| l.contains(&format!("Topic: {topic} |"))))
        .and_then(|l| l.rsplit("Count: ").next()?.split(' ').next()?.parse().ok())
        .unwrap_or(0)
}

#[test]
fn participants_without_an_identity_of_the_keystore_neither_see_the_camera_nor_move_the_secured_car() {
    let _turn = turn();
    let d = temp("intruders");
    let keys = keystore(d.path());
    // A forger: a keystore of its own, whose /oil/control enclave may publish /cmd.
    let foreign = d.path().join("foreign");
    oil_ok(&["security", "generate-artifacts", foreign.to_str().unwrap()]);

    // The control: against an open simulator the same intruders see it and drive it.
    let (open, open_bag, open_peer) = intrude(87, None, &foreign, d.path());
    assert!(open["answered"].as_u64().unwrap() > 100, "an open car obeys whoever publishes /cmd: {open}");
    assert!(open_peer["images"].as_u64().unwrap() > 10, "{open_peer}");
    assert!(open_bag.contains("Topic: /camera/image_raw"), "{open_bag}");

    let (secure, bag, peer) = intrude(88, Some(&keys), &foreign, d.path());
    assert_eq!(secure["steps"], 600);
    assert_eq!(secure["answered"], 0, "no intruder's command reached the secured car: {secure}");
    assert_eq!(secure["stale_commands"], 0, "{secure}");
    assert_eq!(secure["rejected_commands"], 0, "{secure}");
    assert!(secure["progress_m"].as_f64().unwrap().abs() < 0.5, "the car stayed where it was: {secure}");
    assert_eq!(peer["images"], 0, "Cyclone without security saw the secured camera: {peer}");
    assert_eq!(peer["odometry"], 0, "{peer}");
    assert!(peer["commands_sent"].as_u64().unwrap() > 100, "{peer}");
    for topic in ["/camera/image_raw", "/odom", "/waypoints"] {
        assert_eq!(count(&bag, 0, topic), 0, "an unauthenticated recorder recorded {topic}: {bag}");
    }
    // Meanwhile the secured camera ran: the graph's own recorder, authenticated, has its frames.
    assert!(count(&bag, 1, "/camera/image_raw") > 100, "{bag}");
    assert!(count(&bag, 1, "/odom") > 300, "{bag}");
}

#[test]
fn an_authenticated_node_without_permission_for_cmd_is_refused() {
    let _turn = turn();
    let d = temp("refused");
    let keys = keystore(d.path());
    // Teacher 1's enclave is genuine, but its permissions do not include /cmd.
    let out = secured(
        oil_node(89, &["teacher_pid", "--ros-args", "-p", "teacher_id:=1", "-p", "max_idle_s:=1", "-r", "/teacher_1/cmd:=/cmd"]),
        &keys,
        "/oil/teacher_1",
    )
    .output()
    .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "a teacher publishing /cmd must be refused: {err}");
    assert!(err.contains("/cmd") && err.contains("not allowed by security"), "{err}");
    // The same node on its own topic is let in (and leaves when idle).
    let ok = secured(oil_node(89, &["teacher_pid", "--ros-args", "-p", "teacher_id:=1", "-p", "max_idle_s:=1"]), &keys, "/oil/teacher_1")
        .output()
        .unwrap();
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
}

#[test]
fn enforce_refuses_a_node_without_its_enclave_and_permissive_runs_it_open() {
    let _turn = turn();
    let d = temp("strategy");
    let missing = d.path().join("no-keystore");
    let sim = ["simulator", "--ros-args", "-p", "mode:=realtime", "-p", "max_steps:=5"];
    let out = secured(oil_node(90, &sim), &missing, "/oil/simulator").output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(err.contains("ROS_SECURITY_STRATEGY=Enforce") && err.contains("lacks"), "{err}");
    let out = secured(oil_node(90, &sim), &missing, "/oil/simulator").env("ROS_SECURITY_STRATEGY", "Permissive").output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("running WITHOUT security"), "{err}");

    // oil launch checks every enclave before it starts anything.
    let out = common::oil(&["launch", "--steps", "10", "--secure", missing.to_str().unwrap(), "--domain", "90"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(err.contains("oil security generate-artifacts"), "{err}");

    // Keystores and policies that cannot be used are clear errors.
    let keys = keystore(d.path());
    let out = common::oil(&["security", "create-keystore", keys.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("is a keystore already"));
    let policy = d.path().join("bad.xml");
    std::fs::write(&policy, "<policy><enclaves><enclave path=\"/a\"><profiles><profile ns=\"/\" node=\"a\"><topics publish=\"YES\"><topic>x</topic></topics></profile></profiles></enclave></enclaves></policy>").unwrap();
    let out = common::oil(&["security", "generate-artifacts", keys.to_str().unwrap(), "--policy", policy.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("bad.xml") && err.contains("neither ALLOW nor DENY"), "{err}");
    let out = common::oil(&["security", "create-enclave", keys.to_str().unwrap(), "/nobody", "--policy", "params/security/policy.xml"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("has no enclave /nobody"));

    // An enclave of one's own: allowed everything, as SROS2's create_enclave makes it.
    oil_ok(&["security", "create-enclave", keys.to_str().unwrap(), "/lab/tool"]);
    let list = oil_ok(&["security", "list", keys.to_str().unwrap()]);
    assert!(list.lines().any(|l| l == "/lab/tool") && list.lines().any(|l| l == "/oil/simulator"), "{list}");
    let permissions = std::fs::read_to_string(keys.join("enclaves/lab/tool/permissions.xml")).unwrap();
    assert!(permissions.contains("<topic>rt/*</topic>") && permissions.contains("CN=/lab/tool"), "{permissions}");
}

#[test]
fn the_graph_policy_covers_every_topic_of_the_catalogue() {
    // Regression: the simulator's new /tf was refused ("Not allowed to create the topic rt/tf")
    // because the policy did not list it. Every catalogue topic has a publisher and the recorder.
    use oil_security::policy::{Access, Verdict};
    let policy = oil_security::Policy::parse(oil_security::GRAPH_POLICY).unwrap();
    let recorder = policy.enclave("/oil/recorder").unwrap();
    for t in oil_msgs::topics::GRAPH {
        let dds = format!("rt{}", t.name);
        assert!(
            policy.enclaves.iter().any(|e| e.topics(Verdict::Allow, Access::Publish).contains(&dds.as_str())),
            "no enclave may publish {}",
            t.name
        );
        assert!(recorder.topics(Verdict::Allow, Access::Subscribe).contains(&dds.as_str()), "the recorder may not record {}", t.name);
    }
}
