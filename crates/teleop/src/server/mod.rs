//! `neuromotor serve`: the session in real time and the page that drives it.
//!
//! Three parts: this module starts and stops the server ([`start`], [`Running`]); `control`
//! is the loop thread that owns the session; `routes` serves the page, the API and the
//! WebSockets ([`message`]: what a client may send, checked where it enters).
//!
//! The control loop runs on a thread of its own at the session's period (25 Hz on the SM²),
//! pacing itself on the wall clock and counting missed deadlines. Clients never block it:
//! operator inputs reach it through a bounded queue that it drains at most
//! [`ServerLimits::inputs_per_tick`] entries a tick, and it publishes each tick's telemetry to a
//! `watch` slot that a slow client simply reads less often. An axum server (tokio) serves the
//! page (HTML, the project's script and the vendored three.js, urdf-loader and uPlot, all
//! compiled into the binary), the arm's description, the finished runs, and one WebSocket per
//! client.
//!
//! Security: the server binds 127.0.0.1 unless told otherwise; any other address needs a
//! token, which every request must present (`?token=` or the `x-neuromotor-token` header).
//! Every WebSocket message is checked — its size (the socket refuses frames over
//! [`ServerLimits::max_message_bytes`]), its rate (a token bucket per client), its type and
//! every field's range — and a bad one is answered with an error message naming the field; one
//! client at a time is the operator, the others watch.

mod control;
pub mod message;
mod routes;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{sync_channel, SyncSender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use serde::Serialize;
use serde_json::json;
use tokio::sync::{oneshot, watch};

use crate::error::{config, Result, TeleopError};
use crate::record::Recording;
use crate::session::{Session, Telemetry};
use crate::task::{TaskResult, SEQUENCE};
use crate::weights::WeightsStore;

pub use message::{parse_message, Bucket, ClientMessage};

/// Limits on what clients may send.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServerLimits {
    /// Largest WebSocket message, bytes.
    pub max_message_bytes: usize,
    /// Sustained messages per second per client.
    pub messages_per_second: f64,
    /// Burst a client may send at once.
    pub burst: f64,
    /// Operator inputs the loop applies in one tick at most (the rest wait for the next).
    pub inputs_per_tick: usize,
    /// Inputs waiting for the loop at most; beyond it a client is told the server is busy.
    pub queue: usize,
}

impl Default for ServerLimits {
    fn default() -> Self {
        ServerLimits {
            max_message_bytes: 4096,
            messages_per_second: 120.0,
            burst: 240.0,
            inputs_per_tick: 32,
            queue: 256,
        }
    }
}

/// Settings of the server.
#[derive(Debug, Clone)]
pub struct ServerConfig {
    /// Address to bind (127.0.0.1:8080 by default).
    pub bind: SocketAddr,
    /// The token every request must present; required for any address but loopback.
    pub token: Option<String>,
    /// Where saved weights and recordings go.
    pub data_dir: PathBuf,
    /// Where the recording is written when the server stops (and by the page's "save
    /// recording"); `None` writes into `data_dir/recordings/` only when asked.
    pub record: Option<PathBuf>,
    /// A weight checkpoint in the recording every this many ticks.
    pub checkpoint_every: u64,
    /// Client limits.
    pub limits: ServerLimits,
}

impl Default for ServerConfig {
    fn default() -> Self {
        ServerConfig {
            bind: SocketAddr::from(([127, 0, 0, 1], 8080)),
            token: None,
            data_dir: PathBuf::from("teleop-data"),
            record: None,
            checkpoint_every: 250,
            limits: ServerLimits::default(),
        }
    }
}

/// The loop's timing and queue counts.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct LoopStats {
    /// Ticks run.
    pub ticks: u64,
    /// Ticks whose work ended after their deadline.
    pub missed: u64,
    /// Largest lateness, ms.
    pub worst_lateness_ms: f64,
    /// RMS of each tick's start delay after its slot began, ms.
    pub jitter_rms_ms: f64,
    /// Largest start delay, ms.
    pub jitter_max_ms: f64,
    /// Largest work time of a tick (inputs, control, plant), ms.
    pub work_max_ms: f64,
    /// Mean work time of a tick, ms.
    pub work_mean_ms: f64,
    /// Inputs applied.
    pub inputs: u64,
    /// Inputs refused by the session (a field out of range for this arm).
    pub refused: u64,
    /// Most inputs applied in one tick.
    pub max_inputs_in_a_tick: u64,
}

/// One tick's frame: the session's telemetry and the loop's stats.
#[derive(Debug, Clone, Copy)]
pub struct Frame {
    /// Telemetry.
    pub telemetry: Telemetry,
    /// Stats.
    pub stats: LoopStats,
    /// Timed runs finished so far.
    pub tasks: usize,
}

/// What the routes ask of the loop thread (it owns the session).
enum Command {
    /// An operator input, with the wall time it arrived.
    Input { input: crate::session::ValidInput, wall_ms: f64 },
    /// Save the weights under a name; the file written.
    Save { name: crate::weights::WeightsName, reply: Reply },
    /// Load the weights saved under a name.
    Load { name: crate::weights::WeightsName, reply: Reply },
    /// Write the recording so far; the file written.
    SaveRecording { reply: Reply },
    /// The present weights.
    Weights { reply: oneshot::Sender<Vec<Vec<f64>>> },
}

/// The loop thread's answer to a request: what was done, or why not.
type Reply = oneshot::Sender<Result<String>>;

/// What the routes and the loop thread share.
struct Shared {
    cfg: ServerConfig,
    weights: WeightsStore,
    tx: SyncSender<Command>,
    frames: watch::Receiver<Frame>,
    tasks: Mutex<Vec<TaskResult>>,
    arm_json: String,
    reach: f64,
    operator: Mutex<Option<u64>>,
    next_client: AtomicU64,
    rejected: AtomicU64,
    failure: Mutex<Option<String>>,
}

/// A running server.
pub struct Running {
    shared: Arc<Shared>,
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
    control: Option<JoinHandle<Result<Recording>>>,
    http: Option<std::thread::JoinHandle<()>>,
    http_stop: Option<oneshot::Sender<()>>,
}

impl std::fmt::Debug for Running {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Running").field("addr", &self.addr).finish()
    }
}

/// Starts the control loop and the server; returns once both run.
///
/// # Errors
/// A non-loopback address without a token; a token that is empty or not printable ASCII; the
/// address cannot be bound; the data directory cannot be made.
pub fn start(session: Session, cfg: ServerConfig) -> Result<Running> {
    check_access(&cfg)?;
    let weights = WeightsStore::new(&cfg.data_dir)?;
    let arm_json = arm_description(&session).to_string();
    let reach = session.arm().reach;
    let (tx, rx) = sync_channel(cfg.limits.queue);
    let mut first = Session::blank_telemetry();
    session.telemetry(&mut first);
    let (frame_tx, frames) =
        watch::channel(Frame { telemetry: first, stats: LoopStats::default(), tasks: 0 });
    let stop = Arc::new(AtomicBool::new(false));
    let shared = Arc::new(Shared {
        cfg: cfg.clone(),
        weights,
        tx,
        frames,
        tasks: Mutex::new(Vec::new()),
        arm_json,
        reach,
        operator: Mutex::new(None),
        next_client: AtomicU64::new(1),
        rejected: AtomicU64::new(0),
        failure: Mutex::new(None),
    });
    let (listener, addr) = bind(&cfg)?;
    let control = {
        let (shared, stop) = (shared.clone(), stop.clone());
        std::thread::Builder::new()
            .name("teleop-control".into())
            .spawn(move || {
                let r = control::run(session, rx, frame_tx, &shared, &stop);
                if let Err(e) = &r {
                    if let Ok(mut f) = shared.failure.lock() {
                        *f = Some(format!("the control loop stopped: {e}"));
                    }
                }
                r
            })
            .map_err(|e| TeleopError::Io { path: "control thread".into(), source: e })?
    };
    let (http_stop, stopped) = oneshot::channel::<()>();
    let http = serve_http(listener, routes::router(shared.clone()), stopped)?;
    Ok(Running {
        shared,
        addr,
        stop,
        control: Some(control),
        http: Some(http),
        http_stop: Some(http_stop),
    })
}

/// Who may connect: any address but loopback needs a token, and a token is 8 or more
/// printable ASCII characters.
fn check_access(cfg: &ServerConfig) -> Result<()> {
    if !cfg.bind.ip().is_loopback() && cfg.token.is_none() {
        return Err(config(
            "bind",
            format!("{} is not a loopback address: serving it needs --token", cfg.bind),
        ));
    }
    if let Some(t) = &cfg.token {
        if t.len() < 8 || !t.bytes().all(|b| b.is_ascii_graphic()) {
            return Err(config("token", "needs at least 8 printable ASCII characters, no spaces"));
        }
    }
    Ok(())
}

/// The listening socket (non-blocking, for tokio) and the address it got.
fn bind(cfg: &ServerConfig) -> Result<(std::net::TcpListener, SocketAddr)> {
    let io = |e| TeleopError::Io { path: cfg.bind.to_string(), source: e };
    let listener = std::net::TcpListener::bind(cfg.bind).map_err(io)?;
    listener.set_nonblocking(true).map_err(io)?;
    let addr = listener.local_addr().map_err(io)?;
    Ok((listener, addr))
}

/// The HTTP server on a thread of its own (a two-worker tokio runtime), until `stopped`.
fn serve_http(
    listener: std::net::TcpListener,
    app: axum::Router,
    stopped: oneshot::Receiver<()>,
) -> Result<JoinHandle<()>> {
    std::thread::Builder::new()
        .name("teleop-http".into())
        .spawn(move || {
            let rt = tokio::runtime::Builder::new_multi_thread()
                .worker_threads(2)
                .enable_all()
                .build()
                .expect("a tokio runtime");
            rt.block_on(async move {
                let listener =
                    tokio::net::TcpListener::from_std(listener).expect("a tokio listener");
                let _ = axum::serve(listener, app)
                    .with_graceful_shutdown(async {
                        let _ = stopped.await;
                    })
                    .await;
            });
        })
        .map_err(|e| TeleopError::Io { path: "http thread".into(), source: e })
}

impl Running {
    /// The address served.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The page's address (with the token, if one is set).
    pub fn url(&self) -> String {
        match &self.shared.cfg.token {
            Some(t) => format!("http://{}/?token={t}", self.addr),
            None => format!("http://{}/", self.addr),
        }
    }

    /// The latest frame.
    pub fn frame(&self) -> Frame {
        *self.shared.frames.borrow()
    }

    /// Messages refused by the client checks (size, rate, type, range, role).
    pub fn rejected(&self) -> u64 {
        self.shared.rejected.load(Ordering::Relaxed)
    }

    /// The networks' present weights (asked of the control loop; blocks until it answers, so
    /// not for async code).
    ///
    /// # Errors
    /// The loop has stopped.
    pub fn weights(&self) -> Result<Vec<Vec<f64>>> {
        let (reply, rx) = oneshot::channel();
        self.shared
            .tx
            .send(Command::Weights { reply })
            .map_err(|_| config("server", "the control loop has stopped"))?;
        rx.blocking_recv().map_err(|_| config("server", "the control loop has stopped"))
    }

    /// Finished runs so far.
    pub fn tasks(&self) -> Vec<TaskResult> {
        self.shared.tasks.lock().map(|t| t.clone()).unwrap_or_default()
    }

    /// Blocks until the process is interrupted (Ctrl-C), `duration` has passed, or the control
    /// loop has stopped by itself ([`Running::failure`]).
    pub fn wait(&self, duration: Option<Duration>) {
        let Ok(rt) = tokio::runtime::Builder::new_current_thread().enable_all().build() else {
            return;
        };
        rt.block_on(async {
            let end = duration.map(|d| tokio::time::Instant::now() + d);
            let failed = async {
                loop {
                    if self.failure().is_some()
                        || end.is_some_and(|e| tokio::time::Instant::now() >= e)
                    {
                        return;
                    }
                    tokio::time::sleep(Duration::from_millis(100)).await;
                }
            };
            tokio::select! {
                _ = tokio::signal::ctrl_c() => {}
                _ = failed => {}
            }
        });
    }

    /// Why the control loop stopped, if it stopped by itself (the plant or controller failed).
    pub fn failure(&self) -> Option<String> {
        self.shared.failure.lock().ok().and_then(|f| f.clone())
    }

    /// Stops the server and the loop; writes the recording where [`ServerConfig::record`]
    /// says, and returns it.
    ///
    /// # Errors
    /// The loop failed; the recording cannot be written.
    pub fn shutdown(mut self) -> Result<Recording> {
        self.stop.store(true, Ordering::SeqCst);
        if let Some(s) = self.http_stop.take() {
            let _ = s.send(());
        }
        if let Some(h) = self.http.take() {
            let _ = h.join();
        }
        let rec = match self.control.take().map(|h| h.join()) {
            Some(Ok(r)) => r?,
            _ => return Err(config("server", "the control loop panicked")),
        };
        if let Some(path) = &self.shared.cfg.record {
            rec.save(path)?;
        }
        Ok(rec)
    }
}

fn arm_description(s: &Session) -> serde_json::Value {
    let arm = s.arm();
    let beam = s.beam();
    json!({
        "name": arm.source_name(),
        "dof": arm.dof(),
        "joints": arm.chain.joints().iter().map(|j| j.name.clone()).collect::<Vec<_>>(),
        "urdf": arm.urdf,
        "home": arm.home,
        "reach": arm.reach,
        "dt": s.config().dt,
        "max_learning_rate": s.config().max_learning_rate,
        "torque_limit": arm.gains.torque_limit,
        "beam": {
            "marks": beam.marks,
            "size": beam.size,
            "height": beam.height,
            "sequence": SEQUENCE,
        },
    })
}

/// A frame as the page reads it.
pub fn frame_json(f: &Frame) -> serde_json::Value {
    let t = &f.telemetry;
    let n = t.dof;
    json!({
        "type": "telemetry",
        "tick": t.tick,
        "t": t.t,
        "q": &t.q[..n],
        "q_ref": &t.q_ref[..n],
        "error": &t.error[..n],
        "network": &t.network[..n],
        "feedback": &t.feedback[..n],
        "tool": t.tool,
        "tool_ref": t.tool_ref,
        "points": &t.points[..=n],
        "points_ref": &t.points_ref[..=n],
        "target": t.target,
        "reachable": t.reachable,
        "pressure": t.pressure,
        "learning_rate": t.learning_rate,
        "network_on": t.network_on,
        "updates": t.updates,
        "diverged": t.diverged,
        "task": t.task_next.map(|next| json!({
            "next": next,
            "mark": SEQUENCE[next.min(SEQUENCE.len() - 1)],
            "elapsed": t.task_elapsed,
            "mode": t.task_mode,
        })),
        "tasks_done": f.tasks,
        "stats": f.stats,
    })
}
