//! The bus: where the iceoryx2 shared memory of one user's daemons and clients lives, and the one
//! way every LSC process (daemon, client, sweep, tests) makes its iceoryx2 node.
//!
//! iceoryx2's defaults are shared by every user of the machine: one root directory
//! (`/tmp/iceoryx2`, which any user can create first, world-writable, to hide or redirect
//! services), one management segment in `/dev/shm` writable by everybody (truncating it made every
//! new node of every user hang), and a config file looked up in the working directory
//! (`./config/iceoryx2.toml`). Here instead, and configured in code only:
//!
//! - the root is `/tmp/lsc-<uid>` (`<uid>` the effective user id), created mode 0700 by whichever
//!   process of the user comes first, and refused unless it is a directory owned by the user with
//!   no access for group and others. It is the same for every session of the user (login shell,
//!   cron, ssh, `sudo -u`, a tmux that outlived the login), so `lsc` always finds the user's
//!   daemons; `$XDG_RUNTIME_DIR` is not used because it vanishes at logout while a daemon keeps
//!   running and is unset under cron;
//! - every file in `/dev/shm` starts with the prefix `lsc-<uid>_`, so users never meet there
//!   either, and the management segment is made 0600 once it exists (a segment of ours owned by
//!   another user, or shorter than iceoryx2 writes it, is refused before a node is made);
//! - node creation runs on a helper thread and is given up after a timeout instead of hanging;
//! - `LSC_BUS_DOMAIN=TAG` (letters, digits and `-`, at most 32) moves a process to a separate bus
//!   of the same user (`/tmp/lsc-<uid>/TAG`, prefix `lsc-<uid>-TAG_`): tests use it to break a bus
//!   without disturbing the others.
//!
//! This module imports no other module of the crate.

use iceoryx2::config::Config;
use iceoryx2::node::NodeCreationFailure;
use iceoryx2::prelude::*;
use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
use std::path::{Path as StdPath, PathBuf};
use std::sync::OnceLock;
use std::time::Duration;

/// Environment variable naming a separate bus of the same user (see the module docs).
pub const DOMAIN_VARIABLE: &str = "LSC_BUS_DOMAIN";
/// Longest domain tag allowed in [`DOMAIN_VARIABLE`].
pub(crate) const MAX_DOMAIN_LEN: usize = 32;
/// The directory under which each user's bus root `lsc-<uid>` is made (fixed, not `$TMPDIR`, so
/// that every session of a user finds the same bus).
pub(crate) const BASE_DIRECTORY: &str = "/tmp";
/// Where POSIX shared memory appears as files (Linux).
pub const SHM_DIRECTORY: &str = "/dev/shm";
/// How long node creation may take when the command line sets no timeout.
pub const DEFAULT_NODE_TIMEOUT: Duration = Duration::from_secs(5);
/// Size in bytes iceoryx2 0.10 gives its management segment (a version word and a node
/// counter); a shorter one was truncated and would make node creation spin or crash.
pub(crate) const MANAGEMENT_SEGMENT_BYTES: u64 = 16;
/// File permissions of the bus directories and of the management segment: the user only.
pub(crate) const PRIVATE_MODE: u32 = 0o700;

/// Why the bus cannot be used. [`BusError::is_unreachable`] tells the "cannot reach" kinds
/// (exit 3 in `lsc`) from a bad domain tag (exit 2) and anything else (exit 1).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BusError {
    /// A directory or segment of the bus belongs to another user or is open to others.
    PermissionDenied(String),
    /// A segment of the bus is damaged (truncated).
    Damaged(String),
    /// Node creation did not finish within the timeout.
    Timeout(String),
    /// The value of [`DOMAIN_VARIABLE`] is not allowed.
    BadDomain(String),
    /// Anything else (I/O, iceoryx2).
    Failed(String),
}

impl BusError {
    /// True for the kinds that mean "the daemon cannot be reached" (permission, damage, timeout).
    pub fn is_unreachable(&self) -> bool {
        matches!(
            self,
            Self::PermissionDenied(_) | Self::Damaged(_) | Self::Timeout(_)
        )
    }

    /// The message, without the kind.
    pub fn message(&self) -> &str {
        match self {
            Self::PermissionDenied(m)
            | Self::Damaged(m)
            | Self::Timeout(m)
            | Self::BadDomain(m)
            | Self::Failed(m) => m,
        }
    }
}

impl std::fmt::Display for BusError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.message())
    }
}

impl std::error::Error for BusError {}

/// One user's bus: its root directory, its shared-memory prefix and the iceoryx2 config made of
/// them, which every node, service listing and lookup of LSC uses.
#[derive(Debug, Clone)]
pub struct Bus {
    config: Config,
    root: PathBuf,
    prefix: String,
    uid: u32,
}

/// The bus of this process (the user's, or the domain of [`DOMAIN_VARIABLE`]), prepared on first
/// use; iceoryx2's process-wide config is set to it too, so that nothing in iceoryx2 falls back
/// to a config file of the working directory.
pub fn bus() -> Result<&'static Bus, BusError> {
    static BUS: OnceLock<Result<Bus, BusError>> = OnceLock::new();
    BUS.get_or_init(|| {
        let domain = std::env::var(DOMAIN_VARIABLE).ok();
        let bus = Bus::open(domain.as_deref().filter(|d| !d.is_empty()))?;
        bus.pin_global_config()?;
        Ok(bus)
    })
    .as_ref()
    .map_err(Clone::clone)
}

/// A node of this process on its [`bus`], with iceoryx2's signal handling left to the caller,
/// made within `timeout`.
pub fn node(name: Option<&str>, timeout: Duration) -> Result<Node<ipc::Service>, BusError> {
    bus()?.node(name, timeout)
}

/// The effective user id of this process (who owns what it creates).
pub fn effective_uid() -> u32 {
    // SAFETY: geteuid has no preconditions and cannot fail.
    unsafe { libc::geteuid() }
}

impl Bus {
    /// The bus of this user, or of its domain `domain`: directories made and checked, config
    /// built. Does not touch iceoryx2's process-wide config (see [`bus`]).
    pub fn open(domain: Option<&str>) -> Result<Self, BusError> {
        let uid = effective_uid();
        if let Some(d) = domain {
            check_domain(d)?;
        }
        let mut root = PathBuf::from(BASE_DIRECTORY).join(format!("lsc-{uid}"));
        prepare_directory(&root, uid)?;
        let prefix = match domain {
            None => format!("lsc-{uid}_"),
            Some(d) => {
                root.push(d);
                prepare_directory(&root, uid)?;
                format!("lsc-{uid}-{d}_")
            }
        };
        let config = config_for(&root, &prefix)?;
        Ok(Self {
            config,
            root,
            prefix,
            uid,
        })
    }

    /// The iceoryx2 config of this bus: pass it to every node and every service listing.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// The root directory.
    pub fn root(&self) -> &StdPath {
        &self.root
    }

    /// The prefix of every file of this bus in `/dev/shm`.
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// A node on this bus (named `name`, iceoryx2's signal handling off: the caller handles
    /// SIGINT/SIGTERM), given up after `timeout`: a damaged management segment made node creation
    /// spin forever. On timeout the helper thread is left behind (it cannot be stopped); the
    /// caller is expected to report and exit.
    pub fn node(
        &self,
        name: Option<&str>,
        timeout: Duration,
    ) -> Result<Node<ipc::Service>, BusError> {
        self.check_management_segments()?;
        let node = self.create_within(name, timeout)?;
        self.secure_management_segments()?;
        Ok(node)
    }

    /// Create a node on a helper thread, waiting at most `timeout` for it.
    fn create_within(
        &self,
        name: Option<&str>,
        timeout: Duration,
    ) -> Result<Node<ipc::Service>, BusError> {
        let node_name: Option<NodeName> = name
            .map(|n| {
                n.try_into()
                    .map_err(|e| BusError::Failed(format!("node name {n:?}: {e:?}: not allowed")))
            })
            .transpose()?;
        let config = self.config.clone();
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::Builder::new()
            .name("lsc-bus-node".into())
            .spawn(move || {
                let mut builder = NodeBuilder::new()
                    .config(&config)
                    .signal_handling_mode(SignalHandlingMode::Disabled);
                if let Some(n) = &node_name {
                    builder = builder.name(n);
                }
                // The receiver is gone after a timeout: the node is dropped here then.
                let _ = tx.send(builder.create::<ipc::Service>());
            })
            .map_err(|e| {
                BusError::Failed(format!("cannot start a thread to make the node: {e}"))
            })?;
        match rx.recv_timeout(timeout) {
            Ok(Ok(node)) => Ok(node),
            Ok(Err(NodeCreationFailure::InsufficientPermissions)) => {
                Err(BusError::PermissionDenied(format!(
                    "permission denied on the bus {}: iceoryx2 may not create its files there",
                    self.root.display()
                )))
            }
            Ok(Err(e)) => Err(BusError::Failed(format!(
                "cannot create an iceoryx2 node on the bus {}: {e:?}",
                self.root.display()
            ))),
            Err(_) => Err(BusError::Timeout(format!(
                "no iceoryx2 node within {:.1} s (the timeout): the bus {} (files {}/{}*) \
                     may be damaged; with no lsc or lscd of yours running, remove them",
                timeout.as_secs_f64(),
                self.root.display(),
                SHM_DIRECTORY,
                self.prefix
            ))),
        }
    }

    /// The management segments of this bus in `/dev/shm` (one per iceoryx2 version that used
    /// it): what [`Bus::node`] checks before and secures after making a node.
    pub fn management_segments(&self) -> Vec<PathBuf> {
        let suffix = self.config.global.node.global_mgmt_suffix.to_string();
        let Ok(entries) = std::fs::read_dir(SHM_DIRECTORY) else {
            return Vec::new();
        };
        entries
            .flatten()
            .filter(|e| {
                let name = e.file_name();
                let name = name.to_string_lossy();
                name.starts_with(&self.prefix) && name.ends_with(&suffix)
            })
            .map(|e| e.path())
            .collect()
    }

    /// A bus of domain `domain` whose management segment has been truncated, as a crashed or
    /// hostile process might leave it: for tests of the damaged-bus path (use a domain of the
    /// test's own, so that no other test meets it). Panics when the bus cannot be set up. Only
    /// with the dev-only feature `test-support`.
    #[cfg(any(test, feature = "test-support"))]
    pub fn damaged_for_tests(domain: &str) -> Bus {
        let bus = Bus::open(Some(domain)).expect("bus");
        drop(bus.node(None, DEFAULT_NODE_TIMEOUT).expect("node"));
        let segments = bus.management_segments();
        assert_eq!(segments.len(), 1, "{segments:?}");
        std::fs::File::options()
            .write(true)
            .open(&segments[0])
            .and_then(|f| f.set_len(0))
            .expect("truncate");
        bus
    }

    /// Remove this bus's management segments and root directory (the clean-up of a test's own
    /// bus domain). Only with the dev-only feature `test-support`.
    #[cfg(any(test, feature = "test-support"))]
    pub fn remove_for_tests(&self) {
        for s in self.management_segments() {
            let _ = std::fs::remove_file(s);
        }
        let _ = std::fs::remove_dir_all(self.root());
    }

    /// Refuse a management segment that another user owns (planted to spy or block) or that is
    /// shorter than iceoryx2 makes it (truncated: node creation would spin or crash on it).
    fn check_management_segments(&self) -> Result<(), BusError> {
        for path in self.management_segments() {
            let Ok(meta) = path.symlink_metadata() else {
                continue;
            };
            check_owner(&path, &meta, self.uid)?;
            if meta.len() < MANAGEMENT_SEGMENT_BYTES {
                return Err(BusError::Damaged(format!(
                    "the bus management segment {} is damaged: {} bytes, at least {} expected \
                     (it was truncated); with no lsc or lscd of yours running, remove it",
                    path.display(),
                    meta.len(),
                    MANAGEMENT_SEGMENT_BYTES
                )));
            }
        }
        Ok(())
    }

    /// iceoryx2 makes the management segment writable by everybody; on a bus of one user only
    /// the user needs it.
    fn secure_management_segments(&self) -> Result<(), BusError> {
        for path in self.management_segments() {
            let Ok(meta) = path.symlink_metadata() else {
                continue;
            };
            if meta.uid() == self.uid && meta.mode() & 0o077 != 0 {
                std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o600)).map_err(
                    |e| BusError::Failed(format!("cannot make {} private: {e}", path.display())),
                )?;
            }
        }
        Ok(())
    }

    /// Set iceoryx2's process-wide config to this bus (through a file of the private root, the
    /// only way iceoryx2 offers), so that no fallback of iceoryx2 reads `./config/iceoryx2.toml`.
    fn pin_global_config(&self) -> Result<(), BusError> {
        let text = toml::to_string(&self.config)
            .map_err(|e| BusError::Failed(format!("cannot write the iceoryx2 config: {e}")))?;
        let file = self
            .root
            .join(format!(".iceoryx2-config-{}.toml", std::process::id()));
        std::fs::write(&file, text)
            .map_err(|e| BusError::Failed(format!("cannot write {}: {e}", file.display())))?;
        let path = FilePath::new(file.to_string_lossy().as_bytes());
        let result = path.map_err(|e| format!("{e:?}")).and_then(|p| {
            Config::setup_global_config_from_file(&p)
                .map(|_| ())
                .map_err(|e| format!("{e:?}"))
        });
        let _ = std::fs::remove_file(&file);
        result.map_err(|e| {
            BusError::Failed(format!(
                "cannot set the iceoryx2 config from {}: {e}",
                file.display()
            ))
        })
    }
}

/// A domain tag: letters, digits and `-`, 1 to [`MAX_DOMAIN_LEN`] characters.
fn check_domain(domain: &str) -> Result<(), BusError> {
    let ok = !domain.is_empty()
        && domain.len() <= MAX_DOMAIN_LEN
        && domain
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'-');
    if ok {
        Ok(())
    } else {
        let shown: String = domain.chars().take(MAX_DOMAIN_LEN + 8).collect();
        Err(BusError::BadDomain(format!(
            "{DOMAIN_VARIABLE} = {shown:?}: allowed 1 to {MAX_DOMAIN_LEN} letters, digits or '-'"
        )))
    }
}

/// Make directory `path` mode 0700 if it does not exist (whoever comes first), then check that it
/// is a real directory owned by `uid` with no access for group and others.
pub(crate) fn prepare_directory(path: &StdPath, uid: u32) -> Result<(), BusError> {
    match std::fs::DirBuilder::new().mode(PRIVATE_MODE).create(path) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
        Err(e) => {
            return Err(BusError::PermissionDenied(format!(
                "cannot create the bus directory {}: {e}",
                path.display()
            )));
        }
    }
    check_directory(path, uid)
}

/// Check that `path` is a directory (not a link) owned by `uid`, with no access for group and
/// others: else another user could list, hide or redirect the bus.
pub(crate) fn check_directory(path: &StdPath, uid: u32) -> Result<(), BusError> {
    let meta = path.symlink_metadata().map_err(|e| {
        BusError::PermissionDenied(format!("bus directory {}: {e}", path.display()))
    })?;
    if !meta.file_type().is_dir() {
        return Err(BusError::PermissionDenied(format!(
            "bus directory {}: permission denied: it is not a directory (a link or file someone \
             put there); remove it",
            path.display()
        )));
    }
    check_owner(path, &meta, uid)?;
    let mode = meta.mode() & 0o7777;
    if mode & 0o077 != 0 {
        return Err(BusError::PermissionDenied(format!(
            "bus directory {}: permission denied: mode {mode:04o} lets group or others in; \
             allowed: access for its owner only (chmod 700 {})",
            path.display(),
            path.display()
        )));
    }
    Ok(())
}

/// Refuse a file or directory of the bus that `uid` does not own.
fn check_owner(path: &StdPath, meta: &std::fs::Metadata, uid: u32) -> Result<(), BusError> {
    if meta.uid() == uid {
        return Ok(());
    }
    Err(BusError::PermissionDenied(format!(
        "{}: permission denied: owned by uid {}, not by you (uid {uid}); another user made it \
         (to hide or read your daemons?): have it removed (as root) before using lsc",
        path.display(),
        meta.uid()
    )))
}

/// iceoryx2's default config with the root and prefix of a bus.
fn config_for(root: &StdPath, prefix: &str) -> Result<Config, BusError> {
    let mut config = Config::default();
    let root_text = format!("{}/", root.display());
    let root_path = Path::new(root_text.as_bytes()).map_err(|e| {
        BusError::Failed(format!(
            "bus directory {root_text}: {e:?}: not allowed by iceoryx2"
        ))
    })?;
    config.global.set_root_path(&root_path);
    config.global.prefix = FileName::new(prefix.as_bytes()).map_err(|e| {
        BusError::Failed(format!(
            "bus prefix {prefix:?}: {e:?}: not allowed by iceoryx2"
        ))
    })?;
    Ok(config)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("lsc-bus-test-{}-{tag}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn a_private_directory_is_made_0700_and_accepted() {
        let dir = scratch("fresh");
        assert_eq!(prepare_directory(&dir, effective_uid()), Ok(()));
        let mode = dir.symlink_metadata().map(|m| m.mode() & 0o777).ok();
        assert_eq!(mode, Some(0o700));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_precreated_world_writable_root_is_refused() {
        let dir = scratch("open");
        std::fs::create_dir(&dir).expect("dir");
        std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o777)).expect("chmod");
        let e = prepare_directory(&dir, effective_uid()).expect_err("world-writable");
        assert!(e.is_unreachable(), "{e}");
        assert!(
            e.message().contains("permission denied") && e.message().contains("mode 0777"),
            "{e}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_root_owned_by_another_user_is_refused_naming_the_owner() {
        let dir = scratch("theirs");
        std::fs::create_dir(&dir).expect("dir");
        let me = effective_uid();
        // Seen as another user: the directory is owned by `me`, not by `me + 1`.
        let e = check_directory(&dir, me + 1).expect_err("not ours");
        assert!(matches!(e, BusError::PermissionDenied(_)), "{e}");
        assert!(
            e.message()
                .contains(&format!("owned by uid {me}, not by you (uid {})", me + 1)),
            "{e}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_link_in_place_of_the_root_is_refused() {
        let dir = scratch("link");
        std::fs::create_dir(&dir).expect("dir");
        let link = dir.with_extension("link");
        let _ = std::fs::remove_file(&link);
        std::os::unix::fs::symlink(&dir, &link).expect("symlink");
        let e = prepare_directory(&link, effective_uid()).expect_err("a link");
        assert!(e.message().contains("not a directory"), "{e}");
        let _ = std::fs::remove_file(&link);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn domain_tags_are_checked() {
        assert_eq!(check_domain("t1-corrupt"), Ok(()));
        for bad in ["", "a/b", "..", "a_b", &"x".repeat(MAX_DOMAIN_LEN + 1)] {
            let e = check_domain(bad).expect_err(bad);
            assert!(matches!(e, BusError::BadDomain(_)), "{e}");
            assert!(e.message().contains("allowed 1 to 32"), "{e}");
        }
    }

    #[test]
    fn the_config_survives_the_file_iceoryx2_reads_it_from() {
        let bus = Bus::open(Some(&format!("t{}-config", std::process::id()))).expect("bus");
        let text = toml::to_string(bus.config()).expect("toml");
        let file = bus.root().join("round-trip.toml");
        std::fs::write(&file, text).expect("write");
        let path = FilePath::new(file.to_string_lossy().as_bytes()).expect("path");
        let back = Config::from_file(&path).expect("read back");
        assert_eq!(&back, bus.config());
        let _ = std::fs::remove_dir_all(bus.root());
    }

    #[test]
    fn a_node_lives_under_the_private_root_and_its_management_segment_is_private() {
        let bus = Bus::open(Some(&format!("t{}-node", std::process::id()))).expect("bus");
        let node = bus.node(Some("probe"), DEFAULT_NODE_TIMEOUT).expect("node");
        let segments = bus.management_segments();
        assert_eq!(segments.len(), 1, "{segments:?}");
        let meta = segments[0].symlink_metadata().expect("segment");
        assert_eq!(meta.mode() & 0o777, 0o600);
        // The size iceoryx2 gives it, which the damage check relies on.
        assert_eq!(meta.len(), MANAGEMENT_SEGMENT_BYTES);
        assert!(bus.root().join("nodes").is_dir());
        drop(node);
        for s in segments {
            let _ = std::fs::remove_file(s);
        }
        let _ = std::fs::remove_dir_all(bus.root());
    }

    #[test]
    fn a_truncated_management_segment_is_refused_at_once() {
        let bus = Bus::damaged_for_tests(&format!("t{}-truncated", std::process::id()));
        let start = std::time::Instant::now();
        let e = bus
            .node(None, Duration::from_secs(2))
            .expect_err("damaged segment");
        assert!(start.elapsed() < Duration::from_secs(2));
        assert!(matches!(e, BusError::Damaged(_)), "{e}");
        assert!(e.message().contains("0 bytes, at least 16"), "{e}");
        // Without the check, iceoryx2 spins on it for ever: the timeout bounds that.
        let start = std::time::Instant::now();
        let e = bus
            .create_within(None, Duration::from_millis(500))
            .expect_err("iceoryx2 spins on an empty segment");
        assert!(
            start.elapsed() < Duration::from_secs(2),
            "{:?}",
            start.elapsed()
        );
        assert!(matches!(e, BusError::Timeout(_)), "{e}");
        assert!(e.message().contains("within 0.5 s"), "{e}");
        // The spinning thread makes a fresh segment (and a node) once the damaged one is gone.
        for s in bus.management_segments() {
            let _ = std::fs::remove_file(s);
        }
        std::thread::sleep(Duration::from_millis(300));
        for s in bus.management_segments() {
            let _ = std::fs::remove_file(s);
        }
        let _ = std::fs::remove_dir_all(bus.root());
    }
}
