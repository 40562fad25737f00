//! Helpers of the end-to-end tests: where the real binaries are, and how to run them.

use std::path::PathBuf;
use std::process::{Command, Output};

/// Path of a workspace binary (`lscd`, `lsc`) built by `cargo test --workspace` next to the test
/// executable (target/<profile>/).
pub fn binary(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    // target/<profile>/deps/<test> → target/<profile>/<name>
    let dir = exe
        .parent()
        .and_then(|d| d.parent())
        .expect("target directory");
    let path = dir.join(name);
    assert!(
        path.exists(),
        "{} not found: run the tests with `cargo test --workspace` so the binaries are built",
        path.display()
    );
    path
}

/// Run `lscd` with `args` and return its output.
pub fn lscd(args: &[&str]) -> Output {
    Command::new(binary("lscd"))
        .args(args)
        .output()
        .expect("start lscd")
}

/// Run `lscd` with `args` in the directory `dir` with its address space limited to `max_bytes`
/// (`ulimit -v`), so an allocation beyond the bound fails (abort, exit 134) instead of passing
/// unnoticed. The directory keeps what an edited relative path writes out of the source tree.
pub fn lscd_within_memory(dir: &std::path::Path, max_bytes: u64, args: &[&str]) -> Output {
    Command::new("sh")
        .current_dir(dir)
        .arg("-c")
        .arg(format!(
            "ulimit -v {} && exec \"$0\" \"$@\"",
            max_bytes / 1024
        ))
        .arg(binary("lscd"))
        .args(args)
        .output()
        .expect("start lscd under sh")
}

/// A fresh scratch directory for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lsc-tests-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// Standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Write `text` to `dir/name` and return the path as a string (for command lines).
pub fn write_file(dir: &std::path::Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write test file");
    p.to_string_lossy().into_owned()
}

/// A daemon name no other test (or test run) uses: tests share /dev/shm.
pub fn unique_name(tag: &str) -> String {
    static COUNTER: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);
    let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    format!("t{}-{n}-{tag}", std::process::id())
}

/// A running `lscd` started by a test; killed when dropped.
pub struct Daemon {
    /// Daemon name.
    pub name: String,
    /// The process.
    pub child: std::process::Child,
    /// Where its standard error goes.
    pub log: PathBuf,
}

impl Daemon {
    /// The demo, 1 thread, averaging from the start and field averages recorded every 0.5 s,
    /// recording to `recording`: a short live run with every channel in its file.
    pub fn recording_demo(
        dir: &std::path::Path,
        name: &str,
        recording: &std::path::Path,
    ) -> Daemon {
        let rec = recording.to_string_lossy().into_owned();
        Self::start(
            dir,
            name,
            &[
                "--preset",
                "demo",
                "--until",
                "100",
                "--threads",
                "1",
                "--average-from",
                "0",
                "--record-fields-every",
                "0.5",
                "--record",
                &rec,
            ],
        )
    }

    /// Start `lscd run --name NAME ARGS` with its log in `dir/NAME.log`, and wait until its status
    /// service answers (panics after 60 s).
    pub fn start(dir: &std::path::Path, name: &str, args: &[&str]) -> Daemon {
        let log = dir.join(format!("{name}.log"));
        let file = std::fs::File::create(&log).expect("daemon log");
        let child = Command::new(binary("lscd"))
            .args(["run", "--name", name])
            .args(args)
            .current_dir(dir)
            .stdout(std::process::Stdio::null())
            .stderr(file)
            .spawn()
            .expect("start lscd");
        let mut d = Daemon {
            name: name.to_string(),
            child,
            log,
        };
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
        while client::status(name).is_none() {
            if let Ok(Some(status)) = d.child.try_wait() {
                panic!("lscd exited with {status} before serving: {}", d.log_text());
            }
            assert!(
                std::time::Instant::now() < deadline,
                "lscd {name} did not serve within 60 s: {}",
                d.log_text()
            );
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        d
    }

    /// The log so far.
    pub fn log_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// Wait for the process to exit (panics after `seconds`); returns its exit code.
    pub fn wait(&mut self, seconds: u64) -> Option<i32> {
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(seconds);
        loop {
            if let Ok(Some(status)) = self.child.try_wait() {
                return status.code();
            }
            assert!(
                std::time::Instant::now() < deadline,
                "lscd {} did not exit within {seconds} s: {}",
                self.name,
                self.log_text()
            );
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
    }

    /// Send a signal (`TERM`, `INT`, `KILL`) to the process.
    pub fn signal(&self, signal: &str) {
        let ok = Command::new("kill")
            .args([&format!("-{signal}"), &self.child.id().to_string()])
            .status()
            .map(|s| s.success())
            .unwrap_or(false);
        assert!(ok, "kill -{signal} {}", self.child.id());
    }
}

impl Drop for Daemon {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// An independent client of the live services, written against the shared protocol only (not
/// the lsc binary), for the daemon's tests.
pub mod client {
    use iceoryx2::prelude::*;
    use lsc_shared::protocol::{
        ControlReply, ControlRequest, EventFrame, ServiceNames, StatusFrame, client_requirements,
        control_service, events_service, status_service,
    };
    use std::time::{Duration, Instant};

    fn node() -> Node<ipc::Service> {
        iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Error);
        lsc_shared::bus::node(None, lsc_shared::bus::DEFAULT_NODE_TIMEOUT).expect("iceoryx2 node")
    }

    /// The latest status of daemon `name`, if it serves one.
    pub fn status(name: &str) -> Option<StatusFrame> {
        let names = ServiceNames::new(name).ok()?;
        let node = node();
        let service_name: ServiceName = names.status.as_str().try_into().ok()?;
        let service = status_service(node.service_builder(&service_name))
            .open_with_attributes(&client_requirements().ok()?)
            .ok()?;
        let sub = service.subscriber_builder().create().ok()?;
        // The history arrives with the daemon's next publication (10 Hz).
        let deadline = Instant::now() + Duration::from_secs(2);
        let mut last = None;
        while Instant::now() < deadline {
            while let Ok(Some(s)) = sub.receive() {
                last = Some(*s);
            }
            if last.is_some() {
                return last;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        None
    }

    /// Wait until `pred` holds for the status of `name` (panics after `seconds`).
    pub fn wait_for(name: &str, seconds: u64, pred: impl Fn(&StatusFrame) -> bool) -> StatusFrame {
        let deadline = Instant::now() + Duration::from_secs(seconds);
        loop {
            if let Some(s) = status(name)
                && pred(&s)
            {
                return s;
            }
            assert!(
                Instant::now() < deadline,
                "status of {name} not reached in {seconds} s"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// The latest fields frame of daemon `name` (waits up to 5 s for one).
    pub fn fields(name: &str) -> Option<lsc_shared::fields::FieldsFrame> {
        let names = ServiceNames::new(name).ok()?;
        let node = node();
        let service_name: ServiceName = names.fields.as_str().try_into().ok()?;
        let sub = lsc_shared::protocol::fields_service(node.service_builder(&service_name))
            .open_with_attributes(&client_requirements().ok()?)
            .ok()?
            .subscriber_builder()
            .create()
            .ok()?;
        let deadline = Instant::now() + Duration::from_secs(5);
        while Instant::now() < deadline {
            if let Ok(Some(sample)) = sub.receive() {
                return lsc_shared::fields::FieldsFrame::new(
                    *sample.user_header(),
                    sample.payload().to_vec(),
                )
                .ok();
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        None
    }

    /// Send `request` to daemon `name` and wait for the reply (None after 10 s).
    pub fn request(name: &str, request: ControlRequest) -> Option<ControlReply> {
        let names = ServiceNames::new(name).ok()?;
        let node = node();
        let service_name: ServiceName = names.control.as_str().try_into().ok()?;
        let deadline = Instant::now() + Duration::from_secs(10);
        // The service may still be coming up on a loaded machine: try again until the deadline.
        let client = loop {
            let opened = control_service(node.service_builder(&service_name))
                .open_with_attributes(&client_requirements().ok()?)
                .ok()
                .and_then(|service| service.client_builder().create().ok());
            match opened {
                Some(client) => break client,
                None if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(20)),
                None => return None,
            }
        };
        let pending = client.send_copy(request).ok()?;
        while Instant::now() < deadline {
            if let Ok(Some(reply)) = pending.receive() {
                return Some(*reply);
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        None
    }

    /// Attach to daemon `name` as a client would (status, events and control ports on a node
    /// named `node_name`), print "attached" and hold on until killed.
    pub fn attach_and_hold(name: &str, node_name: &str) -> ! {
        iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Error);
        let names = ServiceNames::new(name).expect("name");
        let node = lsc_shared::bus::node(Some(node_name), lsc_shared::bus::DEFAULT_NODE_TIMEOUT)
            .expect("node");
        let req = client_requirements().expect("requirements");
        let status_name: ServiceName = names.status.as_str().try_into().expect("service name");
        let events_name: ServiceName = names.events.as_str().try_into().expect("service name");
        let control_name: ServiceName = names.control.as_str().try_into().expect("service name");
        let status = status_service(node.service_builder(&status_name))
            .open_with_attributes(&req)
            .expect("status service")
            .subscriber_builder()
            .create()
            .expect("subscriber");
        let events = events_service(node.service_builder(&events_name))
            .open_with_attributes(&req)
            .expect("events service")
            .subscriber_builder()
            .create()
            .expect("subscriber");
        let _control = control_service(node.service_builder(&control_name))
            .open_with_attributes(&req)
            .expect("control service")
            .client_builder()
            .create()
            .expect("client");
        println!("attached");
        loop {
            while let Ok(Some(_)) = status.receive() {}
            while let Ok(Some(_)) = events.receive() {}
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Nodes called `node_name` known to iceoryx2 (alive or dead, not yet cleaned up).
    pub fn nodes_named(node_name: &str) -> usize {
        let mut n = 0;
        let bus = lsc_shared::bus::bus().expect("bus");
        let _ = Node::<ipc::Service>::list(bus.config(), |state| {
            use iceoryx2::node::NodeView;
            let details = match &state {
                NodeState::Alive(v) => v.details().clone(),
                NodeState::Dead(v) => v.details().clone(),
                _ => None,
            };
            if details.is_some_and(|d| d.name().as_str() == node_name) {
                n += 1;
            }
            CallbackProgression::Continue
        });
        n
    }

    /// The events daemon `name` keeps for late subscribers.
    pub fn events(name: &str) -> Vec<EventFrame> {
        let Ok(names) = ServiceNames::new(name) else {
            return Vec::new();
        };
        let node = node();
        let Ok(service_name) = ServiceName::new(names.events.as_str()) else {
            return Vec::new();
        };
        let Ok(requirements) = client_requirements() else {
            return Vec::new();
        };
        let Ok(service) =
            events_service(node.service_builder(&service_name)).open_with_attributes(&requirements)
        else {
            return Vec::new();
        };
        let Ok(sub) = service.subscriber_builder().create() else {
            return Vec::new();
        };
        // The history arrives within the daemon's connection interval (0.25 s); then a little
        // longer for the rest.
        let mut out = Vec::new();
        let deadline = Instant::now() + Duration::from_secs(3);
        let mut quiet_from = None;
        while Instant::now() < deadline {
            let before = out.len();
            while let Ok(Some(e)) = sub.receive() {
                out.push(*e);
            }
            if !out.is_empty() && out.len() == before {
                let since = *quiet_from.get_or_insert_with(Instant::now);
                if since.elapsed() > Duration::from_millis(500) {
                    break;
                }
            } else {
                quiet_from = None;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        out
    }
}

/// `python3` with the independent MCAP reader importable: the machine's own `mcap` package
/// when it has one (`.ci/run` installs it), else one that the first test to need it installs
/// with pip into `target/python-mcap` (see [`python_with`]).
pub fn python_with_mcap() -> Command {
    static PYTHONPATH: std::sync::OnceLock<Option<PathBuf>> = std::sync::OnceLock::new();
    python_with(
        &PYTHONPATH,
        "mcap, zstandard",
        "python-mcap",
        &["mcap", "zstandard"],
    )
}

/// `python3` able to `import {modules}`: as the machine has it, else with `packages` installed
/// by the first test to need them with pip into `target/{directory}` (so the README's `cargo
/// test --workspace` passes on a fresh machine that has only Python with pip; nothing outside
/// the build directory changes). `cache` keeps the answer for the test process.
pub fn python_with(
    cache: &'static std::sync::OnceLock<Option<PathBuf>>,
    modules: &str,
    directory: &str,
    packages: &[&str],
) -> Command {
    let importable = |path: Option<&PathBuf>| {
        let mut c = Command::new("python3");
        c.args(["-c", &format!("import {modules}")]);
        if let Some(p) = path {
            c.env("PYTHONPATH", p);
        }
        c.output().is_ok_and(|o| o.status.success())
    };
    let path = cache.get_or_init(|| {
        if importable(None) {
            return None;
        }
        let target = binary("lscd")
            .parent()
            .and_then(|d| d.parent())
            .expect("target directory")
            .join(directory);
        if !importable(Some(&target)) {
            // Installed beside, then renamed into place: test processes running at once never
            // see half an installation.
            let staging = target.with_extension(format!("{}", std::process::id()));
            let o = Command::new("python3")
                .args([
                    "-m",
                    "pip",
                    "install",
                    "--quiet",
                    "--disable-pip-version-check",
                ])
                .arg("--target")
                .arg(&staging)
                .args(packages)
                .output()
                .expect("python3 -m pip");
            assert!(
                o.status.success(),
                "the end-to-end tests need the Python modules {modules}; \
                 `python3 -m pip install --target {} {}` failed: {}",
                staging.display(),
                packages.join(" "),
                String::from_utf8_lossy(&o.stderr)
            );
            if std::fs::rename(&staging, &target).is_err() {
                // Another test process was first.
                let _ = std::fs::remove_dir_all(&staging);
            }
        }
        Some(target)
    });
    let mut c = Command::new("python3");
    if let Some(p) = path {
        c.env("PYTHONPATH", p);
    }
    c
}

/// Read an MCAP file with the independent Python `mcap` reader: the JSON it prints (topics with
/// message counts, metadata names, event kinds in order, whether the summary was readable).
pub fn python_mcap_report(path: &std::path::Path) -> serde_json::Value {
    let script = r#"
import json, sys
from mcap.reader import make_reader
out = {"counts": {}, "events": [], "metadata": [], "summary": False, "error": None, "last_status_step": None}
with open(sys.argv[1], "rb") as f:
    try:
        reader = make_reader(f)
        try:
            s = reader.get_summary()
            out["summary"] = s is not None and s.statistics is not None
        except Exception:
            out["summary"] = False
        f.seek(0)
        reader = make_reader(f)
        try:
            for m in reader.iter_metadata():
                out["metadata"].append([m.name, dict(m.metadata)])
        except Exception:
            pass
        f.seek(0)
        from mcap.stream_reader import StreamReader
        from mcap.records import Message, Channel
        channels = {}
        try:
            for rec in StreamReader(f, skip_magic=False).records:
                if isinstance(rec, Channel):
                    channels[rec.id] = rec.topic
                elif isinstance(rec, Message):
                    t = channels.get(rec.channel_id, "?")
                    out["counts"][t] = out["counts"].get(t, 0) + 1
                    d = json.loads(rec.data)
                    if t == "/events":
                        out["events"].append([d["lsc"]["kind"], d["message"]])
                    if t == "/status":
                        out["last_status_step"] = d["header"]["step"]
        except Exception as e:
            out["error"] = repr(e)
    except Exception as e:
        out["error"] = repr(e)
print(json.dumps(out))
"#;
    let o = python_with_mcap()
        .args(["-c", script, &path.to_string_lossy()])
        .output()
        .expect("python3");
    assert!(
        o.status.success(),
        "python mcap reader failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).expect("reader JSON")
}

/// The state letter of process `pid` from /proc (`R`, `S`, `Z` for a zombie…), None when it is
/// gone.
pub fn process_state(pid: u32) -> Option<char> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // "pid (comm) S ppid …": the comm may hold spaces and parentheses; the state follows the
    // last ')'.
    stat.rsplit_once(')')?.1.trim_start().chars().next()
}

/// Whether process `pid` is still running (a zombie nobody reaped has ended).
pub fn process_alive(pid: u32) -> bool {
    process_state(pid).is_some_and(|s| s != 'Z' && s != 'X')
}

/// The running children of process `parent` (from /proc).
pub fn children_of(parent: u32) -> Vec<u32> {
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    entries
        .filter_map(|e| e.ok()?.file_name().to_str()?.parse::<u32>().ok())
        .filter(|&pid| {
            std::fs::read_to_string(format!("/proc/{pid}/stat"))
                .ok()
                .and_then(|stat| {
                    let rest = stat.rsplit_once(')')?.1.to_string();
                    rest.split_whitespace().nth(1)?.parse::<u32>().ok()
                })
                == Some(parent)
        })
        .filter(|&pid| process_alive(pid))
        .collect()
}

/// A tmpfs of `bytes` mounted at `dir` (created), unmounted when dropped; an error says why it
/// cannot be had (not root, no mount permission in this container).
pub struct SmallDisk {
    /// The mount point.
    pub dir: PathBuf,
}

impl SmallDisk {
    /// Mount one.
    pub fn mount(dir: &std::path::Path, bytes: u64) -> Result<Self, String> {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let o = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={bytes}"), "tmpfs"])
            .arg(dir)
            .output()
            .map_err(|e| format!("cannot run mount: {e}"))?;
        if !o.status.success() {
            return Err(format!(
                "mount -t tmpfs failed: {}",
                String::from_utf8_lossy(&o.stderr).trim()
            ));
        }
        Ok(Self {
            dir: dir.to_path_buf(),
        })
    }

    /// Fill what is left of it with a file `name` (until the write fails with ENOSPC).
    pub fn fill(&self, name: &str) -> PathBuf {
        use std::io::Write;
        let path = self.dir.join(name);
        let mut file = std::fs::File::create(&path).expect("filler file");
        let block = vec![0u8; 64 * 1024];
        while file.write_all(&block).is_ok() {}
        // The last partial block, a byte at a time.
        while file.write_all(&[0u8]).is_ok() {}
        path
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg("-l").arg(&self.dir).output();
    }
}

/// The demo with the filling counted as settled at once (the walls start at the first check,
/// 64 steps) and `from` replaced by `to`, written to `dir/early-walls.toml`: its path.
pub fn early_walls_demo(dir: &std::path::Path, from: &str, to: &str) -> String {
    let o = lscd(&["run", "--preset", "demo", "--dump-scene"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let toml = String::from_utf8_lossy(&o.stdout)
        .replace(
            "settle_max_time = 5.0",
            "settle_max_time = 5.0\nsettle_kinetic_energy = 1.0",
        )
        .replace(from, to);
    assert!(
        toml.contains("settle_kinetic_energy = 1.0") && toml.contains(to),
        "{toml}"
    );
    write_file(dir, "early-walls.toml", &toml)
}
