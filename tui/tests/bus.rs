//! The bus from the client's side: many clients at once, the
//! "too many clients" reply when the slots of a port are all taken, a `config/iceoryx2.toml` in
//! the working directory ignored, and a damaged bus reported at once with exit 3.

mod common;

use common::{FakeDaemon, unique_name};
use iceoryx2::prelude::*;
use lsc_shared::bus::{Bus, DEFAULT_NODE_TIMEOUT, DOMAIN_VARIABLE};
use lsc_shared::protocol::{
    MAX_CONTROLLERS, MAX_STATUS_READERS, ServiceNames, client_requirements, control_service,
    status_service,
};
use std::process::{Command as Process, Output, Stdio};
use std::time::{Duration, Instant};

/// `lsc ARGS` in `dir` (the test's working directory if None) with `env` added.
fn lsc_in(dir: Option<&std::path::Path>, env: &[(&str, &str)], args: &[&str]) -> Output {
    let mut c = Process::new(env!("CARGO_BIN_EXE_lsc"));
    c.args(args).envs(env.iter().copied());
    if let Some(d) = dir {
        c.current_dir(d);
    }
    c.output().expect("run lsc")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn scratch(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("lsc-tui-bus-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

#[test]
fn forty_status_readers_at_once_all_succeed() {
    // Before: 30 parallel readers failed 63 times in 7665 with "ExceedsMaxNumberOfNodes"
    // (iceoryx2's default of 20 nodes per service), and more than 32 could not subscribe.
    let name = unique_name("forty");
    let _daemon = FakeDaemon::start(&name);
    let mut failures = Vec::new();
    let rounds = 3;
    for _ in 0..rounds {
        let children: Vec<_> = (0..40)
            .map(|_| {
                Process::new(env!("CARGO_BIN_EXE_lsc"))
                    .args(["ctl", &name, "status", "--timeout", "20"])
                    .stdout(Stdio::null())
                    .stderr(Stdio::piped())
                    .spawn()
                    .expect("start lsc")
            })
            .collect();
        for child in children {
            let out = child.wait_with_output().expect("lsc output");
            if !out.status.success() {
                failures.push(format!("{:?}: {}", out.status.code(), stderr(&out)));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} failed, first: {}",
        failures.len(),
        40 * rounds,
        failures[0]
    );
}

#[test]
fn when_every_control_slot_is_taken_lsc_says_too_many_clients() {
    let name = unique_name("controllers");
    let _daemon = FakeDaemon::start(&name);
    let node = lsc_shared::bus::node(None, DEFAULT_NODE_TIMEOUT).expect("node");
    let names = ServiceNames::new(&name).expect("names");
    let service_name: ServiceName = names.control.as_str().try_into().expect("service name");
    let control = control_service(node.service_builder(&service_name))
        .open_with_attributes(&client_requirements().expect("requirements"))
        .expect("control service");
    let held: Vec<_> = (0..MAX_CONTROLLERS)
        .map(|_| control.client_builder().create().expect("control client"))
        .collect();
    // Before: "daemon N has no control service (yet)".
    let out = lsc_in(None, &[], &["ctl", &name, "pause"]);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("too many clients: 16 controllers allowed at once"),
        "{}",
        stderr(&out)
    );
    // Status readers are counted apart: reading still works.
    let out = lsc_in(None, &[], &["ctl", &name, "status"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    drop(held);
    let out = lsc_in(None, &[], &["ctl", &name, "pause"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
}

#[test]
fn when_every_status_slot_is_taken_lsc_says_too_many_clients() {
    let name = unique_name("readers");
    let daemon = FakeDaemon::start(&name);
    let node = lsc_shared::bus::node(None, DEFAULT_NODE_TIMEOUT).expect("node");
    let names = ServiceNames::new(&name).expect("names");
    let service_name: ServiceName = names.status.as_str().try_into().expect("service name");
    let status = status_service(node.service_builder(&service_name))
        .open_with_attributes(&client_requirements().expect("requirements"))
        .expect("status service");
    let held: Vec<_> = (0..MAX_STATUS_READERS)
        .map(|_| status.subscriber_builder().create().expect("subscriber"))
        .collect();
    let out = lsc_in(None, &[], &["ctl", &name, "status"]);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("too many clients: 64 status readers allowed at once"),
        "{}",
        stderr(&out)
    );
    drop(held);
    let out = lsc_in(None, &[], &["ctl", &name, "status"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    drop(daemon);
}

#[test]
fn a_config_file_in_the_working_directory_is_ignored() {
    let name = unique_name("cwd-config");
    let _daemon = FakeDaemon::start(&name);
    let dir = scratch("cwd-config");
    let elsewhere = dir.join("elsewhere");
    std::fs::create_dir_all(dir.join("config")).expect("config dir");
    std::fs::write(
        dir.join("config/iceoryx2.toml"),
        format!(
            "[global]\nroot-path = \"{}/\"\nprefix = \"elsewhere_\"\n",
            elsewhere.display()
        ),
    )
    .expect("config file");
    // Before: lsc read it, looked for daemons under `elsewhere` and found none (exit 3).
    let out = lsc_in(Some(&dir), &[], &["ctl", &name, "status"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(
        !elsewhere.exists(),
        "lsc used the config of the working directory"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_damaged_bus_is_reported_at_once_with_exit_3() {
    // A private domain, so that no other test meets the damaged segment.
    let domain = format!("t{}-damaged", std::process::id());
    let bus = Bus::damaged_for_tests(&domain);
    // Before: every new lsc and lscd hung in node creation, --timeout did not bound it.
    let start = Instant::now();
    let out = lsc_in(
        None,
        &[(DOMAIN_VARIABLE, &domain)],
        &["ctl", "anyone", "status", "--timeout", "1"],
    );
    let took = start.elapsed();
    bus.remove_for_tests();
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("is damaged: 0 bytes, at least 16 expected"),
        "{}",
        stderr(&out)
    );
    assert!(took < Duration::from_secs(5), "took {took:?}");
}

#[test]
fn a_bad_bus_domain_is_refused_with_exit_2() {
    let out = lsc_in(None, &[(DOMAIN_VARIABLE, "../x")], &["list"]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("LSC_BUS_DOMAIN = \"../x\": allowed 1 to 32 letters, digits or '-'"),
        "{}",
        stderr(&out)
    );
}
