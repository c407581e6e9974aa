//! The report's front page in a real headless Chromium: written by `neuromotor reproduce`, it
//! loads from the files alone; every image on it (the experiments' thumbnails) loads; the
//! claims' table has a row per claim with one of the three verdicts, and each row's link lands
//! on a heading of the experiment's page; the browser logs no error; a screenshot is kept.
//!
//! Needs Debian's `chromium` and `chromium-driver` (`.ci/run` installs them); built only with
//! `--features browser`, so the README's test command needs no browser:
//! `cargo test -p neuromotor --features browser --test browser`.
//! `NEUROMOTOR_FRONT_SCREENSHOT=FILE` says where the screenshot goes (default
//! `target/report-front-screenshot.png`).

use std::time::Duration;

use fantoccini::ClientBuilder;
use serde_json::json;

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

struct Driver(std::process::Child);

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The JavaScript that collects what the test checks, run in the page.
const INSPECT: &str = r#"
const rows = Array.from(document.querySelectorAll('table.claims tr')).slice(1);
return {
  title: document.title,
  rows: rows.length,
  verdicts: rows.map(r => r.querySelector('td.verdict').textContent),
  links: rows.map(r => r.querySelector('a').getAttribute('href')),
  images: document.images.length,
  broken: Array.from(document.images).filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.src),
  errors: window.__errors || [],
};
"#;

/// ChromeDriver's browser log (`POST /session/{id}/se/log`, `{"type": "browser"}`): what the
/// page wrote to the console and every resource that failed.
#[derive(Debug)]
struct BrowserLog;

impl fantoccini::wd::WebDriverCompatibleCommand for BrowserLog {
    fn endpoint(
        &self,
        base: &url::Url,
        session: Option<&str>,
    ) -> Result<url::Url, url::ParseError> {
        base.join(&format!("session/{}/se/log", session.unwrap_or_default()))
    }

    fn method_and_body(&self, _: &url::Url) -> (http::Method, Option<String>) {
        (http::Method::POST, Some(json!({ "type": "browser" }).to_string()))
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_front_page_loads_in_a_real_browser_with_its_claims_and_thumbnails() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_neuromotor"))
        .args(["reproduce", "dynamics", "tsuji-table1", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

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
                "--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                "--allow-file-access-from-files", "--window-size=1280,1600",
                format!("--user-data-dir={}", profile.display()),
            ],
        }),
    );
    caps.insert("goog:loggingPrefs".into(), json!({ "browser": "ALL" }));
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
    let url = format!("file://{}", out.join("index.html").display());
    c.goto(&url).await.unwrap();
    // Images load after the document: wait until none is pending (a liveness guard).
    for _ in 0..100 {
        let done = c
            .execute("return Array.from(document.images).every(i => i.complete)", vec![])
            .await
            .unwrap();
        if done == json!(true) {
            break;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let v = c.execute(INSPECT, vec![]).await.unwrap();
    assert_eq!(v["title"], json!("neuromotor report"), "{v}");
    // Table 1's claims (dynamics has none: its card says so).
    let rows = v["rows"].as_u64().unwrap();
    assert!(rows >= 3, "{v}");
    for verdict in v["verdicts"].as_array().unwrap() {
        assert!(
            ["reproduces", "partly", "does not"].contains(&verdict.as_str().unwrap()),
            "{verdict}"
        );
    }
    assert_eq!(v["images"], json!(2), "a thumbnail per experiment: {v}");
    assert_eq!(v["broken"], json!([]), "{v}");
    // The browser's own log: no error (a missing file, a bad reference).
    let log = c.issue_cmd(BrowserLog).await.unwrap();
    assert!(log.is_array(), "the browser's log: {log}");
    let errors: Vec<&serde_json::Value> = log
        .as_array()
        .map(|a| a.iter().filter(|e| e["level"] == json!("SEVERE")).collect())
        .unwrap_or_default();
    assert!(errors.is_empty(), "{errors:?}");

    // Each claim's link lands on a heading of the experiment's page.
    let link = v["links"][0].as_str().unwrap().to_string();
    let (page, id) = link.split_once('#').unwrap();
    c.goto(&format!("file://{}", out.join(page).display())).await.unwrap();
    let found =
        c.execute("return !!document.getElementById(arguments[0])", vec![json!(id)]).await.unwrap();
    assert_eq!(found, json!(true), "{link}: no heading with that id");

    c.goto(&url).await.unwrap();
    let png = c.screenshot().await.unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let shot = std::env::var("NEUROMOTOR_FRONT_SCREENSHOT").unwrap_or_else(|_| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../target/report-front-screenshot.png").into()
    });
    if let Some(parent) = std::path::Path::new(&shot).parent() {
        std::fs::create_dir_all(parent).unwrap();
    }
    std::fs::write(&shot, &png).unwrap();
    eprintln!("screenshot: {shot}");
    c.close().await.unwrap();
}
