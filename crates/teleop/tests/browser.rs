//! The page in a real headless Chromium, driven as a person would: it loads; dragging the
//! target moves the arm; holding Space (and the pad) sets the learning rate the server
//! reports; releasing stops learning (weights unchanged); reset restores the initial weights;
//! choosing a joint creates an audio node; a screenshot is kept.
//!
//! Needs Debian's `chromium` and `chromium-driver` (`.ci/run` installs them); built only with
//! `--features browser`, so the README's test command needs no browser:
//! `cargo test -p neuromotor-teleop --features browser --test browser`.
//! `NEUROMOTOR_SCREENSHOT=FILE` says where the screenshot goes (default
//! `target/teleop-screenshot.png`).

use std::time::Duration;

use fantoccini::actions::{InputSource, KeyAction, KeyActions, MouseActions, PointerAction};
use fantoccini::{ClientBuilder, Locator};
use nalgebra::Vector3;
use neuromotor_teleop::server::{self, ServerConfig};
use neuromotor_teleop::{Arm, Session, SessionConfig};
use serde_json::json;

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// Polls `f` every 50 ms until it holds, giving up after `secs / 0.05` polls (a liveness
/// guard against a hung page, not a speed check).
async fn until(secs: f64, what: &str, mut f: impl FnMut() -> bool) {
    let polls = (secs / 0.05).ceil() as usize;
    for _ in 0..polls {
        if f() {
            return;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    panic!("{what} did not happen in {polls} polls");
}

struct Driver(std::process::Child);

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_page_drives_the_arm_in_a_real_browser() {
    let dir = tempfile::tempdir().unwrap();
    let token = "browser-test-token";
    let session = Session::new(Arm::builtin("sm2").unwrap(), SessionConfig::default()).unwrap();
    let r = server::start(
        session,
        ServerConfig {
            bind: "127.0.0.1:0".parse().unwrap(),
            token: Some(token.into()),
            data_dir: dir.path().to_path_buf(),
            ..ServerConfig::default()
        },
    )
    .unwrap();
    let weights = || tokio::task::block_in_place(|| r.weights().unwrap());
    let initial = weights();

    let port = free_port();
    let _driver = Driver(
        std::process::Command::new("chromedriver")
            .arg(format!("--port={port}"))
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .expect("chromedriver (Debian's chromium-driver) on the PATH"),
    );
    let profile = dir.path().join("profile");
    let mut caps = serde_json::Map::new();
    caps.insert(
        "goog:chromeOptions".into(),
        json!({
            "binary": "/usr/bin/chromium",
            "args": [
                "--headless=new", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
                "--enable-unsafe-swiftshader", "--disable-quic", "--no-first-run",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                "--window-size=1400,1000", "--autoplay-policy=no-user-gesture-required",
                format!("--user-data-dir={}", profile.display()),
            ],
        }),
    );
    let mut client = None;
    for _ in 0..100 {
        let c = ClientBuilder::new(hyper_util::client::legacy::connect::HttpConnector::new())
            .capabilities(caps.clone())
            .connect(&format!("http://127.0.0.1:{port}"))
            .await;
        if let Ok(c) = c {
            client = Some(c);
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let c = client.expect("a browser session from chromedriver");

    // The page loads, connects and draws the arm.
    c.goto(&r.url()).await.unwrap();
    let mut ready = json!(false);
    for _ in 0..300 {
        ready = c
            .execute("return !!(window.neuromotor && window.neuromotor.ready)", vec![])
            .await
            .unwrap();
        if ready == json!(true) {
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    assert_eq!(ready, json!(true), "the page did not become ready in 300 polls");
    let role = c.execute("return window.neuromotor.role", vec![]).await.unwrap();
    assert_eq!(role, json!("operator"));

    // Dragging the target moves the arm.
    let tool0 = Vector3::from(r.frame().telemetry.tool);
    let p = c.execute("return window.neuromotor.targetScreen()", vec![]).await.unwrap();
    let (x, y) = (p["x"].as_f64().unwrap(), p["y"].as_f64().unwrap());
    let drag = MouseActions::new("mouse".into())
        .then(PointerAction::MoveTo { duration: None, x, y })
        .then(PointerAction::Down { button: 0 })
        .then(PointerAction::MoveTo {
            duration: Some(Duration::from_millis(600)),
            x: x - 120.0,
            y: y + 20.0,
        })
        .then(PointerAction::Up { button: 0 });
    c.perform_actions(drag).await.unwrap();
    until(10.0, "the target to move", || {
        (Vector3::from(r.frame().telemetry.target) - tool0).norm() > 0.05
    })
    .await;
    let t = r.frame().telemetry;
    assert!(t.reachable, "the dragged target is within reach");
    until(10.0, "the arm to follow", || {
        (Vector3::from(r.frame().telemetry.tool) - tool0).norm() > 0.05
    })
    .await;
    assert_eq!(weights(), initial, "no pressure while dragging: nothing learnt");

    // Holding Space is pressure: the server's learning rate follows; released, learning stops.
    let body = c.find(Locator::Css("#view")).await.unwrap();
    body.click().await.ok();
    let hold = KeyActions::new("keys".into()).then(KeyAction::Down { value: ' ' });
    c.perform_actions(hold).await.unwrap();
    until(5.0, "the learning rate to rise", || r.frame().telemetry.learning_rate > 0.0).await;
    assert_eq!(r.frame().telemetry.learning_rate, 0.01, "full pressure is the full rate");
    // Move while pressing, so there is something to learn.
    let p = c.execute("return window.neuromotor.targetScreen()", vec![]).await.unwrap();
    let (x, y) = (p["x"].as_f64().unwrap(), p["y"].as_f64().unwrap());
    let drag = MouseActions::new("mouse".into())
        .then(PointerAction::MoveTo { duration: None, x, y })
        .then(PointerAction::Down { button: 0 })
        .then(PointerAction::MoveTo { duration: Some(Duration::from_millis(600)), x: x + 150.0, y })
        .then(PointerAction::Up { button: 0 });
    c.perform_actions(drag).await.unwrap();
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let release = KeyActions::new("keys".into()).then(KeyAction::Up { value: ' ' });
    c.perform_actions(release).await.unwrap();
    until(5.0, "the learning rate to fall to 0", || r.frame().telemetry.learning_rate == 0.0).await;
    let learnt = weights();
    assert_ne!(learnt, initial, "pressing learnt");
    tokio::time::sleep(Duration::from_millis(1000)).await;
    assert_eq!(weights(), learnt, "released: the weights stay");

    // The pad: a held mouse button on it is pressure too.
    let pad = c.find(Locator::Id("pressure-pad")).await.unwrap();
    let press = MouseActions::new("mouse".into())
        .then(PointerAction::MoveToElement { element: pad.clone(), duration: None, x: 0.0, y: 0.0 })
        .then(PointerAction::Down { button: 0 });
    c.perform_actions(press).await.unwrap();
    until(5.0, "the pad's pressure", || r.frame().telemetry.pressure == 1.0).await;
    let up = MouseActions::new("mouse".into()).then(PointerAction::Up { button: 0 });
    c.perform_actions(up).await.unwrap();
    until(5.0, "the pad's release", || r.frame().telemetry.pressure == 0.0).await;

    // Reset restores the initial weights.
    c.find(Locator::Id("reset")).await.unwrap().click().await.unwrap();
    until(5.0, "the reset", || weights() == initial).await;

    // Choosing a joint to hear creates an oscillator.
    let select = c.find(Locator::Id("audio-joint")).await.unwrap();
    select.select_by_value("0").await.unwrap();
    let audio = c
        .execute(
            "return !!(window.neuromotor.audio && window.neuromotor.audio.oscillator instanceof OscillatorNode)",
            vec![],
        )
        .await
        .unwrap();
    assert_eq!(audio, json!(true));
    tokio::time::sleep(Duration::from_millis(500)).await;
    let pitch = c.find(Locator::Id("pitch")).await.unwrap().text().await.unwrap();
    assert!(pitch.ends_with("Hz"), "{pitch}");

    // No error reached the page.
    let errors = c.execute("return window.neuromotor.errors", vec![]).await.unwrap();
    assert_eq!(errors, json!([]));

    let png = c.screenshot().await.unwrap();
    assert!(png.starts_with(b"\x89PNG"));
    let out = std::env::var("NEUROMOTOR_SCREENSHOT").unwrap_or_else(|_| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../target/teleop-screenshot.png").into()
    });
    if let Some(d) = std::path::Path::new(&out).parent() {
        std::fs::create_dir_all(d).unwrap();
    }
    std::fs::write(&out, &png).unwrap();
    eprintln!("screenshot: {out}; loop: {:?}", r.frame().stats);
    c.close().await.unwrap();
    tokio::task::block_in_place(|| r.shutdown().unwrap());
}
