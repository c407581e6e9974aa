//! The control loop's deadlines while serving, with and without abusive clients:
//! `cargo run --release -p neuromotor-teleop --example serve_load -- [SECONDS]`.
//!
//! Three phases of SECONDS each (default 20) on one server: one client reading telemetry; the
//! same plus four clients flooding target messages as fast as their sockets take them and one
//! client that never reads (its socket fills); and the reader alone again. Printed per phase:
//! ticks, missed deadlines, worst lateness, start jitter, tick work, inputs applied, messages
//! refused.

use std::time::Duration;

use futures_util::{SinkExt, StreamExt};
use neuromotor_teleop::server::{self, ServerConfig};
use neuromotor_teleop::{Arm, Session, SessionConfig};
use tokio_tungstenite::tungstenite::Message;

fn main() {
    let secs: f64 = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(20.0);
    let dir = tempfile::tempdir().unwrap();
    let session = Session::new(Arm::builtin("sm2").unwrap(), SessionConfig::default()).unwrap();
    let r = server::start(
        session,
        ServerConfig {
            bind: "127.0.0.1:0".parse().unwrap(),
            data_dir: dir.path().to_path_buf(),
            ..ServerConfig::default()
        },
    )
    .unwrap();
    let addr = r.addr();
    let rt =
        tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build().unwrap();
    let url = format!("ws://{addr}/ws");
    // The reader: a viewer reading every frame (it gives the operator's role up, so the
    // first flooding client drives).
    let reader_url = url.clone();
    rt.spawn(async move {
        let (mut ws, _) = tokio_tungstenite::connect_async(&reader_url).await.unwrap();
        ws.send(Message::Text(r#"{"type":"release"}"#.into())).await.unwrap();
        while let Some(Ok(_)) = ws.next().await {}
    });
    let report = |label: &str, a: server::LoopStats, b: server::LoopStats, refused: (u64, u64)| {
        println!(
            "{label}: {} ticks, {} missed deadlines (worst {:.2} ms late overall), start jitter rms {:.3} ms / max {:.2} ms overall, tick work mean {:.3} ms / max {:.2} ms overall, {} inputs applied, {} messages refused",
            b.ticks - a.ticks,
            b.missed - a.missed,
            b.worst_lateness_ms,
            b.jitter_rms_ms,
            b.jitter_max_ms,
            b.work_mean_ms,
            b.work_max_ms,
            b.inputs - a.inputs,
            refused.1 - refused.0,
        );
    };
    std::thread::sleep(Duration::from_secs_f64(1.0));
    let s0 = r.frame().stats;
    let j0 = r.rejected();
    std::thread::sleep(Duration::from_secs_f64(secs));
    let s1 = r.frame().stats;
    let j1 = r.rejected();
    report("one reader", s0, s1, (j0, j1));
    // The flood: the first client drives (its targets reach the loop, as fast as its bucket
    // lets them), two viewers send targets they may not, one sends bad JSON; and a client that
    // never reads.
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    for k in 0..4 {
        let (u, stop) = (url.clone(), stop.clone());
        rt.spawn(async move {
            tokio::time::sleep(Duration::from_millis(200 * k as u64)).await;
            let (mut ws, _) = tokio_tungstenite::connect_async(&u).await.unwrap();
            let mut i = 0u64;
            while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                let m = if k == 3 {
                    "{not json".to_string()
                } else {
                    format!(r#"{{"type":"target","x":{},"y":0.0,"z":0.2}}"#, 0.9 + 1e-6 * i as f64)
                };
                if ws.send(Message::Text(m.into())).await.is_err() {
                    break;
                }
                i += 1;
            }
        });
    }
    let u = url.clone();
    rt.spawn(async move {
        tokio::time::sleep(Duration::from_secs(1)).await;
        let (_ws, _) = tokio_tungstenite::connect_async(&u).await.unwrap();
        tokio::time::sleep(Duration::from_secs(3600)).await;
    });
    std::thread::sleep(Duration::from_secs_f64(secs));
    let s2 = r.frame().stats;
    let j2 = r.rejected();
    report("flooded (4 flooding clients, 1 never reading)", s1, s2, (j1, j2));
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    std::thread::sleep(Duration::from_secs_f64(secs));
    let s3 = r.frame().stats;
    report("one reader again", s2, s3, (j2, r.rejected()));
    rt.shutdown_background();
    r.shutdown().unwrap();
}
