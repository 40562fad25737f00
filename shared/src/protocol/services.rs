//! The iceoryx2 service settings of each stream and the protocol attribute, in one place so that
//! the daemon (which creates the services) and every client (which opens them) agree.

use super::{
    ControlReply, ControlRequest, EventFrame, FieldsHeader, GrainsHeader, PROTOCOL_VERSION,
    ParticlesHeader, ProtocolError, StatusFrame,
};
use iceoryx2::prelude::*;
use iceoryx2::service::builder::{
    event as event_builder, publish_subscribe as pubsub_builder,
    request_response as request_builder,
};

/// Service attribute holding [`PROTOCOL_VERSION`] as decimal text.
pub const PROTOCOL_ATTRIBUTE: &str = "lsc.protocol";
/// Events kept for late subscribers.
pub const EVENT_HISTORY: usize = 64;
/// Largest grid the fields service is sized for at first (it grows by powers of two).
pub const INITIAL_FIELDS_SLICE: usize = 64 * 1024;

/// Clients reading one daemon's status, events and notifications at once (a subscriber or
/// listener each): `lsc ctl N status`, `lsc list`, attached views, sweep watchers. The next one
/// is told "too many clients".
pub const MAX_STATUS_READERS: usize = 64;
/// Attached views (`lsc attach`, `lsc demo`) of one daemon at once: the fields and particles
/// subscribers, which are the large ones in shared memory (each slot reserves room for a few
/// frames of up to megabytes).
pub const MAX_VIEWS: usize = 16;
/// Clients holding one daemon's control port at once: each attached view, and each
/// `lsc ctl N pause|resume|step|set|checkpoint|stop` while it waits for its reply.
pub const MAX_CONTROLLERS: usize = 16;
/// Nodes of the daemon itself on its services (the simulation thread's and the control
/// server's).
pub const DAEMON_NODES: usize = 2;
/// Processes (iceoryx2 nodes) that may have one service of a daemon open at once: every reader
/// and controller plus the daemon; larger than any port limit, so that a client finds its port
/// slot taken ("too many clients") before iceoryx2's node limit (its default of 20 was below the
/// 32 subscribers configured before: 30 parallel `lsc ctl N status` failed 63 times in 7665 with
/// "ExceedsMaxNumberOfNodes").
pub const MAX_NODES: usize = MAX_STATUS_READERS + MAX_CONTROLLERS + DAEMON_NODES;

/// Status service: latest wins, the last one kept for late subscribers, one publisher (which is
/// how a second daemon of the same name is refused).
pub fn status_service<S: iceoryx2::service::Service>(
    builder: iceoryx2::service::builder::Builder<S>,
) -> pubsub_builder::Builder<StatusFrame, (), S> {
    builder
        .publish_subscribe::<StatusFrame>()
        .max_publishers(1)
        .max_subscribers(MAX_STATUS_READERS)
        .max_nodes(MAX_NODES)
        .history_size(1)
        .subscriber_max_buffer_size(4)
        .enable_safe_overflow(true)
}

/// A service of `[f32]` slices with header `H` (fields, particles, grains): slices grown by
/// powers of two, latest wins, the last one kept for late subscribers, one publisher.
fn slice_service<H: std::fmt::Debug + ZeroCopySend, S: iceoryx2::service::Service>(
    builder: iceoryx2::service::builder::Builder<S>,
) -> pubsub_builder::Builder<[f32], H, S> {
    builder
        .publish_subscribe::<[f32]>()
        .user_header::<H>()
        .max_publishers(1)
        .max_subscribers(MAX_VIEWS)
        .max_nodes(MAX_NODES)
        .history_size(1)
        .subscriber_max_buffer_size(2)
        .enable_safe_overflow(true)
}

/// Fields service: a [`slice_service`] of [`FieldsHeader`].
pub fn fields_service<S: iceoryx2::service::Service>(
    builder: iceoryx2::service::builder::Builder<S>,
) -> pubsub_builder::Builder<[f32], FieldsHeader, S> {
    slice_service(builder)
}

/// Particles service: a [`slice_service`] of [`ParticlesHeader`].
pub fn particles_service<S: iceoryx2::service::Service>(
    builder: iceoryx2::service::builder::Builder<S>,
) -> pubsub_builder::Builder<[f32], ParticlesHeader, S> {
    slice_service(builder)
}

/// Grains service: a [`slice_service`] of [`GrainsHeader`] without a history. The daemon builds
/// grains only while someone subscribes, so a kept frame would be as old as the last subscriber:
/// a new subscriber gets the next frame built for it instead, never a stale one.
pub fn grains_service<S: iceoryx2::service::Service>(
    builder: iceoryx2::service::builder::Builder<S>,
) -> pubsub_builder::Builder<[f32], GrainsHeader, S> {
    slice_service(builder).history_size(0)
}

/// Events service: the last [`EVENT_HISTORY`] kept for late subscribers.
pub fn events_service<S: iceoryx2::service::Service>(
    builder: iceoryx2::service::builder::Builder<S>,
) -> pubsub_builder::Builder<EventFrame, (), S> {
    builder
        .publish_subscribe::<EventFrame>()
        .max_publishers(1)
        .max_subscribers(MAX_STATUS_READERS)
        .max_nodes(MAX_NODES)
        .history_size(EVENT_HISTORY)
        .subscriber_max_buffer_size(EVENT_HISTORY)
        .enable_safe_overflow(true)
}

/// Control service: one server (the daemon), many clients.
pub fn control_service<S: iceoryx2::service::Service>(
    builder: iceoryx2::service::builder::Builder<S>,
) -> request_builder::Builder<ControlRequest, (), ControlReply, (), S> {
    builder
        .request_response::<ControlRequest, ControlReply>()
        .max_servers(1)
        .max_clients(MAX_CONTROLLERS)
        .max_nodes(MAX_NODES)
        .max_active_requests_per_client(4)
        .max_response_buffer_size(4)
        .enable_safe_overflow_for_requests(true)
        .enable_safe_overflow_for_responses(true)
}

/// Notify service: one notifier (the daemon), many listeners; ids are [`Stream`](super::Stream)s.
pub fn notify_service<S: iceoryx2::service::Service>(
    builder: iceoryx2::service::builder::Builder<S>,
) -> event_builder::Builder<S> {
    builder
        .event()
        .max_notifiers(1)
        .max_listeners(MAX_STATUS_READERS)
        .max_nodes(MAX_NODES)
        .event_id_max_value(8)
}

/// The attributes every side opens services with: this protocol version. The daemon passes it to
/// `open_or_create_with_attributes` (a new service gets the attribute, an existing one must have
/// it); clients to `open_with_attributes`. Nothing else is an attribute: a service outlives its
/// daemon while clients hold it, so a scene name or pid would go stale (they are in
/// [`StatusFrame`]).
pub fn client_requirements() -> Result<AttributeVerifier, Box<dyn std::error::Error>> {
    Ok(AttributeVerifier::new().require(
        &PROTOCOL_ATTRIBUTE.try_into()?,
        &PROTOCOL_VERSION.to_string().as_str().try_into()?,
    )?)
}

/// The value of attribute `key` in `attributes`, if set.
pub fn attribute(attributes: &AttributeSet, key: &str) -> Option<String> {
    attributes
        .iter()
        .find(|a| a.key().as_bytes() == key.as_bytes())
        .map(|a| a.value().to_string())
}

/// If a service's attributes say another protocol version, the error a client reports.
pub fn protocol_mismatch(attributes: &AttributeSet) -> Option<ProtocolError> {
    let theirs = attribute(attributes, PROTOCOL_ATTRIBUTE)?;
    let theirs: u32 = theirs.parse().unwrap_or(u32::MAX);
    (theirs != PROTOCOL_VERSION).then_some(ProtocolError::Version { theirs })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::{Command, FrameHeader, ServiceNames, Stream, Text};

    /// What the limits (64 status readers, 16 views and controllers, 82 nodes) do to
    /// a client that still asks for the settings before them (32 ports of each kind, iceoryx2's
    /// default of 20 nodes). Such a client cannot meet these services anyway (it looks on
    /// iceoryx2's default bus, not on the user's), so the payloads being unchanged the protocol
    /// version stays; were it pointed at the user's bus, this is what it would get.
    #[test]
    fn clients_of_the_previous_settings_open_what_did_not_shrink()
    -> Result<(), Box<dyn std::error::Error>> {
        use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError;
        use iceoryx2::service::builder::request_response::RequestResponseOpenError;
        let node = NodeBuilder::new()
            .config(crate::bus::bus()?.config())
            .create::<local::Service>()?;
        let names = ServiceNames::new("compat-test")?;
        let attrs = client_requirements()?;
        let status_name: ServiceName = names.status.as_str().try_into()?;
        let control_name: ServiceName = names.control.as_str().try_into()?;
        let _status = status_service(node.service_builder(&status_name))
            .open_or_create_with_attributes(&attrs)?;
        let _control = control_service(node.service_builder(&control_name))
            .open_or_create_with_attributes(&attrs)?;
        // Status (and events, notify): 64 ≥ 32, opened as before.
        let previous_status = node
            .service_builder(&status_name)
            .publish_subscribe::<StatusFrame>()
            .max_publishers(1)
            .max_subscribers(32)
            .max_nodes(20)
            .history_size(1)
            .subscriber_max_buffer_size(4)
            .enable_safe_overflow(true)
            .open_with_attributes(&client_requirements()?);
        assert!(previous_status.is_ok());
        // Control (and fields, particles): 16 < 32, refused by iceoryx2 naming why.
        let previous_control = node
            .service_builder(&control_name)
            .request_response::<ControlRequest, ControlReply>()
            .max_servers(1)
            .max_clients(32)
            .max_active_requests_per_client(4)
            .max_response_buffer_size(4)
            .enable_safe_overflow_for_requests(true)
            .enable_safe_overflow_for_responses(true)
            .open_with_attributes(&client_requirements()?);
        assert_eq!(
            previous_control.err(),
            Some(RequestResponseOpenError::DoesNotSupportRequestedAmountOfClients)
        );
        // A daemon of the previous settings, reached by a client of these: refused too.
        let old_name: ServiceName = "lsc/compat-old/status".try_into()?;
        let _old = node
            .service_builder(&old_name)
            .publish_subscribe::<StatusFrame>()
            .max_publishers(1)
            .max_subscribers(32)
            .history_size(1)
            .subscriber_max_buffer_size(4)
            .enable_safe_overflow(true)
            .open_or_create_with_attributes(&attrs)?;
        let new_client = status_service(node.service_builder(&old_name))
            .open_with_attributes(&client_requirements()?);
        assert_eq!(
            new_client.err(),
            Some(PublishSubscribeOpenError::DoesNotSupportRequestedAmountOfSubscribers)
        );
        Ok(())
    }

    #[test]
    fn services_open_with_the_settings_they_were_created_with()
    -> Result<(), Box<dyn std::error::Error>> {
        let node = NodeBuilder::new()
            .config(crate::bus::bus()?.config())
            .create::<local::Service>()?;
        let names = ServiceNames::new("protocol-test")?;
        let attrs = client_requirements()?;
        let created = status_service(node.service_builder(&names.status.as_str().try_into()?))
            .open_or_create_with_attributes(&attrs)?;
        let publisher = created.publisher_builder().create()?;
        let frame = StatusFrame {
            header: FrameHeader::new(1, 2, 0.5),
            ..StatusFrame::default()
        };
        publisher.send_copy(frame)?;
        let opened = status_service(node.service_builder(&names.status.as_str().try_into()?))
            .open_with_attributes(&client_requirements()?)?;
        assert_eq!(
            attribute(opened.attributes(), PROTOCOL_ATTRIBUTE),
            Some(PROTOCOL_VERSION.to_string())
        );
        assert_eq!(protocol_mismatch(opened.attributes()), None);
        let subscriber = opened.subscriber_builder().create()?;
        // A second publisher of the same name is refused: how a second daemon is kept out.
        assert!(opened.publisher_builder().create().is_err());
        // The late subscriber gets the last status as soon as the publisher looks for new
        // connections (the daemon does at every publication and between steps while paused).
        iceoryx2::port::update_connections::UpdateConnections::update_connections(&publisher)?;
        let got = subscriber.receive()?.map(|s| *s);
        assert_eq!(got.map(|s| s.header), Some(frame.header));

        let fields = fields_service(node.service_builder(&names.fields.as_str().try_into()?))
            .open_or_create_with_attributes(&attrs)?;
        let fields_pub = fields
            .publisher_builder()
            .initial_max_slice_len(16)
            .allocation_strategy(AllocationStrategy::PowerOfTwo)
            .create()?;
        let fields_sub = fields_service(node.service_builder(&names.fields.as_str().try_into()?))
            .open_with_attributes(&client_requirements()?)?
            .subscriber_builder()
            .create()?;
        let mut sample = fields_pub.loan_slice_uninit(100)?;
        *sample.user_header_mut() = FieldsHeader {
            ny: 7,
            ..FieldsHeader::default()
        };
        let sample = sample.write_from_fn(|i| i as f32);
        sample.send()?;
        let got = fields_sub.receive()?.ok_or("no fields")?;
        assert_eq!(
            (got.user_header().ny, got.payload().len(), got.payload()[99]),
            (7, 100, 99.0)
        );

        let control = control_service(node.service_builder(&names.control.as_str().try_into()?))
            .open_or_create_with_attributes(&attrs)?;
        let server = control.server_builder().create()?;
        let client = control_service(node.service_builder(&names.control.as_str().try_into()?))
            .open_with_attributes(&client_requirements()?)?
            .client_builder()
            .create()?;
        let pending = client.send_copy(ControlRequest::new(5, Command::Pause))?;
        let request = server.receive()?.ok_or("no request")?;
        assert_eq!(request.id, 5);
        request.send_copy(ControlReply {
            message: Text::new("paused"),
            ..ControlReply::default()
        })?;
        let reply = pending.receive()?.ok_or("no reply")?;
        assert_eq!(reply.message.as_str(), "paused");

        let notify = notify_service(node.service_builder(&names.notify.as_str().try_into()?))
            .open_or_create_with_attributes(&attrs)?;
        let notifier = notify.notifier_builder().create()?;
        let listener = notify_service(node.service_builder(&names.notify.as_str().try_into()?))
            .open_with_attributes(&client_requirements()?)?
            .listener_builder()
            .create()?;
        notifier.notify_with_custom_event_id(EventId::new(Stream::Fields as usize))?;
        let mut ids = Vec::new();
        listener.try_wait(|a| ids.push(Stream::from_id(a.id.as_value())))?;
        assert_eq!(ids, vec![Some(Stream::Fields)]);
        Ok(())
    }
}
