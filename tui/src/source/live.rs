//! The live source: one daemon's services over iceoryx2, reconnecting when the daemon comes back.
//!
//! Frames are drained after each notification (and at least every poll interval, since
//! notifications, like samples, may be lost); status and fields are "latest wins", events are
//! passed on in sequence order. The daemon counts as gone when its status publisher disappears
//! (it exited, or it died and its node was cleaned up) or its process no longer exists.

use super::{Source, SourceCommand, Update};
use crate::bus_client::{Client, Connection};
use lsc_shared::fields::FieldsFrame;
use std::time::{Duration, Instant};

/// How often the liveness of the daemon is checked, and a lost one looked for.
const LIVENESS_INTERVAL: Duration = Duration::from_secs(1);
/// How long to wait for the daemon's answer to a control request.
pub const CONTROL_TIMEOUT: Duration = Duration::from_secs(5);

/// A live daemon.
pub struct LiveSource {
    client: Client,
    name: String,
    connection: Option<Connection>,
    next_check: Instant,
    last_event_seq: u64,
    pid: u32,
    complained: bool,
}

impl LiveSource {
    /// The source for daemon `name` (connects on the first poll).
    pub fn new(name: &str) -> Result<Self, String> {
        Ok(Self {
            client: Client::new().map_err(|e| e.message)?,
            name: name.to_string(),
            connection: None,
            next_check: Instant::now(),
            last_event_seq: 0,
            pid: 0,
            complained: false,
        })
    }

    fn try_connect(&mut self) -> Option<Update> {
        self.client.clean_up_dead();
        let c = self.client.connect(&self.name).ok()?;
        if !c.has_publisher() {
            return None;
        }
        let reason = match &c.refused {
            None => format!("connected to daemon {}", self.name),
            Some(too_many) => format!("connected to daemon {} ({too_many})", self.name),
        };
        self.connection = Some(c);
        self.last_event_seq = 0;
        self.pid = 0;
        Some(Update::Link { up: true, reason })
    }

    fn lost(&mut self, reason: String) -> Update {
        self.connection = None;
        self.client.clean_up_dead();
        Update::Link { up: false, reason }
    }

    fn alive(&self, c: &Connection) -> Result<(), String> {
        if !c.has_publisher() {
            return Err(format!("daemon {} went away", self.name));
        }
        if self.pid != 0 && !process_exists(self.pid) {
            return Err(format!("daemon {} (pid {}) died", self.name, self.pid));
        }
        Ok(())
    }

    fn drain(&mut self, c: &Connection, out: &mut Vec<Update>) {
        if let Some(s) = c.latest_status() {
            match s.header.check() {
                Ok(()) => {
                    self.pid = s.pid;
                    out.push(Update::Status(Box::new(s)));
                }
                Err(e) => self.complain(out, e.to_string()),
            }
        }
        if let Some(sub) = &c.fields {
            let mut last = None;
            while let Ok(Some(s)) = sub.receive() {
                last = Some((*s.user_header(), s.payload().to_vec()));
            }
            if let Some((h, data)) = last {
                match FieldsFrame::new(h, data) {
                    Ok(f) => out.push(Update::Fields(Box::new(f))),
                    Err(e) => self.complain(out, format!("fields: {e}")),
                }
            }
        }
        if let Some(sub) = &c.particles {
            let mut last = None;
            while let Ok(Some(s)) = sub.receive() {
                last = Some(*s.user_header());
            }
            if let Some(h) = last {
                out.push(Update::Particles(h));
            }
        }
        if let Some(sub) = &c.events {
            let mut events = Vec::new();
            while let Ok(Some(e)) = sub.receive() {
                events.push(*e);
            }
            events.sort_by_key(|e| e.header.seq);
            for e in events {
                if e.header.seq > self.last_event_seq && e.header.check().is_ok() {
                    self.last_event_seq = e.header.seq;
                    out.push(Update::Event(e));
                }
            }
        }
    }

    fn complain(&mut self, out: &mut Vec<Update>, message: String) {
        if !self.complained {
            self.complained = true;
            out.push(Update::Note(format!("daemon {}: {message}", self.name)));
        }
    }
}

/// True when process `pid` exists and is not a zombie (Linux `/proc`).
pub fn process_exists(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        // The state follows the command name in parentheses: "pid (comm) S ...".
        Ok(stat) => stat
            .rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().next())
            .is_some_and(|state| state != "Z" && state != "X"),
        Err(_) => false,
    }
}

impl Source for LiveSource {
    fn poll(&mut self, timeout: Duration) -> Vec<Update> {
        let mut out = Vec::new();
        let now = Instant::now();
        if self.connection.is_none() {
            if now >= self.next_check {
                self.next_check = now + LIVENESS_INTERVAL;
                if let Some(u) = self.try_connect() {
                    out.push(u);
                }
            }
            if self.connection.is_none() {
                std::thread::sleep(timeout);
                return out;
            }
        }
        let Some(c) = self.connection.take() else {
            return out;
        };
        match &c.notify {
            Some(l) => {
                let _ = l.timed_wait(|_| {}, timeout);
            }
            None => std::thread::sleep(timeout),
        }
        self.drain(&c, &mut out);
        let mut c = Some(c);
        if Instant::now() >= self.next_check {
            self.next_check = Instant::now() + LIVENESS_INTERVAL;
            self.client.clean_up_dead();
            if let Some(conn) = &c
                && let Err(reason) = self.alive(conn)
            {
                c = None;
                out.push(self.lost(reason));
            } else if c.as_ref().is_some_and(|conn| {
                conn.fields.is_none() || conn.events.is_none() || !conn.has_control()
            }) {
                // The daemon creates its services one after the other: pick up the late ones.
                if let Ok(fresh) = self.client.connect(&self.name) {
                    c = Some(fresh);
                }
            }
        }
        self.connection = c;
        out
    }

    fn command(&mut self, command: SourceCommand) -> Vec<Update> {
        let SourceCommand::Control(request) = command else {
            return Vec::new();
        };
        let outcome = match &self.connection {
            Some(c) => c.control(request, CONTROL_TIMEOUT).map_err(|e| e.message),
            None => Err(format!("not connected to daemon {}", self.name)),
        };
        vec![Update::Reply { request, outcome }]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn this_process_exists_and_a_free_pid_does_not() {
        assert!(process_exists(std::process::id()));
        assert!(!process_exists(u32::MAX - 1));
    }
}
