//! `neuromotor serve`: the session in real time and the page that drives it.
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

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::State;
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use serde::{Deserialize, Serialize};
use serde_json::json;
use tokio::sync::{oneshot, watch};

use crate::error::{config, Result, TeleopError};
use crate::record::{Recorder, Recording};
use crate::session::{Input, Session, Telemetry};
use crate::task::{Mode, TaskResult, SEQUENCE};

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

enum Command {
    Input { input: Input, wall_ms: f64 },
    Save { name: String, reply: oneshot::Sender<std::result::Result<String, String>> },
    Load { name: String, reply: oneshot::Sender<std::result::Result<String, String>> },
    SaveRecording { reply: oneshot::Sender<std::result::Result<String, String>> },
    Weights { reply: oneshot::Sender<Vec<Vec<f64>>> },
}

struct Shared {
    cfg: ServerConfig,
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
    std::fs::create_dir_all(cfg.data_dir.join("weights"))
        .map_err(|e| TeleopError::Io { path: cfg.data_dir.display().to_string(), source: e })?;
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
    let listener = std::net::TcpListener::bind(cfg.bind)
        .map_err(|e| TeleopError::Io { path: cfg.bind.to_string(), source: e })?;
    listener
        .set_nonblocking(true)
        .map_err(|e| TeleopError::Io { path: cfg.bind.to_string(), source: e })?;
    let addr = listener
        .local_addr()
        .map_err(|e| TeleopError::Io { path: cfg.bind.to_string(), source: e })?;
    let control = {
        let (shared, stop) = (shared.clone(), stop.clone());
        std::thread::Builder::new()
            .name("teleop-control".into())
            .spawn(move || {
                let r = control_loop(session, rx, frame_tx, &shared, &stop);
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
    let app = router(shared.clone());
    let http = std::thread::Builder::new()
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
        .map_err(|e| TeleopError::Io { path: "http thread".into(), source: e })?;
    Ok(Running {
        shared,
        addr,
        stop,
        control: Some(control),
        http: Some(http),
        http_stop: Some(http_stop),
    })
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

fn control_loop(
    mut session: Session,
    rx: Receiver<Command>,
    frames: watch::Sender<Frame>,
    shared: &Shared,
    stop: &AtomicBool,
) -> Result<Recording> {
    let cfg = &shared.cfg;
    let mut recorder =
        Recorder::new(&session.arm().source, *session.config(), cfg.checkpoint_every);
    let period = Duration::from_secs_f64(session.config().dt);
    let start = Instant::now();
    let mut stats = LoopStats::default();
    let mut tel = Session::blank_telemetry();
    let (mut jitter_sq, mut work_sum) = (0.0, 0.0);
    let mut k: u32 = 0;
    let mut tasks = 0;
    while !stop.load(Ordering::SeqCst) {
        let slot = period * k;
        let began = start.elapsed();
        let late = began.saturating_sub(slot).as_secs_f64();
        jitter_sq += late * late;
        stats.jitter_max_ms = stats.jitter_max_ms.max(1e3 * late);
        let mut applied = 0;
        while applied < cfg.limits.inputs_per_tick {
            let Ok(cmd) = rx.try_recv() else { break };
            match cmd {
                Command::Input { input, wall_ms } => {
                    applied += 1;
                    match session.apply(&input) {
                        Ok(()) => {
                            recorder.input(&session, wall_ms, &input);
                            stats.inputs += 1;
                        }
                        Err(_) => stats.refused += 1,
                    }
                }
                Command::Save { name, reply } => {
                    let _ = reply.send(save_weights(&cfg.data_dir, &name, &session));
                }
                Command::Load { name, reply } => {
                    let r = load_weights(&cfg.data_dir, &name, &session).and_then(|w| {
                        let input = Input::Weights { weights: w };
                        session.apply(&input).map_err(|e| e.to_string())?;
                        recorder.input(&session, 1e3 * start.elapsed().as_secs_f64(), &input);
                        Ok(name.clone())
                    });
                    let _ = reply.send(r);
                }
                Command::SaveRecording { reply } => {
                    let path = cfg.record.clone().unwrap_or_else(|| {
                        cfg.data_dir
                            .join("recordings")
                            .join(format!("recording-{}.json", session.ticks()))
                    });
                    if let Some(dir) = path.parent() {
                        let _ = std::fs::create_dir_all(dir);
                    }
                    let r = recorder
                        .snapshot(&session)
                        .save(&path)
                        .map(|()| path.display().to_string())
                        .map_err(|e| e.to_string());
                    let _ = reply.send(r);
                }
                Command::Weights { reply } => {
                    let _ = reply.send(session.controller().weights());
                }
            }
        }
        stats.max_inputs_in_a_tick = stats.max_inputs_in_a_tick.max(applied as u64);
        session.tick()?;
        let finished = session.take_finished();
        recorder.ticked(&session, finished.as_ref());
        if let Some(r) = finished {
            if let Ok(mut t) = shared.tasks.lock() {
                t.push(r);
                tasks = t.len();
            }
        }
        session.telemetry(&mut tel);
        stats.ticks += 1;
        let work = start.elapsed() - began;
        work_sum += work.as_secs_f64();
        stats.work_max_ms = stats.work_max_ms.max(1e3 * work.as_secs_f64());
        stats.work_mean_ms = 1e3 * work_sum / stats.ticks as f64;
        stats.jitter_rms_ms = 1e3 * (jitter_sq / stats.ticks as f64).sqrt();
        let deadline = slot + period;
        let now = start.elapsed();
        if now > deadline {
            stats.missed += 1;
            stats.worst_lateness_ms =
                stats.worst_lateness_ms.max(1e3 * (now - deadline).as_secs_f64());
        }
        frames.send_replace(Frame { telemetry: tel, stats, tasks });
        k += 1;
        let now = start.elapsed();
        if now < deadline {
            std::thread::sleep(deadline - now);
        }
    }
    Ok(recorder.snapshot(&session))
}

/// A weights file's name: 1–64 of `A–Z a–z 0–9 _ -`.
fn check_name(name: &str) -> std::result::Result<(), String> {
    if name.is_empty()
        || name.len() > 64
        || !name.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
    {
        return Err(format!("field 'name': '{name}' must be 1 to 64 letters, digits, '_' or '-'"));
    }
    Ok(())
}

/// The `format` of a weights file.
pub const WEIGHTS_FORMAT: &str = "neuromotor-teleop-weights";

fn weights_path(dir: &Path, name: &str) -> PathBuf {
    dir.join("weights").join(format!("{name}.json"))
}

fn save_weights(dir: &Path, name: &str, s: &Session) -> std::result::Result<String, String> {
    check_name(name)?;
    let path = weights_path(dir, name);
    let body = json!({
        "format": WEIGHTS_FORMAT,
        "version": 1,
        "arm": s.arm().source_name(),
        "weights": s.controller().weights(),
    });
    neuromotor_robot::write_atomic(&path, body.to_string().as_bytes())
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(path.display().to_string())
}

/// Reads a weights file written by the page's "save": its format, version, arm and sizes
/// checked, the message naming the file and field.
///
/// # Errors
/// As the checks say.
pub fn read_weights(path: &Path, s: &Session) -> std::result::Result<Vec<Vec<f64>>, String> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| format!("{file}: {e}"))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| format!("{file}: {e}"))?;
    if v.get("format").and_then(|f| f.as_str()) != Some(WEIGHTS_FORMAT) {
        return Err(format!("{file}: field 'format': expected \"{WEIGHTS_FORMAT}\""));
    }
    if v.get("version").and_then(|f| f.as_u64()) != Some(1) {
        return Err(format!("{file}: field 'version': this build reads 1"));
    }
    let arm = v.get("arm").and_then(|a| a.as_str()).unwrap_or("");
    if arm != s.arm().source_name() {
        return Err(format!(
            "{file}: field 'arm': weights of '{arm}', but this session drives '{}'",
            s.arm().source_name()
        ));
    }
    let w: Vec<Vec<f64>> = serde_json::from_value(v.get("weights").cloned().unwrap_or_default())
        .map_err(|e| format!("{file}: field 'weights': {e}"))?;
    s.check(&Input::Weights { weights: w.clone() }).map_err(|e| format!("{file}: {e}"))?;
    Ok(w)
}

fn load_weights(dir: &Path, name: &str, s: &Session) -> std::result::Result<Vec<Vec<f64>>, String> {
    check_name(name)?;
    read_weights(&weights_path(dir, name), s)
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

/// What a client may send.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ClientMessage {
    /// Asks to be the operator (granted when no one else is).
    Drive,
    /// Gives the operator's role up.
    Release,
    /// The Cartesian target, m.
    Target {
        /// x.
        x: f64,
        /// y.
        y: f64,
        /// z.
        z: f64,
    },
    /// Pressure 0–1.
    Pressure {
        /// Value.
        value: f64,
    },
    /// Resets the weights.
    Reset,
    /// Switches the networks in or out.
    Network {
        /// In.
        on: bool,
    },
    /// Starts a timed run.
    StartTask {
        /// Controller.
        mode: Mode,
    },
    /// Abandons the run.
    StopTask,
    /// Saves the weights under a name.
    Save {
        /// Name.
        name: String,
    },
    /// Loads saved weights.
    Load {
        /// Name.
        name: String,
    },
    /// Writes the recording so far.
    SaveRecording,
}

/// Checks a text message and turns it into what it asks for; `Err` carries the field and the
/// reason for the client.
///
/// # Errors
/// Not JSON, an unknown type or field, a missing or out-of-range field.
pub fn parse_message(text: &str, reach: f64) -> std::result::Result<ClientMessage, String> {
    let m: ClientMessage = serde_json::from_str(text).map_err(|e| format!("bad message: {e}"))?;
    let input = match &m {
        ClientMessage::Target { x, y, z } => Some(Input::Target { x: *x, y: *y, z: *z }),
        ClientMessage::Pressure { value } => Some(Input::Pressure { value: *value }),
        ClientMessage::Save { name } | ClientMessage::Load { name } => {
            check_name(name)?;
            None
        }
        _ => None,
    };
    if let Some(i) = input {
        i.validate(reach).map_err(|e| e.to_string())?;
    }
    Ok(m)
}

/// A token bucket: `rate` per second, `burst` at most.
#[derive(Debug, Clone, Copy)]
pub struct Bucket {
    tokens: f64,
    rate: f64,
    burst: f64,
    last: Instant,
}

impl Bucket {
    /// Full.
    pub fn new(rate: f64, burst: f64) -> Self {
        Bucket { tokens: burst, rate, burst, last: Instant::now() }
    }

    /// Takes a token at time `now`, if there is one.
    pub fn take(&mut self, now: Instant) -> bool {
        let dt = now.saturating_duration_since(self.last).as_secs_f64();
        self.last = now;
        self.tokens = (self.tokens + dt * self.rate).min(self.burst);
        if self.tokens >= 1.0 {
            self.tokens -= 1.0;
            true
        } else {
            false
        }
    }
}

fn router(shared: Arc<Shared>) -> Router {
    // The page, the API and the socket need the token (when one is set); the script, the
    // style sheet and the vendored libraries hold nothing of the session and do not.
    let guarded = Router::new()
        .route("/", get(|| async { asset("index.html") }))
        .route("/api/arm", get(api_arm))
        .route("/api/tasks", get(api_tasks))
        .route("/api/state", get(api_state))
        .route("/api/weights", get(api_weights))
        .route("/ws", get(ws))
        .route_layer(axum::middleware::from_fn_with_state(shared.clone(), require_token));
    Router::new()
        .route("/app.js", get(|| async { asset("app.js") }))
        .route("/style.css", get(|| async { asset("style.css") }))
        .route("/vendor/{*path}", get(vendor))
        .merge(guarded)
        .with_state(shared)
}

#[derive(Debug, Deserialize)]
struct TokenQuery {
    token: Option<String>,
}

/// Refuses a request without the right token (`?token=` or `x-neuromotor-token`).
async fn require_token(
    State(s): State<Arc<Shared>>,
    req: axum::extract::Request,
    next: axum::middleware::Next,
) -> Response {
    let Some(want) = &s.cfg.token else { return next.run(req).await };
    // Percent-decoded, as the page encodes it.
    let from_query =
        axum::extract::Query::<TokenQuery>::try_from_uri(req.uri()).ok().and_then(|q| q.0.token);
    let from_header =
        req.headers().get("x-neuromotor-token").and_then(|v| v.to_str().ok()).map(String::from);
    if from_query.or(from_header).is_some_and(|g| same(&g, want)) {
        next.run(req).await
    } else {
        (
            StatusCode::UNAUTHORIZED,
            "a token is required: open the address `neuromotor serve` printed",
        )
            .into_response()
    }
}

/// Compares in time independent of where the strings differ.
fn same(a: &str, b: &str) -> bool {
    a.len() == b.len() && a.bytes().zip(b.bytes()).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

macro_rules! assets {
    ($($path:literal => $ty:literal),* $(,)?) => {
        fn asset_bytes(path: &str) -> Option<(&'static [u8], &'static str)> {
            match path {
                $($path => Some((include_bytes!(concat!("../web/", $path)), $ty)),)*
                _ => None,
            }
        }
    };
}

assets! {
    "index.html" => "text/html; charset=utf-8",
    "app.js" => "text/javascript; charset=utf-8",
    "style.css" => "text/css; charset=utf-8",
    "vendor/three/build/three.module.js" => "text/javascript; charset=utf-8",
    "vendor/three/build/three.core.js" => "text/javascript; charset=utf-8",
    "vendor/three/examples/jsm/controls/OrbitControls.js" => "text/javascript; charset=utf-8",
    "vendor/three/examples/jsm/loaders/STLLoader.js" => "text/javascript; charset=utf-8",
    "vendor/three/examples/jsm/loaders/ColladaLoader.js" => "text/javascript; charset=utf-8",
    "vendor/three/examples/jsm/loaders/TGALoader.js" => "text/javascript; charset=utf-8",
    "vendor/three/examples/jsm/loaders/collada/ColladaParser.js" => "text/javascript; charset=utf-8",
    "vendor/three/examples/jsm/loaders/collada/ColladaComposer.js" => "text/javascript; charset=utf-8",
    "vendor/urdf-loader/URDFLoader.js" => "text/javascript; charset=utf-8",
    "vendor/urdf-loader/URDFClasses.js" => "text/javascript; charset=utf-8",
    "vendor/uplot/uPlot.iife.min.js" => "text/javascript; charset=utf-8",
    "vendor/uplot/uPlot.min.css" => "text/css; charset=utf-8",
    "vendor/three/LICENSE" => "text/plain; charset=utf-8",
    "vendor/urdf-loader/LICENSE" => "text/plain; charset=utf-8",
    "vendor/uplot/LICENSE" => "text/plain; charset=utf-8",
}

fn asset(path: &str) -> Response {
    match asset_bytes(path) {
        Some((body, ty)) => ([(header::CONTENT_TYPE, ty)], body).into_response(),
        None => (StatusCode::NOT_FOUND, "no such file").into_response(),
    }
}

async fn vendor(axum::extract::Path(path): axum::extract::Path<String>) -> Response {
    asset(&format!("vendor/{path}"))
}

async fn api_arm(State(s): State<Arc<Shared>>) -> Response {
    ([(header::CONTENT_TYPE, "application/json")], s.arm_json.clone()).into_response()
}

async fn api_tasks(State(s): State<Arc<Shared>>) -> Response {
    let tasks = s.tasks.lock().map(|t| t.clone()).unwrap_or_default();
    axum::Json(tasks).into_response()
}

async fn api_state(State(s): State<Arc<Shared>>) -> Response {
    let f = *s.frames.borrow();
    axum::Json(frame_json(&f)).into_response()
}

async fn api_weights(State(s): State<Arc<Shared>>) -> Response {
    let mut names: Vec<String> = std::fs::read_dir(s.cfg.data_dir.join("weights"))
        .map(|d| {
            d.filter_map(|e| e.ok())
                .filter_map(|e| {
                    e.file_name().to_str().and_then(|n| n.strip_suffix(".json")).map(String::from)
                })
                .filter(|n| check_name(n).is_ok())
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    axum::Json(names).into_response()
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

async fn ws(State(s): State<Arc<Shared>>, up: WebSocketUpgrade) -> Response {
    let max = s.cfg.limits.max_message_bytes;
    up.max_message_size(max).max_frame_size(max).on_upgrade(move |socket| client(socket, s))
}

fn error_message(message: &str) -> Message {
    Message::Text(json!({ "type": "error", "message": message }).to_string().into())
}

async fn client(mut socket: WebSocket, s: Arc<Shared>) {
    let id = s.next_client.fetch_add(1, Ordering::Relaxed);
    let claim = |s: &Shared| -> bool {
        let mut op = s.operator.lock().expect("operator lock");
        if op.is_none() {
            *op = Some(id);
        }
        *op == Some(id)
    };
    let mut operator = claim(&s);
    let start = Instant::now();
    let hello = json!({
        "type": "hello",
        "client": id,
        "role": if operator { "operator" } else { "viewer" },
    });
    if socket.send(Message::Text(hello.to_string().into())).await.is_err() {
        return;
    }
    let mut frames = s.frames.clone();
    let mut bucket = Bucket::new(s.cfg.limits.messages_per_second, s.cfg.limits.burst);
    let mut last_rate_error: Option<Instant> = None;
    loop {
        let reply: Option<Message> = tokio::select! {
            msg = socket.recv() => match msg {
                None | Some(Err(_)) | Some(Ok(Message::Close(_))) => break,
                Some(Ok(Message::Binary(_))) => {
                    s.rejected.fetch_add(1, Ordering::Relaxed);
                    Some(error_message("binary messages are not accepted; send JSON text"))
                }
                Some(Ok(Message::Text(text))) => {
                    let now = Instant::now();
                    if !bucket.take(now) {
                        s.rejected.fetch_add(1, Ordering::Relaxed);
                        // One error a second at most: a flood is not echoed back.
                        if last_rate_error.is_none_or(|t| now - t > Duration::from_secs(1)) {
                            last_rate_error = Some(now);
                            Some(error_message(&format!(
                                "rate limit: at most {} messages a second (burst {}); messages dropped",
                                s.cfg.limits.messages_per_second, s.cfg.limits.burst
                            )))
                        } else {
                            None
                        }
                    } else {
                        handle(&s, id, &mut operator, &text, start).await
                    }
                }
                Some(Ok(_)) => None,
            },
            changed = frames.changed() => {
                if changed.is_err() {
                    // The loop has ended: say why, then close.
                    let why = s.failure.lock().ok().and_then(|f| f.clone());
                    let _ = socket
                        .send(error_message(why.as_deref().unwrap_or("the control loop has stopped")))
                        .await;
                    break;
                }
                let f = *frames.borrow_and_update();
                Some(Message::Text(frame_json(&f).to_string().into()))
            }
        };
        if let Some(m) = reply {
            if socket.send(m).await.is_err() {
                break;
            }
        }
    }
    if operator {
        let mut op = s.operator.lock().expect("operator lock");
        if *op == Some(id) {
            *op = None;
        }
    }
}

async fn handle(
    s: &Shared,
    id: u64,
    operator: &mut bool,
    text: &str,
    start: Instant,
) -> Option<Message> {
    let m = match parse_message(text, s.reach) {
        Ok(m) => m,
        Err(e) => {
            s.rejected.fetch_add(1, Ordering::Relaxed);
            return Some(error_message(&e));
        }
    };
    let role = |op: bool| {
        Message::Text(
            json!({ "type": "role", "role": if op { "operator" } else { "viewer" } })
                .to_string()
                .into(),
        )
    };
    match m {
        ClientMessage::Drive => {
            let mut op = s.operator.lock().expect("operator lock");
            if op.is_none() {
                *op = Some(id);
            }
            *operator = *op == Some(id);
            return Some(role(*operator));
        }
        ClientMessage::Release => {
            let mut op = s.operator.lock().expect("operator lock");
            if *op == Some(id) {
                *op = None;
            }
            *operator = false;
            return Some(role(false));
        }
        _ => {}
    }
    if !*operator {
        s.rejected.fetch_add(1, Ordering::Relaxed);
        return Some(error_message("another client is the operator; viewers watch (send {\"type\":\"drive\"} when it is free)"));
    }
    let wall_ms = 1e3 * start.elapsed().as_secs_f64();
    let input = match m {
        ClientMessage::Target { x, y, z } => Input::Target { x, y, z },
        ClientMessage::Pressure { value } => Input::Pressure { value },
        ClientMessage::Reset => Input::Reset,
        ClientMessage::Network { on } => Input::Network { on },
        ClientMessage::StartTask { mode } => Input::StartTask { mode },
        ClientMessage::StopTask => Input::StopTask,
        ClientMessage::Save { name } => {
            return Some(ask(s, |reply| Command::Save { name, reply }, "saved").await)
        }
        ClientMessage::Load { name } => {
            return Some(ask(s, |reply| Command::Load { name, reply }, "loaded").await)
        }
        ClientMessage::SaveRecording => {
            return Some(ask(s, |reply| Command::SaveRecording { reply }, "recording_saved").await)
        }
        ClientMessage::Drive | ClientMessage::Release => unreachable!("answered above"),
    };
    match s.tx.try_send(Command::Input { input, wall_ms }) {
        Ok(()) => None,
        Err(TrySendError::Full(_)) => {
            s.rejected.fetch_add(1, Ordering::Relaxed);
            Some(error_message("busy: the control loop's input queue is full; input dropped"))
        }
        Err(TrySendError::Disconnected(_)) => Some(error_message("the control loop has stopped")),
    }
}

type Reply = oneshot::Sender<std::result::Result<String, String>>;

async fn ask(s: &Shared, make: impl FnOnce(Reply) -> Command, kind: &str) -> Message {
    let (reply, rx) = oneshot::channel();
    if s.tx.try_send(make(reply)).is_err() {
        return error_message("busy: the control loop's input queue is full");
    }
    match rx.await {
        Ok(Ok(what)) => Message::Text(json!({ "type": kind, "what": what }).to_string().into()),
        Ok(Err(e)) => error_message(&e),
        Err(_) => error_message("the control loop has stopped"),
    }
}
