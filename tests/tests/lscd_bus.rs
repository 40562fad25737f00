//! The bus from the daemon's side and from another local user's:
//! a damaged bus ends `lscd` at once with exit 3; another user neither sees nor touches a user's
//! bus and is told why, with exit 3.

use lsc_shared::bus::{Bus, DOMAIN_VARIABLE, SHM_DIRECTORY, effective_uid};
use lsc_tests::{Daemon, binary, scratch, stderr, unique_name};
use std::os::unix::fs::PermissionsExt;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

const LONG_DEMO: &[&str] = &["--preset", "demo", "--until", "100", "--threads", "1"];

#[test]
fn lscd_refuses_a_damaged_bus_at_once_with_exit_3() {
    // A private domain, so that no other test meets the damaged segment.
    let domain = format!("t{}-lscd-damaged", std::process::id());
    let bus = Bus::damaged_for_tests(&domain);
    let dir = scratch("lscd-damaged");
    let name = unique_name("damaged");
    let start = Instant::now();
    // Before: lscd hung in node creation for ever.
    let out = Command::new(binary("lscd"))
        .args(["run", "--name", &name])
        .args(LONG_DEMO)
        .env(DOMAIN_VARIABLE, &domain)
        .current_dir(&dir)
        .output()
        .expect("run lscd");
    let took = start.elapsed();
    bus.remove_for_tests();
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("is damaged: 0 bytes, at least 16 expected"),
        "{}",
        stderr(&out)
    );
    assert!(took < Duration::from_secs(60), "took {took:?}");
}

/// `COMMAND ARGS` run as `user` (from `/`, without the caller's runtime directory).
fn as_user(user: &str, command: &str, args: &[&str]) -> Output {
    Command::new("runuser")
        .args(["-u", user, "--", "env", "-u", "XDG_RUNTIME_DIR", command])
        .args(args)
        .current_dir("/")
        .output()
        .expect("runuser")
}

/// The uid of a second local user made for this test, or None (not root, no useradd).
fn second_user(user: &str) -> Option<u32> {
    if effective_uid() != 0 {
        return None;
    }
    let id = || {
        Command::new("id")
            .args(["-u", user])
            .output()
            .ok()
            .filter(|o| o.status.success())
            .and_then(|o| String::from_utf8_lossy(&o.stdout).trim().parse().ok())
    };
    if let Some(uid) = id() {
        return Some(uid);
    }
    let made = Command::new("useradd")
        .args([
            "--system",
            "--no-create-home",
            "--shell",
            "/usr/sbin/nologin",
            user,
        ])
        .status()
        .is_ok_and(|s| s.success());
    if made { id() } else { None }
}

#[test]
#[cfg_attr(
    not(has_second_user),
    ignore = "needs root and useradd to add a second local user"
)]
fn another_local_user_neither_sees_nor_touches_the_bus_and_is_told_why() {
    let user = "lsc-test-other";
    let Some(uid) = second_user(user) else {
        panic!("cannot add the second local user {user} although root with useradd");
    };
    let dir = scratch("other-user");
    let name = unique_name("other-user");
    let _daemon = Daemon::start(&dir, &name, LONG_DEMO);
    let lsc = binary("lsc").to_string_lossy().into_owned();
    let their_root = format!("/tmp/lsc-{uid}");
    let clean_theirs = || {
        let _ = std::fs::remove_dir_all(&their_root);
        if let Ok(entries) = std::fs::read_dir(SHM_DIRECTORY) {
            for e in entries.flatten() {
                if e.file_name()
                    .to_string_lossy()
                    .starts_with(&format!("lsc-{uid}_"))
                {
                    let _ = std::fs::remove_file(e.path());
                }
            }
        }
    };
    clean_theirs();

    // Before: "InternalError", exit 1, no hint.
    let out = as_user(user, &lsc, &["ctl", &name, "status"]);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    let text = stderr(&out);
    assert!(
        text.contains(&format!("no daemon of yours (uid {uid}) is running"))
            && text.contains("a daemon of another user is not visible to you"),
        "{text}"
    );
    let out = as_user(user, &lsc, &["list"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("not visible to you"),
        "{}",
        stderr(&out)
    );

    // Our bus is closed to them: the root cannot be listed, the management segment (0666 by
    // iceoryx2's design, truncating it hung every new node) cannot be opened.
    let bus = lsc_shared::bus::bus().expect("bus");
    let out = as_user(user, "ls", &[&bus.root().to_string_lossy()]);
    assert!(
        !out.status.success(),
        "{user} listed {}",
        bus.root().display()
    );
    for segment in bus.management_segments() {
        let out = as_user(user, "truncate", &["-s", "0", &segment.to_string_lossy()]);
        assert!(
            !out.status.success(),
            "{user} truncated {}",
            segment.display()
        );
    }

    // A root planted for them by another user (here root, mode 0777) is refused, naming the
    // owner.
    clean_theirs();
    std::fs::create_dir(&their_root).expect("planted root");
    std::fs::set_permissions(&their_root, std::fs::Permissions::from_mode(0o777))
        .expect("chmod 777");
    let out = as_user(user, &lsc, &["list"]);
    clean_theirs();
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    assert!(
        stderr(&out).contains(&format!(
            "permission denied: owned by uid 0, not by you (uid {uid})"
        )),
        "{}",
        stderr(&out)
    );

    // So is a management segment planted under their prefix (its name is predictable).
    let ours = bus.management_segments();
    let ours = ours[0].file_name().expect("segment name").to_string_lossy();
    let planted = std::path::Path::new(SHM_DIRECTORY).join(ours.replacen(
        bus.prefix(),
        &format!("lsc-{uid}_"),
        1,
    ));
    std::fs::write(&planted, [0u8; 16]).expect("planted segment");
    std::fs::set_permissions(&planted, std::fs::Permissions::from_mode(0o666)).expect("chmod");
    let out = as_user(user, &lsc, &["list"]);
    clean_theirs();
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    assert!(
        stderr(&out).contains(&format!(
            "{}: permission denied: owned by uid 0",
            planted.display()
        )),
        "{}",
        stderr(&out)
    );
}
