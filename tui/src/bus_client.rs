//! The client end of a daemon's iceoryx2 services: find the running daemons, open one daemon's
//! services with the shared builders (so the settings match the daemon's bit for bit), read its
//! status, and make a control round trip with a timeout.
//!
//! The ports are not `Send`: a [`Client`] and its [`Connection`]s live on one thread.

use crate::failure::Failure;
use iceoryx2::port::client::Client as RequestClient;
use iceoryx2::port::listener::{Listener, ListenerCreateError};
use iceoryx2::port::subscriber::{Subscriber, SubscriberCreateError};
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::client::ClientCreateError;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;
use lsc_shared::bus::{self, Bus, BusError, DEFAULT_NODE_TIMEOUT};
use lsc_shared::protocol::{
    ControlReply, ControlRequest, EventFrame, FieldsHeader, MAX_CONTROLLERS, MAX_NODES,
    MAX_STATUS_READERS, MAX_VIEWS, ParticlesHeader, ProtocolError, ServiceNames, StatusFrame,
    client_requirements, control_service, daemon_of_status_service, events_service, fields_service,
    notify_service, particles_service, protocol_mismatch, status_service,
};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// How long [`Client::list`] waits for each daemon's last status.
pub const LIST_STATUS_WAIT: Duration = Duration::from_millis(1500);

/// A running daemon as `lsc list` shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct DaemonInfo {
    /// Daemon name.
    pub name: String,
    /// Its last status, if it published one in time.
    pub status: Option<StatusFrame>,
    /// Why it could not be read, if it could not.
    pub problem: Option<String>,
}

/// A node on the user's bus (iceoryx2 shared memory) from which daemons are found and reached.
pub struct Client {
    node: Node<ipc::Service>,
    bus: &'static Bus,
}

/// The open services of one daemon.
pub struct Connection {
    /// The daemon's name.
    pub name: String,
    status_service: PubSubFactory<ipc::Service, StatusFrame, ()>,
    /// Status frames (latest wins).
    pub status: Subscriber<ipc::Service, StatusFrame, ()>,
    /// Field averages.
    pub fields: Option<Subscriber<ipc::Service, [f32], FieldsHeader>>,
    /// Particle positions.
    pub particles: Option<Subscriber<ipc::Service, [f32], ParticlesHeader>>,
    /// Events (with history).
    pub events: Option<Subscriber<ipc::Service, EventFrame, ()>>,
    /// Notifications after each publication.
    pub notify: Option<Listener<ipc::Service>>,
    control: Option<ControlPort>,
    /// Why a port could not be had because its slots were all taken ("too many clients: …"),
    /// if that happened.
    pub refused: Option<String>,
}

/// A client port of a daemon's control service.
type ControlPort = RequestClient<ipc::Service, ControlRequest, (), ControlReply, ()>;

/// The status service of a daemon and a subscriber to it.
type StatusPorts = (
    PubSubFactory<ipc::Service, StatusFrame, ()>,
    Subscriber<ipc::Service, StatusFrame, ()>,
);

static REQUEST_COUNTER: AtomicU64 = AtomicU64::new(1);

/// A request id unique to this process (pid in the upper half).
pub fn next_request_id() -> u64 {
    (u64::from(std::process::id()) << 32) | REQUEST_COUNTER.fetch_add(1, Ordering::Relaxed)
}

fn service_name(name: &str) -> Result<ServiceName, Failure> {
    ServiceName::new(name).map_err(|e| Failure::other(format!("service name {name:?}: {e:?}")))
}

fn names_of(daemon: &str) -> Result<ServiceNames, Failure> {
    ServiceNames::new(daemon).map_err(|e| Failure::rejected(e.to_string()))
}

/// What to say when no daemon of this user is running: how to start one, and that daemons of
/// other users are out of sight (each user has a bus of their own).
pub fn nobody_running() -> String {
    format!(
        "no daemon of yours (uid {}) is running: `lsc demo` starts the demo, `lscd run` any \
         scene (a daemon of another user is not visible to you: each user has a bus of their \
         own; run lsc as the user who started it)",
        lsc_shared::bus::effective_uid()
    )
}

/// The message when every slot of a port kind is taken: how many are allowed and who holds them.
fn too_many_clients(daemon: &str, allowed: usize, who: &str) -> String {
    format!(
        "daemon {daemon}: too many clients: {allowed} {who} allowed at once; try again when one \
         has finished"
    )
}

fn requirements() -> Result<AttributeVerifier, Failure> {
    client_requirements().map_err(|e| Failure::other(format!("protocol attributes: {e}")))
}

/// The failure of `lsc` for a bus that cannot be used: exit 3 when it cannot be reached
/// (permission, damage, timeout), 2 for a bad `LSC_BUS_DOMAIN`, else 1.
pub(crate) fn bus_failure(e: BusError) -> Failure {
    match e {
        BusError::BadDomain(m) => Failure::rejected(m),
        e if e.is_unreachable() => Failure::no_daemon(e.to_string()),
        e => Failure::other(e.to_string()),
    }
}

impl Client {
    /// A client whose node is made within [`DEFAULT_NODE_TIMEOUT`] (see [`Client::with_timeout`]).
    pub fn new() -> Result<Self, Failure> {
        Self::with_timeout(DEFAULT_NODE_TIMEOUT)
    }

    /// A node on the user's bus made within `timeout` (exit 3 after it), with iceoryx2's own
    /// signal handling off (the caller handles SIGINT) and its log quiet unless `IOX2_LOG_LEVEL`
    /// asks otherwise (it would write over the screen).
    pub fn with_timeout(timeout: Duration) -> Result<Self, Failure> {
        set_log_level_from_env_or(LogLevel::Fatal);
        let bus = bus::bus().map_err(bus_failure)?;
        let node = bus.node(None, timeout).map_err(bus_failure)?;
        Ok(Self { node, bus })
    }

    /// Remove what daemons that died without cleaning up left in shared memory.
    pub(crate) fn clean_up_dead(&self) {
        let _ = self.node.try_cleanup_dead_nodes();
    }

    /// Names of the daemons whose status service exists, sorted.
    pub(crate) fn daemon_names(&self) -> Result<Vec<String>, Failure> {
        self.clean_up_dead();
        let mut names = Vec::new();
        ipc::Service::list(self.bus.config(), |details| {
            if let Some(n) = daemon_of_status_service(details.static_details.name().as_str()) {
                names.push(n.to_string());
            }
            CallbackProgression::Continue
        })
        .map_err(|e| Failure::other(format!("cannot list iceoryx2 services: {e:?}")))?;
        names.sort();
        names.dedup();
        Ok(names)
    }

    /// Every running daemon with its last status (a daemon without a live publisher is left
    /// out: its services are what a dead daemon left behind while clients still held them).
    pub fn list(&self, wait: Duration) -> Result<Vec<DaemonInfo>, Failure> {
        let mut out = Vec::new();
        let mut waiting = Vec::new();
        for name in self.daemon_names()? {
            match self.open_status(&name) {
                Ok((factory, sub)) => {
                    if factory.dynamic_config().number_of_publishers() > 0 {
                        waiting.push((name, sub));
                    }
                }
                Err(e) => out.push(DaemonInfo {
                    name,
                    status: None,
                    problem: Some(e.message),
                }),
            }
        }
        let deadline = Instant::now() + wait;
        let mut got: Vec<Option<StatusFrame>> = vec![None; waiting.len()];
        while got.iter().any(Option::is_none) && Instant::now() < deadline {
            for (i, (_, sub)) in waiting.iter().enumerate() {
                if let Some(s) = latest_status(sub) {
                    got[i] = Some(s);
                }
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        for ((name, _), status) in waiting.into_iter().zip(got) {
            let problem = status
                .is_none()
                .then(|| format!("no status within {:.1} s", wait.as_secs_f64()));
            out.push(DaemonInfo {
                name,
                status,
                problem,
            });
        }
        out.sort_by(|a, b| a.name.cmp(&b.name));
        Ok(out)
    }

    /// Explain why a service of `name` could not be opened.
    fn open_failure(&self, daemon: &str, service: &str, error: String) -> Failure {
        if let Ok(sn) = service_name(service) {
            for pattern in [
                MessagingPattern::PublishSubscribe,
                MessagingPattern::RequestResponse,
            ] {
                if let Ok(Some(d)) = ipc::Service::details(&sn, self.bus.config(), pattern)
                    && let Some(e) = protocol_mismatch(d.static_details.attributes())
                {
                    return Failure::other(format!("daemon {daemon}: {e}"));
                }
            }
        }
        if error.contains("ExceedsMaxNumberOfNodes") {
            return Failure::no_daemon(too_many_clients(daemon, MAX_NODES, "processes"));
        }
        if error.contains("DoesNotExist") {
            let running = self.daemon_names().unwrap_or_default();
            let hint = if running.is_empty() {
                nobody_running()
            } else {
                format!("running: {}", running.join(", "))
            };
            return Failure::no_daemon(format!("no daemon named {daemon:?}: {hint}"));
        }
        Failure::other(format!("daemon {daemon}: cannot open {service}: {error}"))
    }

    fn open_status(&self, daemon: &str) -> Result<StatusPorts, Failure> {
        let names = names_of(daemon)?;
        let factory = status_service(self.node.service_builder(&service_name(&names.status)?))
            .open_with_attributes(&requirements()?)
            .map_err(|e| self.open_failure(daemon, &names.status, format!("{e:?}")))?;
        let sub = factory.subscriber_builder().create().map_err(|e| {
            if e == SubscriberCreateError::ExceedsMaxSupportedSubscribers {
                Failure::no_daemon(too_many_clients(
                    daemon,
                    MAX_STATUS_READERS,
                    "status readers",
                ))
            } else {
                Failure::other(format!("daemon {daemon}: status subscriber: {e:?}"))
            }
        })?;
        Ok((factory, sub))
    }

    /// The daemon's last status, waiting up to `timeout` for it (exit 3 without one).
    pub fn status(&self, daemon: &str, timeout: Duration) -> Result<StatusFrame, Failure> {
        let (factory, sub) = self.open_status(daemon)?;
        if factory.dynamic_config().number_of_publishers() == 0 {
            return Err(Failure::no_daemon(format!(
                "daemon {daemon} is not running (its services are left over)"
            )));
        }
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(s) = latest_status(&sub) {
                s.header
                    .check()
                    .map_err(|e| Failure::other(format!("daemon {daemon}: {e}")))?;
                return Ok(s);
            }
            if Instant::now() >= deadline {
                return Err(Failure::no_daemon(format!(
                    "daemon {daemon} published no status within {:.1} s",
                    timeout.as_secs_f64()
                )));
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Open all services of daemon `daemon`. The status service must exist; the others are
    /// opened when they do (a daemon creates them one after the other).
    pub fn connect(&self, daemon: &str) -> Result<Connection, Failure> {
        let names = names_of(daemon)?;
        let (status_service, status) = self.open_status(daemon)?;
        let req = requirements()?;
        let b = |n: &str| service_name(n).map(|s| self.node.service_builder(&s));
        let mut refused = None;
        let mut note = |full: bool, allowed: usize, who: &str| {
            if full && refused.is_none() {
                refused = Some(too_many_clients(daemon, allowed, who));
            }
        };
        let subscriber_full =
            |e: &SubscriberCreateError| *e == SubscriberCreateError::ExceedsMaxSupportedSubscribers;
        let fields = fields_service(b(&names.fields)?)
            .open_with_attributes(&req)
            .ok()
            .and_then(|f| match f.subscriber_builder().create() {
                Ok(s) => Some(s),
                Err(e) => {
                    note(subscriber_full(&e), MAX_VIEWS, "attached views");
                    None
                }
            });
        let particles = particles_service(b(&names.particles)?)
            .open_with_attributes(&req)
            .ok()
            .and_then(|f| match f.subscriber_builder().create() {
                Ok(s) => Some(s),
                Err(e) => {
                    note(subscriber_full(&e), MAX_VIEWS, "attached views");
                    None
                }
            });
        let events = events_service(b(&names.events)?)
            .open_with_attributes(&req)
            .ok()
            .and_then(|f| match f.subscriber_builder().create() {
                Ok(s) => Some(s),
                Err(e) => {
                    note(subscriber_full(&e), MAX_STATUS_READERS, "event readers");
                    None
                }
            });
        let notify = notify_service(b(&names.notify)?)
            .open_with_attributes(&req)
            .ok()
            .and_then(|f| match f.listener_builder().create() {
                Ok(l) => Some(l),
                Err(e) => {
                    let full = e == ListenerCreateError::ExceedsMaxSupportedListeners;
                    note(full, MAX_STATUS_READERS, "listeners");
                    None
                }
            });
        let control = match self.control_port(daemon) {
            Ok(c) => Some(c),
            Err(f) => {
                if f.message.contains("too many clients") && refused.is_none() {
                    refused = Some(f.message);
                }
                None
            }
        };
        Ok(Connection {
            name: daemon.to_string(),
            status_service,
            status,
            fields,
            particles,
            events,
            notify,
            control,
            refused,
        })
    }

    /// A client port of daemon `daemon`'s control service; "too many clients: 16 controllers
    /// allowed" (exit 3) when every slot is taken.
    fn control_port(&self, daemon: &str) -> Result<ControlPort, Failure> {
        let names = names_of(daemon)?;
        let factory = control_service(self.node.service_builder(&service_name(&names.control)?))
            .open_with_attributes(&requirements()?)
            .map_err(|e| self.open_failure(daemon, &names.control, format!("{e:?}")))?;
        factory.client_builder().create().map_err(|e| {
            if e == ClientCreateError::ExceedsMaxSupportedClients {
                Failure::no_daemon(too_many_clients(daemon, MAX_CONTROLLERS, "controllers"))
            } else {
                Failure::other(format!("daemon {daemon}: control client: {e:?}"))
            }
        })
    }

    /// Send `request` to daemon `daemon` and wait up to `timeout` for the reply.
    pub fn control(
        &self,
        daemon: &str,
        request: ControlRequest,
        timeout: Duration,
    ) -> Result<ControlReply, Failure> {
        // Only the control port (and no subscriber) is taken, for as long as the request runs.
        let client = match self.control_port(daemon) {
            Ok(c) => c,
            Err(f) if f.message.contains("too many clients") => return Err(f),
            Err(f) => {
                // The daemon may still be creating its services (its status comes first).
                self.open_status(daemon).map_err(|_| f)?;
                std::thread::sleep(Duration::from_millis(200));
                self.control_port(daemon)?
            }
        };
        round_trip(daemon, &client, request, timeout)
    }
}

/// The newest status in `sub`'s buffer (older ones are dropped: latest wins).
fn latest_status(sub: &Subscriber<ipc::Service, StatusFrame, ()>) -> Option<StatusFrame> {
    let mut last = None;
    while let Ok(Some(s)) = sub.receive() {
        last = Some(*s);
    }
    last
}

impl Connection {
    /// True while the daemon's status publisher exists (false once it exited or, after dead
    /// nodes are cleaned up, died).
    pub(crate) fn has_publisher(&self) -> bool {
        self.status_service.dynamic_config().number_of_publishers() > 0
    }

    /// True when the control service was found.
    pub(crate) fn has_control(&self) -> bool {
        self.control.is_some()
    }

    /// The newest status received since the last call.
    pub(crate) fn latest_status(&self) -> Option<StatusFrame> {
        latest_status(&self.status)
    }

    /// Send `request` and wait up to `timeout` for the daemon's reply (exit 3 on silence).
    pub fn control(
        &self,
        request: ControlRequest,
        timeout: Duration,
    ) -> Result<ControlReply, Failure> {
        let name = &self.name;
        let client = self.control.as_ref().ok_or_else(|| {
            Failure::no_daemon(match &self.refused {
                Some(too_many) => too_many.clone(),
                None => format!("daemon {name} has no control service (yet)"),
            })
        })?;
        round_trip(name, client, request, timeout)
    }
}

/// Send `request` on `client` and wait up to `timeout` for daemon `name`'s reply (exit 3 on
/// silence).
fn round_trip(
    name: &str,
    client: &ControlPort,
    request: ControlRequest,
    timeout: Duration,
) -> Result<ControlReply, Failure> {
    let pending = client
        .send_copy(request)
        .map_err(|e| Failure::no_daemon(format!("daemon {name}: request not sent: {e:?}")))?;
    let start = Instant::now();
    loop {
        match pending.receive() {
            Ok(Some(reply)) => {
                let reply: ControlReply = *reply;
                return match reply.header.check() {
                    Ok(()) => Ok(reply),
                    Err(e @ ProtocolError::Version { .. }) => {
                        Err(Failure::other(format!("daemon {name}: {e}")))
                    }
                    Err(e) => Err(Failure::other(format!("daemon {name}: bad reply: {e}"))),
                };
            }
            Ok(None) => {}
            Err(e) => {
                return Err(Failure::no_daemon(format!(
                    "daemon {name}: no reply: {e:?}"
                )));
            }
        }
        if start.elapsed() >= timeout {
            return Err(Failure::no_daemon(format!(
                "daemon {name} did not answer within {:.1} s",
                timeout.as_secs_f64()
            )));
        }
        if !pending.is_connected() && start.elapsed() > Duration::from_millis(500) {
            return Err(Failure::no_daemon(format!(
                "daemon {name} went away before answering"
            )));
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}
