//! The daemon's side of the live services: publishers of status, fields, particles, grains and
//! events,
//! and the notifier that wakes clients. Created on the simulation thread (iceoryx2 ports are not
//! `Send`); publishing never blocks (latest wins, a full subscriber loses old samples).

use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use lsc_shared::bus::{self, BusError, DEFAULT_NODE_TIMEOUT};
use lsc_shared::protocol::{
    EventFrame, FieldsHeader, GrainsHeader, INITIAL_FIELDS_SLICE, ParticlesHeader, ServiceNames,
    StatusFrame, Stream, client_requirements, events_service, fields_service, grains_service,
    notify_service, particles_service, status_service,
};

type Slice = iceoryx2::port::publisher::Publisher<ipc::Service, [f32], FieldsHeader>;
type ParticleSlice = iceoryx2::port::publisher::Publisher<ipc::Service, [f32], ParticlesHeader>;
type GrainSlice = iceoryx2::port::publisher::Publisher<ipc::Service, [f32], GrainsHeader>;
type GrainsService = iceoryx2::service::port_factory::publish_subscribe::PortFactory<
    ipc::Service,
    [f32],
    GrainsHeader,
>;

/// The open publishers of one daemon.
pub struct LivePorts {
    node: Node<ipc::Service>,
    status: iceoryx2::port::publisher::Publisher<ipc::Service, StatusFrame, ()>,
    fields: Slice,
    particles: ParticleSlice,
    /// The grains service (asked whether anyone subscribes) and its publisher.
    grains: (GrainsService, GrainSlice),
    events: iceoryx2::port::publisher::Publisher<ipc::Service, EventFrame, ()>,
    notifier: iceoryx2::port::notifier::Notifier<ipc::Service>,
    failures: u64,
}

/// Why the live services could not be opened.
#[derive(Debug)]
pub enum OpenError {
    /// Another daemon of this name is running.
    NameTaken(String),
    /// The bus cannot be used (permission, damage, timeout).
    Bus(BusError),
    /// Anything else (shared memory, a client of another protocol version holding the service).
    Other(String),
}

impl std::fmt::Display for OpenError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NameTaken(s) | Self::Other(s) => f.write_str(s),
            Self::Bus(e) => write!(f, "{e}"),
        }
    }
}

/// A node `lscd/NAME` of this process on the user's bus (signal handling left to us: tokio
/// handles SIGINT/SIGTERM), made within [`DEFAULT_NODE_TIMEOUT`].
pub fn daemon_node(name: &str) -> Result<Node<ipc::Service>, BusError> {
    let node = bus::node(Some(&format!("lscd/{name}")), DEFAULT_NODE_TIMEOUT)?;
    // Resources of daemons and clients that died (SIGKILL) are removed before we look.
    node.try_cleanup_dead_nodes();
    Ok(node)
}

impl LivePorts {
    /// Open (or take over) the services of daemon `name`; refused when another live daemon holds
    /// them.
    pub fn open(name: &str) -> Result<Self, OpenError> {
        let names = ServiceNames::new(name).map_err(|e| OpenError::Other(e.to_string()))?;
        let node = daemon_node(name).map_err(OpenError::Bus)?;
        let attrs = client_requirements().map_err(|e| OpenError::Other(e.to_string()))?;
        let other = |what: &str, e: &dyn std::fmt::Debug| {
            OpenError::Other(format!(
                "cannot open the {what} service of \"{name}\": {e:?}"
            ))
        };
        let service_name =
            |s: &str| -> Result<ServiceName, OpenError> { s.try_into().map_err(|e| other(s, &e)) };
        let status_service = status_service(node.service_builder(&service_name(&names.status)?))
            .open_or_create_with_attributes(&attrs)
            .map_err(|e| other("status", &e))?;
        let status = match status_service.publisher_builder().create() {
            Ok(p) => p,
            Err(_) => {
                // Someone holds the publisher: read who from the last status.
                // (the history reaches a new subscriber within the daemon's 0.25 s connection
                // interval).
                let pid = status_service
                    .subscriber_builder()
                    .create()
                    .ok()
                    .and_then(|s| {
                        let deadline =
                            std::time::Instant::now() + std::time::Duration::from_secs(1);
                        while std::time::Instant::now() < deadline {
                            if let Ok(Some(frame)) = s.receive() {
                                return Some(frame.pid);
                            }
                            std::thread::sleep(std::time::Duration::from_millis(20));
                        }
                        None
                    });
                let who = pid.map(|p| format!(" (pid {p})")).unwrap_or_default();
                return Err(OpenError::NameTaken(format!(
                    "a daemon named \"{name}\" is already running{who}: stop it (`lsc ctl {name} stop`) or give this one another --name"
                )));
            }
        };
        let fields = fields_service(node.service_builder(&service_name(&names.fields)?))
            .open_or_create_with_attributes(&attrs)
            .map_err(|e| other("fields", &e))?
            .publisher_builder()
            .initial_max_slice_len(INITIAL_FIELDS_SLICE)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| other("fields", &e))?;
        let particles = particles_service(node.service_builder(&service_name(&names.particles)?))
            .open_or_create_with_attributes(&attrs)
            .map_err(|e| other("particles", &e))?
            .publisher_builder()
            .initial_max_slice_len(INITIAL_FIELDS_SLICE)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| other("particles", &e))?;
        let grains_service = grains_service(node.service_builder(&service_name(&names.grains)?))
            .open_or_create_with_attributes(&attrs)
            .map_err(|e| other("grains", &e))?;
        let grains_publisher = grains_service
            .publisher_builder()
            .initial_max_slice_len(INITIAL_FIELDS_SLICE)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()
            .map_err(|e| other("grains", &e))?;
        let events = events_service(node.service_builder(&service_name(&names.events)?))
            .open_or_create_with_attributes(&attrs)
            .map_err(|e| other("events", &e))?
            .publisher_builder()
            .create()
            .map_err(|e| other("events", &e))?;
        let notifier = notify_service(node.service_builder(&service_name(&names.notify)?))
            .open_or_create_with_attributes(&attrs)
            .map_err(|e| other("notify", &e))?
            .notifier_builder()
            .create()
            .map_err(|e| other("notify", &e))?;
        Ok(Self {
            node,
            status,
            fields,
            particles,
            grains: (grains_service, grains_publisher),
            events,
            notifier,
            failures: 0,
        })
    }

    fn notify(&mut self, stream: Stream) {
        if self
            .notifier
            .notify_with_custom_event_id(EventId::new(stream as usize))
            .is_err()
        {
            self.failures += 1;
        }
    }

    /// Publish a status frame.
    pub fn status(&mut self, frame: &StatusFrame) {
        if self.status.send_copy(*frame).is_err() {
            self.failures += 1;
        }
        self.notify(Stream::Status);
    }

    /// Publish a fields frame.
    pub fn fields(&mut self, header: &FieldsHeader, data: &[f32]) {
        let sent = self.fields.loan_slice_uninit(data.len()).map(|mut s| {
            *s.user_header_mut() = *header;
            s.write_from_slice(data).send()
        });
        if !matches!(sent, Ok(Ok(_))) {
            self.failures += 1;
        }
        self.notify(Stream::Fields);
    }

    /// Publish a particles frame.
    pub fn particles(&mut self, header: &ParticlesHeader, data: &[f32]) {
        let sent = self.particles.loan_slice_uninit(data.len()).map(|mut s| {
            *s.user_header_mut() = *header;
            s.write_from_slice(data).send()
        });
        if !matches!(sent, Ok(Ok(_))) {
            self.failures += 1;
        }
        self.notify(Stream::Particles);
    }

    /// Whether a client subscribes to the grains (they are built only then).
    pub fn wants_grains(&self) -> bool {
        self.grains.0.dynamic_config().number_of_subscribers() > 0
    }

    /// Publish a grains frame.
    pub fn grains(&mut self, header: &GrainsHeader, data: &[f32]) {
        let sent = self.grains.1.loan_slice_uninit(data.len()).map(|mut s| {
            *s.user_header_mut() = *header;
            s.write_from_slice(data).send()
        });
        if !matches!(sent, Ok(Ok(_))) {
            self.failures += 1;
        }
        self.notify(Stream::Grains);
    }

    /// Publish an event.
    pub fn event(&mut self, frame: &EventFrame) {
        if self.events.send_copy(*frame).is_err() {
            self.failures += 1;
        }
        self.notify(Stream::Events);
    }

    /// Hand the history (last status, fields, recent events) to subscribers that attached since
    /// the last publication (the runner calls this four times a second).
    pub fn update_connections(&mut self) {
        let _ = self.status.update_connections();
        let _ = self.fields.update_connections();
        let _ = self.particles.update_connections();
        let _ = self.grains.1.update_connections();
        let _ = self.events.update_connections();
    }

    /// Remove the resources of clients (and daemons) that died without cleaning up.
    pub fn cleanup_dead_nodes(&mut self) {
        self.node.try_cleanup_dead_nodes();
    }

    /// Publications that failed so far (a full or vanished subscriber is not a failure).
    pub fn failures(&self) -> u64 {
        self.failures
    }
}
