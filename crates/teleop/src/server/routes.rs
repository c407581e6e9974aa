//! The HTTP side of `neuromotor serve`: the page and its assets (compiled in), the API, the
//! token check, and one WebSocket per client — parsed by [`super::message`], operator inputs
//! queued for the loop thread, requests asked of it.

use std::sync::atomic::Ordering;
use std::sync::mpsc::TrySendError;
use std::sync::Arc;
use std::time::{Duration, Instant};

use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::State;
use axum::http::{header, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use serde::Deserialize;
use serde_json::json;
use tokio::sync::oneshot;

use super::message::{parse_message, Bucket, ClientMessage};
use super::{frame_json, Command, Reply, Shared};
use crate::session::ValidInput;

pub(super) fn router(shared: Arc<Shared>) -> Router {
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
                $($path => Some((include_bytes!(concat!("../../web/", $path)), $ty)),)*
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
    axum::Json(s.weights.names()).into_response()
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
            return Some(error_message(&e.to_string()));
        }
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
    match m {
        ClientMessage::Input(input) => Some(send_input(s, input, start)).flatten(),
        ClientMessage::Save { name } => {
            Some(ask(s, |reply| Command::Save { name, reply }, "saved").await)
        }
        ClientMessage::Load { name } => {
            Some(ask(s, |reply| Command::Load { name, reply }, "loaded").await)
        }
        ClientMessage::SaveRecording => {
            Some(ask(s, |reply| Command::SaveRecording { reply }, "recording_saved").await)
        }
        ClientMessage::Drive | ClientMessage::Release => unreachable!("answered above"),
    }
}

/// The message telling a client its role.
fn role(operator: bool) -> Message {
    Message::Text(
        json!({ "type": "role", "role": if operator { "operator" } else { "viewer" } })
            .to_string()
            .into(),
    )
}

/// Queues an operator input for the loop; an error message when the queue is full.
fn send_input(s: &Shared, input: ValidInput, start: Instant) -> Option<Message> {
    let wall_ms = 1e3 * start.elapsed().as_secs_f64();
    match s.tx.try_send(Command::Input { input, wall_ms }) {
        Ok(()) => None,
        Err(TrySendError::Full(_)) => {
            s.rejected.fetch_add(1, Ordering::Relaxed);
            Some(error_message("busy: the control loop's input queue is full; input dropped"))
        }
        Err(TrySendError::Disconnected(_)) => Some(error_message("the control loop has stopped")),
    }
}

/// Asks the loop thread and turns its answer into a message of `kind`.
async fn ask(s: &Shared, make: impl FnOnce(Reply) -> Command, kind: &str) -> Message {
    let (reply, rx) = oneshot::channel();
    if s.tx.try_send(make(reply)).is_err() {
        return error_message("busy: the control loop's input queue is full");
    }
    match rx.await {
        Ok(Ok(what)) => Message::Text(json!({ "type": kind, "what": what }).to_string().into()),
        Ok(Err(e)) => error_message(&e.to_string()),
        Err(_) => error_message("the control loop has stopped"),
    }
}
