//! docs/protocol.md against the Rust types and services: every type table (type name, size,
//! alignment, each field's offset and size), every code table and every service row (payload
//! and header types, each setting, the attribute) must say what the code does, so a change to
//! either shows up here.

use iceoryx2::prelude::*;
use lsc_shared::fields::CATALOGUE;
use lsc_shared::limits::{RunNow, Setting};
use lsc_shared::protocol::layout::{TypeLayout, layouts};
use lsc_shared::protocol::{
    Command, EventKind, MAX_STEP_REQUEST, PROTOCOL_ATTRIBUTE, PROTOCOL_VERSION, ReplyCode,
    RunState, ServiceNames, StatusFrame, Stream, attribute, client_requirements, control_service,
    events_service, fields_service, grains_service, notify_service, particles_service,
    status_service,
};
use std::collections::BTreeMap;

fn document() -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/protocol.md");
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The lines of the section headed `### {title}`, up to the next heading.
fn section<'a>(doc: &'a str, title: &str) -> Vec<&'a str> {
    under(doc, &format!("### {title}"))
}

/// The lines under the heading line `heading` (with its `#`s), up to the next heading.
fn under<'a>(doc: &'a str, heading: &str) -> Vec<&'a str> {
    let mut lines = doc.lines().skip_while(|l| l.trim() != heading);
    assert!(
        lines.next().is_some(),
        "docs/protocol.md has no section {heading:?}"
    );
    lines.take_while(|l| !l.starts_with('#')).collect()
}

/// The cells of the table rows of `lines` (without the header and rule rows).
fn rows(lines: &[&str]) -> Vec<Vec<String>> {
    lines
        .iter()
        .filter(|l| l.starts_with('|'))
        .skip(2)
        .map(|l| {
            l.trim()
                .trim_matches('|')
                .split('|')
                .map(|c| c.trim().replace('`', ""))
                .collect()
        })
        .collect()
}

fn documented_layout(doc: &str, name: &'static str) -> TypeLayout {
    let lines = section(doc, name);
    let summary = lines
        .iter()
        .find(|l| l.starts_with("type name"))
        .unwrap_or_else(|| panic!("{name}: no \"type name …, size …, alignment …\" line"));
    let words: Vec<&str> = summary
        .split([' ', ',', '`'])
        .filter(|w| !w.is_empty())
        .collect();
    let number = |key: &str| -> usize {
        let i = words.iter().position(|w| *w == key);
        i.and_then(|i| words.get(i + 1))
            .and_then(|w| w.parse().ok())
            .unwrap_or_else(|| panic!("{name}: no {key} in {summary:?}"))
    };
    let type_name = words.get(2).copied().unwrap_or("");
    let fields = rows(&lines)
        .into_iter()
        .map(|r| {
            let n = |i: usize| -> usize {
                r[i].parse()
                    .unwrap_or_else(|_| panic!("{name}: bad row {r:?}"))
            };
            let field: &'static str = Box::leak(r[2].clone().into_boxed_str());
            (field, n(0), n(1))
        })
        .collect();
    TypeLayout {
        name,
        type_name: Box::leak(type_name.to_string().into_boxed_str()),
        size: number("size"),
        alignment: number("alignment"),
        fields,
    }
}

#[test]
fn every_type_table_is_the_rust_layout() {
    let doc = document();
    for layout in layouts() {
        assert_eq!(
            documented_layout(&doc, layout.name),
            layout,
            "docs/protocol.md, section {}: update the table to the Rust type",
            layout.name
        );
    }
}

fn check_codes(doc: &str, title: &str, names: &[&str]) {
    let documented: Vec<(usize, String)> = rows(&section(doc, title))
        .into_iter()
        .map(|r| (r[0].parse().unwrap_or(usize::MAX), r[1].clone()))
        .collect();
    let expected: Vec<(usize, String)> = names
        .iter()
        .enumerate()
        .map(|(i, n)| (i, n.to_string()))
        .collect();
    assert_eq!(documented, expected, "docs/protocol.md, section {title}");
}

#[test]
fn every_code_table_is_the_rust_enum() {
    let doc = document();
    check_codes(&doc, "RunState codes", &RunState::ALL.map(RunState::name));
    check_codes(
        &doc,
        "EventKind codes",
        &EventKind::ALL.map(EventKind::name),
    );
    check_codes(&doc, "Command codes", &Command::ALL.map(Command::name));
    check_codes(
        &doc,
        "ReplyCode codes",
        &ReplyCode::ALL.map(ReplyCode::name),
    );
    let steady = [0, 1, 2].map(|code| {
        StatusFrame {
            steady_state: code,
            ..StatusFrame::default()
        }
        .steady_state_name()
    });
    check_codes(&doc, "SteadyState codes", &steady);
    assert_ne!(
        StatusFrame {
            steady_state: 3,
            ..StatusFrame::default()
        }
        .steady_state_name(),
        "",
        "an unknown verdict has a name"
    );
}

#[test]
fn the_fields_catalogue_table_is_the_catalogue() {
    let doc = document();
    let documented = rows(&section(&doc, "Fields catalogue"));
    let expected: Vec<Vec<String>> = CATALOGUE
        .iter()
        .enumerate()
        .map(|(i, e)| {
            vec![
                i.to_string(),
                e.name.to_string(),
                e.label.to_string(),
                e.unit.to_string(),
                e.shape.name().to_string(),
                e.meaning.to_string(),
            ]
        })
        .collect();
    assert_eq!(
        documented, expected,
        "docs/protocol.md, section Fields catalogue: update it to lsc_shared::fields::CATALOGUE"
    );
}

/// The setting a row of the commands table sets: by the command, and for `set publish-rate` by
/// the stream id that opens its count cell.
fn setting_of(command: Command, count: &str) -> Option<Setting> {
    let stream = || {
        let id: usize = count.split(' ').next()?.parse().ok()?;
        Stream::from_id(id)
    };
    Some(match command {
        Command::SetWallVelocity => Setting::WallVelocity,
        Command::SetAveragingFrom => Setting::AveragingFrom,
        Command::SetEndTime => Setting::EndTime,
        Command::SetCheckpointEvery => Setting::CheckpointEvery,
        Command::SetRecordParticlesRate => Setting::RecordParticlesRate,
        Command::SetRecordFieldsRate => Setting::RecordFieldsRate,
        Command::SetPublishRate => Setting::PublishRate(stream()?),
        _ => return None,
    })
}

#[test]
fn the_commands_table_has_every_command_with_the_ranges_the_daemon_enforces() {
    let doc = document();
    let table = rows(&under(&doc, "## Control"));
    let mut seen = Vec::new();
    let mut streams = Vec::new();
    for r in &table {
        let code: u32 = r[0].parse().unwrap_or(u32::MAX);
        let command = Command::from_code(code)
            .unwrap_or_else(|| panic!("docs/protocol.md, Control: no command code {code}"));
        assert_eq!(r[1], command.name(), "Control, code {code}");
        let (count, allowed) = (&r[3], &r[4]);
        match (command, setting_of(command, count)) {
            (Command::Step, _) => {
                assert_eq!(
                    *allowed,
                    format!("1 to {MAX_STEP_REQUEST}"),
                    "Control, step"
                )
            }
            (Command::SetPublishRate, None) => {
                panic!("Control, set publish-rate: count {count:?} names no stream")
            }
            (_, Some(setting)) => {
                assert_eq!(
                    *allowed,
                    setting.allowed(RunNow::UNKNOWN),
                    "Control, {}: the range of lsc_shared::limits",
                    setting.name()
                );
                assert!(
                    r[2].ends_with(setting.unit()),
                    "Control, {}: unit",
                    setting.name()
                );
                if let Setting::PublishRate(s) = setting {
                    assert_eq!(*count, format!("{} ({})", s as usize, s.name()));
                    streams.push(s);
                }
            }
            (_, None) => assert_eq!(allowed, "—", "Control, {}: no value", command.name()),
        }
        if seen.last() != Some(&command) {
            seen.push(command);
        }
    }
    assert_eq!(
        seen,
        Command::ALL.to_vec(),
        "Control: every command, in code order"
    );
    // The streams the daemon sets a publish rate of (events are not rate-limited, grains go
    // with the particles).
    assert_eq!(
        streams,
        vec![Stream::Status, Stream::Fields, Stream::Particles]
    );
}

#[test]
fn the_event_values_table_has_every_kind() {
    let doc = document();
    let kinds: Vec<(usize, String)> = rows(&under(&doc, "## Event values"))
        .into_iter()
        .map(|r| (r[0].parse().unwrap_or(usize::MAX), r[1].clone()))
        .collect();
    let expected: Vec<(usize, String)> = EventKind::ALL
        .iter()
        .enumerate()
        .map(|(i, k)| (i, k.name().to_string()))
        .collect();
    assert_eq!(kinds, expected, "docs/protocol.md, Event values");
}

/// The settings of a service by the names the table uses.
type Settings = BTreeMap<String, String>;

/// A row of the "Services" table: pattern, payload type, header type, settings.
type ServiceRow = (String, String, String, Settings);

/// The service rows of the "Services" table by service name (with N).
fn service_rows(doc: &str) -> BTreeMap<String, ServiceRow> {
    rows(&under(doc, "## Services"))
        .into_iter()
        .map(|r| {
            let settings = r[4]
                .split(',')
                .filter_map(|kv| {
                    let (k, v) = kv.trim().split_once(' ')?;
                    Some((k.to_string(), v.to_string()))
                })
                .collect();
            (
                r[0].clone(),
                (r[1].clone(), r[2].clone(), r[3].clone(), settings),
            )
        })
        .collect()
}

fn type_name(
    detail: &iceoryx2::service::static_config::message_type_details::TypeDetail,
) -> String {
    let name = detail.type_name().to_string();
    if detail.variant()
        == iceoryx2::service::static_config::message_type_details::TypeVariant::Dynamic
    {
        format!("[{name}]")
    } else {
        name
    }
}

fn settings<const N: usize>(pairs: [(&str, String); N]) -> Settings {
    pairs.into_iter().map(|(k, v)| (k.to_string(), v)).collect()
}

#[test]
fn every_service_row_is_what_the_daemon_creates() -> Result<(), Box<dyn std::error::Error>> {
    let doc = document();
    assert!(
        doc.contains(&format!("`{PROTOCOL_ATTRIBUTE}` = `{PROTOCOL_VERSION}`")),
        "docs/protocol.md: the attribute {PROTOCOL_ATTRIBUTE} = {PROTOCOL_VERSION}"
    );
    let documented = service_rows(&doc);
    let node = NodeBuilder::new()
        .config(lsc_shared::bus::bus()?.config())
        .create::<local::Service>()?;
    let daemon = format!("protocol-doc-{}", std::process::id());
    let names = ServiceNames::new(&daemon)?;
    let attrs = client_requirements()?;
    let service =
        |n: &str| -> Result<ServiceName, Box<dyn std::error::Error>> { Ok(n.try_into()?) };
    let mut actual: BTreeMap<String, ServiceRow> = BTreeMap::new();
    let mut pubsub =
        |stream: &str,
         config: &iceoryx2::service::static_config::publish_subscribe::StaticConfig,
         attributes: &AttributeSet| {
            assert_eq!(
                attribute(attributes, PROTOCOL_ATTRIBUTE),
                Some(PROTOCOL_VERSION.to_string())
            );
            let details = config.message_type_details();
            actual.insert(
                format!("lsc/N/{stream}"),
                (
                    "publish-subscribe".to_string(),
                    type_name(&details.payload),
                    type_name(&details.user_header),
                    settings([
                        ("max_publishers", config.max_publishers().to_string()),
                        ("max_subscribers", config.max_subscribers().to_string()),
                        ("max_nodes", config.max_nodes().to_string()),
                        ("history_size", config.history_size().to_string()),
                        (
                            "subscriber_max_buffer_size",
                            config.subscriber_max_buffer_size().to_string(),
                        ),
                        ("safe_overflow", config.has_safe_overflow().to_string()),
                    ]),
                ),
            );
        };
    let status = status_service(node.service_builder(&service(&names.status)?))
        .open_or_create_with_attributes(&attrs)?;
    pubsub("status", status.static_config(), status.attributes());
    let fields = fields_service(node.service_builder(&service(&names.fields)?))
        .open_or_create_with_attributes(&attrs)?;
    pubsub("fields", fields.static_config(), fields.attributes());
    let particles = particles_service(node.service_builder(&service(&names.particles)?))
        .open_or_create_with_attributes(&attrs)?;
    pubsub(
        "particles",
        particles.static_config(),
        particles.attributes(),
    );
    let grains = grains_service(node.service_builder(&service(&names.grains)?))
        .open_or_create_with_attributes(&attrs)?;
    pubsub("grains", grains.static_config(), grains.attributes());
    let events = events_service(node.service_builder(&service(&names.events)?))
        .open_or_create_with_attributes(&attrs)?;
    pubsub("events", events.static_config(), events.attributes());
    let control = control_service(node.service_builder(&service(&names.control)?))
        .open_or_create_with_attributes(&attrs)?;
    let c = control.static_config();
    let (request, reply) = (
        c.request_message_type_details(),
        c.response_message_type_details(),
    );
    assert_eq!(type_name(&request.user_header), "()");
    assert_eq!(type_name(&reply.user_header), "()");
    actual.insert(
        "lsc/N/control".to_string(),
        (
            "request-response".to_string(),
            format!(
                "{} → {}",
                type_name(&request.payload),
                type_name(&reply.payload)
            ),
            "() both ways".to_string(),
            settings([
                ("max_servers", c.max_servers().to_string()),
                ("max_clients", c.max_clients().to_string()),
                ("max_nodes", c.max_nodes().to_string()),
                (
                    "max_active_requests_per_client",
                    c.max_active_requests_per_client().to_string(),
                ),
                (
                    "max_response_buffer_size",
                    c.max_response_buffer_size().to_string(),
                ),
                (
                    "safe_overflow_for_requests",
                    c.has_safe_overflow_for_requests().to_string(),
                ),
                (
                    "safe_overflow_for_responses",
                    c.has_safe_overflow_for_responses().to_string(),
                ),
            ]),
        ),
    );
    let notify = notify_service(node.service_builder(&service(&names.notify)?))
        .open_or_create_with_attributes(&attrs)?;
    let e = notify.static_config();
    actual.insert(
        "lsc/N/notify".to_string(),
        (
            "event".to_string(),
            "—".to_string(),
            "—".to_string(),
            settings([
                ("max_notifiers", e.max_notifiers().to_string()),
                ("max_listeners", e.max_listeners().to_string()),
                ("max_nodes", e.max_nodes().to_string()),
                ("event_id_max_value", e.event_id_max_value().to_string()),
            ]),
        ),
    );
    // The document says a killed daemon is not announced on notify: no dead-notifier event.
    assert_eq!(e.notifier_dead_event(), None);
    assert!(!doc.contains("dead-notifier event tells"));
    assert_eq!(
        documented, actual,
        "docs/protocol.md, table Services: update it to shared/src/protocol/services.rs"
    );
    Ok(())
}
