//! The long-running daemon: one simulation thread (with its rayon pool) owns the state and takes
//! requests between steps; a tokio runtime on the main thread hosts the control server, the MCAP
//! recorder (fed through a bounded queue) and signal handling.

pub mod checkpoint;
pub mod frames;
pub mod live;
pub mod recorder;
pub mod runner;
pub mod state_files;
pub mod vtk_output;

pub use checkpoint::{Checkpoint, Rates, segment_path};
pub use recorder::{DEFAULT_FLUSH_EVERY, Record, Recorder, RecordingInfo};
pub use runner::{Inbox, RunFiles, RunOutcome, Runner};

use crate::error::CommandError;
use iceoryx2::prelude::*;
use live::{LivePorts, OpenError, daemon_node};
use lsc_shared::protocol::{
    ControlReply, ReplyCode, ServiceNames, Text, client_requirements, control_service,
};
use std::time::Duration;

/// How often the control server looks for requests: a request waits at most this long (nothing
/// a person at `lsc` notices). Each look wakes a thread that, on a machine with as many cores as
/// simulation threads, takes a core from a worker the others then wait for at their join: at
/// 5 ms the daemon ran the demo at 0.87–0.94 of the headless rate on 2 cores, at 20 ms at
/// 0.98–1.14 (`lscd bench --daemon`, three runs each).
const CONTROL_POLL: Duration = Duration::from_millis(20);
/// How long a request may wait for the simulation thread.
const CONTROL_TIMEOUT: Duration = Duration::from_secs(30);
/// Messages queued for the recorder before the simulation thread waits (snapshots are dropped
/// instead).
const RECORDER_QUEUE: usize = 256;

/// What `serve` needs besides the runner.
pub struct ServeOptions {
    /// Worker threads (None: all cores).
    pub threads: Option<usize>,
    /// Serve the live services and control (false: headless).
    pub services: bool,
    /// Record to this file.
    pub record: Option<(std::path::PathBuf, RecordingInfo)>,
    /// Flush interval of the recording.
    pub flush_every: Duration,
    /// Permission bits of the recording (`--file-mode`).
    pub file_mode: u32,
}

/// Run `runner` as a daemon until it stops; returns how the run ended.
pub fn serve(
    mut runner: Runner,
    inbox: std::sync::mpsc::Sender<Inbox>,
    options: ServeOptions,
) -> Result<RunOutcome, CommandError> {
    ServiceNames::new(&runner.daemon).map_err(|e| CommandError::BadInput(e.to_string()))?;
    let daemon = runner.daemon.clone();
    let pool = lsc_engine::physics::parallel::thread_pool(options.threads)
        .map_err(CommandError::Failed)?;
    // The simulation thread opens the live ports (they are not Send), reports, then waits for
    // its recorder queue and runs.
    let (opened_tx, opened_rx) = std::sync::mpsc::sync_channel::<Result<(), OpenError>>(1);
    let (go_tx, go_rx) =
        std::sync::mpsc::sync_channel::<Option<tokio::sync::mpsc::Sender<Record>>>(1);
    let (done_tx, done_rx) = tokio::sync::oneshot::channel::<()>();
    let services = options.services;
    let thread_daemon = daemon.clone();
    let sim_thread = std::thread::Builder::new()
        .name("lscd-sim".to_string())
        .spawn(move || {
            // Everything runs inside the pool, the live ports too (they stay on this thread).
            pool.install(move || {
                let mut live = None;
                if services {
                    match LivePorts::open(&thread_daemon) {
                        Ok(ports) => live = Some(ports),
                        Err(e) => {
                            let _ = opened_tx.send(Err(e));
                            return None;
                        }
                    }
                }
                let _ = opened_tx.send(Ok(()));
                let Ok(recorder) = go_rx.recv() else {
                    return None;
                };
                runner.recorder = recorder;
                let outcome = runner.run(live);
                let _ = done_tx.send(());
                Some(outcome)
            })
        })
        .map_err(|e| CommandError::Failed(format!("cannot start the simulation thread: {e}")))?;
    match opened_rx.recv() {
        Ok(Ok(())) => {}
        Ok(Err(OpenError::NameTaken(m))) => {
            let _ = sim_thread.join();
            return Err(CommandError::BadInput(m));
        }
        Ok(Err(OpenError::Other(m))) => {
            let _ = sim_thread.join();
            return Err(CommandError::Failed(m));
        }
        Ok(Err(OpenError::Bus(e))) => {
            let _ = sim_thread.join();
            return Err(e.into());
        }
        Err(_) => {
            return Err(CommandError::Failed(
                "the simulation thread ended early".into(),
            ));
        }
    }
    // Only now that the name is ours: create the recording (never over an existing file).
    let recorder = match &options.record {
        None => None,
        Some((path, info)) => match Recorder::create(path, info, options.file_mode) {
            Ok(r) => Some(r),
            Err(m) => {
                drop(go_tx);
                let _ = sim_thread.join();
                return Err(CommandError::BadInput(m));
            }
        },
    };
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| CommandError::Failed(format!("cannot start the runtime: {e}")))?;
    let local = tokio::task::LocalSet::new();
    let result = local.block_on(&runtime, async move {
        let mut recorder_task = None;
        let mut queue = None;
        if let Some(rec) = recorder {
            let (tx, rx) = tokio::sync::mpsc::channel(RECORDER_QUEUE);
            queue = Some(tx);
            recorder_task = Some(tokio::task::spawn_local(record(
                rec,
                rx,
                options.flush_every,
                inbox.clone(),
            )));
        }
        if go_tx.send(queue).is_err() {
            return Err(CommandError::Failed(
                "the simulation thread ended early".into(),
            ));
        }
        let control_task =
            services.then(|| tokio::task::spawn_local(control(daemon, inbox.clone())));
        signals(inbox, done_rx).await;
        if let Some(t) = control_task {
            t.abort();
        }
        let mut recording_failed = None;
        if let Some(t) = recorder_task {
            match t.await {
                Ok(Ok((path, messages))) => {
                    tracing::info!(
                        "recording closed: {messages} messages in {}",
                        path.display()
                    )
                }
                Ok(Err(e)) => {
                    tracing::error!("{e}");
                    recording_failed = Some(e);
                }
                Err(e) => {
                    tracing::error!("recorder: {e}");
                    recording_failed = Some(format!("recorder: {e}"));
                }
            }
        }
        Ok(recording_failed)
    });
    let outcome = sim_thread
        .join()
        .map_err(|_| CommandError::Failed("the simulation thread panicked".into()))?;
    let recording_failed = result?;
    let mut outcome =
        outcome.ok_or_else(|| CommandError::Failed("the simulation thread ended early".into()))?;
    outcome.failed_writes.extend(recording_failed);
    Ok(outcome)
}

/// Forward SIGINT/SIGTERM to the simulation thread until it is done.
async fn signals(
    inbox: std::sync::mpsc::Sender<Inbox>,
    mut done: tokio::sync::oneshot::Receiver<()>,
) {
    use tokio::signal::unix::{SignalKind, signal};
    let (Ok(mut int), Ok(mut term)) = (
        signal(SignalKind::interrupt()),
        signal(SignalKind::terminate()),
    ) else {
        tracing::warn!("cannot install signal handlers; stop the daemon with `lsc ctl NAME stop`");
        let _ = done.await;
        return;
    };
    loop {
        let name = tokio::select! {
            _ = &mut done => return,
            _ = int.recv() => "SIGINT",
            _ = term.recv() => "SIGTERM",
        };
        tracing::info!("{name}: finishing the step, closing the recording, writing a checkpoint");
        let _ = inbox.send(Inbox::Signal(name));
    }
}

/// Answer control requests: each goes to the simulation thread, which replies between steps.
async fn control(daemon: String, inbox: std::sync::mpsc::Sender<Inbox>) {
    let serve = || -> Result<_, String> {
        let names = ServiceNames::new(&daemon).map_err(|e| e.to_string())?;
        let node = daemon_node(&format!("{daemon}/control")).map_err(|e| e.to_string())?;
        let attrs = client_requirements().map_err(|e| e.to_string())?;
        let name: ServiceName = names
            .control
            .as_str()
            .try_into()
            .map_err(|e| format!("{e:?}"))?;
        let server = control_service(node.service_builder(&name))
            .open_or_create_with_attributes(&attrs)
            .map_err(|e| format!("cannot open the control service: {e:?}"))?
            .server_builder()
            .create()
            .map_err(|e| format!("cannot serve control requests: {e:?}"))?;
        Ok((node, server))
    };
    let (_node, server) = match serve() {
        Ok(s) => s,
        Err(e) => {
            let _ = inbox.send(Inbox::Failure(format!(
                "{e}; control requests are not served"
            )));
            return;
        }
    };
    let mut tick = tokio::time::interval(CONTROL_POLL);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    loop {
        tick.tick().await;
        while let Ok(Some(active)) = server.receive() {
            let request = *active.payload();
            let (tx, rx) = tokio::sync::oneshot::channel();
            let reply = if inbox.send(Inbox::Control(request, tx)).is_err() {
                failed(request.id, "the daemon is shutting down")
            } else {
                match tokio::time::timeout(CONTROL_TIMEOUT, rx).await {
                    Ok(Ok(reply)) => reply,
                    _ => failed(request.id, "the simulation thread did not answer in time"),
                }
            };
            let _ = active.send_copy(reply);
        }
    }
}

fn failed(id: u64, message: &str) -> ControlReply {
    let mut r = ControlReply {
        code: ReplyCode::Failed.code(),
        message: Text::new(message),
        ..ControlReply::default()
    };
    r.header.seq = id;
    r
}

/// The recorder task: write what arrives, flush every `flush_every`, finish when the queue
/// closes. A write error is reported as a failure (a warning event at level ERROR) and ends the recording (the complete
/// chunks stay readable); the run goes on.
async fn record(
    mut rec: Recorder,
    mut rx: tokio::sync::mpsc::Receiver<Record>,
    flush_every: Duration,
    inbox: std::sync::mpsc::Sender<Inbox>,
) -> Result<(std::path::PathBuf, u64), String> {
    let mut tick = tokio::time::interval(flush_every);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let path = rec.path().to_path_buf();
    loop {
        let result = tokio::select! {
            msg = rx.recv() => match msg {
                Some(m) => rec.write(&m),
                None => break,
            },
            _ = tick.tick() => rec.flush(),
        };
        if let Err(e) = result {
            let _ = inbox.send(Inbox::Failure(format!("{e}; recording stopped")));
            return Err(e);
        }
    }
    let messages = rec.finish()?;
    Ok((path, messages))
}
