//! The sweep's view of its daemons: each run's newest status frame over iceoryx2, as `lsc`
//! reads it.

use crate::service::live::daemon_node;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use lsc_shared::protocol::{ServiceNames, StatusFrame, client_requirements, status_service};
use std::collections::HashMap;

/// Status subscribers of the sweep's runs, opened when their daemons have created them.
pub struct StatusWatch {
    node: Option<Node<ipc::Service>>,
    subscribers: HashMap<String, Subscriber<ipc::Service, StatusFrame, ()>>,
    latest: HashMap<String, StatusFrame>,
}

impl StatusWatch {
    /// A watch with a node of its own (none if iceoryx2 cannot be used: then no live status,
    /// and the sweep still runs).
    pub fn new() -> Self {
        Self {
            node: daemon_node(&format!("sweep-{}", std::process::id())).ok(),
            subscribers: HashMap::new(),
            latest: HashMap::new(),
        }
    }

    /// The newest status of daemon `name` (the last one seen if none arrived since).
    pub fn status(&mut self, name: &str) -> Option<StatusFrame> {
        if !self.subscribers.contains_key(name)
            && let Some(sub) = self.open(name)
        {
            self.subscribers.insert(name.to_string(), sub);
        }
        if let Some(sub) = self.subscribers.get(name) {
            while let Ok(Some(s)) = sub.receive() {
                if s.header.check().is_ok() {
                    self.latest.insert(name.to_string(), *s);
                }
            }
        }
        self.latest.get(name).copied()
    }

    /// Forget daemon `name` (its run ended; a later attempt opens afresh).
    pub fn forget(&mut self, name: &str) {
        self.subscribers.remove(name);
        self.latest.remove(name);
    }

    fn open(&self, name: &str) -> Option<Subscriber<ipc::Service, StatusFrame, ()>> {
        let node = self.node.as_ref()?;
        let names = ServiceNames::new(name).ok()?;
        let service_name: ServiceName = names.status.as_str().try_into().ok()?;
        let factory = status_service(node.service_builder(&service_name))
            .open_with_attributes(&client_requirements().ok()?)
            .ok()?;
        factory.subscriber_builder().create().ok()
    }
}
