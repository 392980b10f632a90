//! The report in a real browser: headless Chromium, driven over WebDriver by chromedriver, loads
//! the `report.html` that the pipeline test (`cli_pipeline.rs`) wrote in this test run, at
//! 1280 px wide. Every image must have loaded, the page must log no error, it must not scroll
//! sideways, and its summary (the chosen design drawn, the success with its interval) and table
//! of contents must be there; a screenshot of the whole page is written beside it.
//!
//! Needs Debian's `chromium` and `chromium-driver` (`.ci/run` installs them and runs this test
//! after the suite): `cargo test --workspace --test report_browser -- --ignored`.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use base64::Engine;
use serde_json::{Value, json};

#[path = "common/kept_report.rs"]
mod kept_report;
use kept_report::KEPT_REPORT;
const WIDTH: u64 = 1280;

/// chromedriver on a free loopback port, ended when dropped.
struct Driver {
    child: Child,
    port: u16,
}

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Driver {
    fn start() -> Self {
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let child = Command::new("chromedriver")
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("chromedriver runs (Debian's chromium-driver)");
        let driver = Driver { child, port };
        let deadline = Instant::now() + Duration::from_secs(20);
        loop {
            if let Ok(v) = driver.try_call("GET", "/status", None)
                && v["value"]["ready"] == true
            {
                return driver;
            }
            assert!(Instant::now() < deadline, "chromedriver did not get ready");
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    /// One WebDriver request: HTTP/1.1 with a JSON body, the answer's JSON.
    fn try_call(&self, method: &str, path: &str, body: Option<&Value>) -> std::io::Result<Value> {
        let mut stream = TcpStream::connect(("127.0.0.1", self.port))?;
        stream.set_read_timeout(Some(Duration::from_secs(60)))?;
        let body = body.map(|b| b.to_string()).unwrap_or_default();
        write!(
            stream,
            "{method} {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n\
             Content-Length: {}\r\nConnection: close\r\n\r\n{body}",
            body.len()
        )?;
        let mut reader = BufReader::new(stream);
        let mut length = None;
        loop {
            let mut line = String::new();
            reader.read_line(&mut line)?;
            let line = line.trim_end();
            if line.is_empty() {
                break;
            }
            if let Some((name, value)) = line.split_once(':')
                && name.eq_ignore_ascii_case("content-length")
            {
                length = value.trim().parse::<usize>().ok();
            }
        }
        let mut bytes = vec![0; length.expect("chromedriver sends Content-Length")];
        reader.read_exact(&mut bytes)?;
        serde_json::from_slice(&bytes).map_err(std::io::Error::other)
    }

    fn call(&self, method: &str, path: &str, body: Option<Value>) -> Value {
        let v = self
            .try_call(method, path, body.as_ref())
            .unwrap_or_else(|e| panic!("{method} {path}: {e}"));
        assert!(
            v["value"].get("error").is_none(),
            "{method} {path}: {}",
            v["value"]
        );
        v["value"].clone()
    }
}

#[test]
#[ignore = "needs Debian's chromium and chromium-driver; .ci/run installs them and runs it after the suite"]
fn the_pipeline_report_loads_whole_in_chromium_and_reads_at_1280_px() {
    let page = Path::new(KEPT_REPORT).join("report.html");
    assert!(
        page.exists(),
        "{} is written by the pipeline test: run `cargo test -p codesign --test cli_pipeline` first",
        page.display()
    );
    let driver = Driver::start();
    let session = driver.call(
        "POST",
        "/session",
        Some(json!({"capabilities": {"alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": {
                "binary": "/usr/bin/chromium",
                // No sandbox as root; no background connections on a machine without a network.
                "args": ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                         "--no-first-run", "--disable-background-networking",
                         "--disable-component-update", "--disable-sync",
                         "--hide-scrollbars", format!("--window-size={WIDTH},1000")]
            },
            "goog:loggingPrefs": {"browser": "ALL"}
        }}})),
    );
    let id = session["sessionId"].as_str().unwrap().to_string();
    let s = |path: &str| format!("/session/{id}{path}");
    let script = |code: &str| {
        driver.call(
            "POST",
            &s("/execute/sync"),
            Some(json!({"script": code, "args": []})),
        )
    };

    driver.call(
        "POST",
        &s("/url"),
        Some(json!({"url": format!("file://{}", page.display())})),
    );
    // Every image has loaded, with a size.
    let images = script(
        "return Array.from(document.images).map(i => \
         [i.getAttribute('src'), i.complete, i.naturalWidth, i.naturalHeight])",
    );
    let images = images.as_array().unwrap();
    assert!(images.len() >= 4, "{images:?}");
    for img in images {
        assert!(
            img[1] == true && img[2].as_u64().unwrap() > 0 && img[3].as_u64().unwrap() > 0,
            "an image did not load: {img}"
        );
    }
    // Nothing logged as an error (a missing file, a script error).
    let logs = driver.call("POST", &s("/se/log"), Some(json!({"type": "browser"})));
    let errors: Vec<&Value> = logs
        .as_array()
        .unwrap()
        .iter()
        .filter(|l| l["level"] == "SEVERE")
        .collect();
    assert!(errors.is_empty(), "the page logged errors: {errors:?}");

    // Reads at 1280 px: no sideways scrolling, no image wider than the page, the summary first
    // with the chosen design drawn and the success with its interval, and a table of contents
    // whose every entry leads somewhere.
    let layout = script(
        "const h2 = Array.from(document.querySelectorAll('h2')).map(h => h.id);\
         const toc = Array.from(document.querySelectorAll('nav a')).map(a => a.getAttribute('href'));\
         return {\
           scroll: document.documentElement.scrollWidth,\
           inner: window.innerWidth,\
           widest: Math.max(...Array.from(document.images).map(i => i.getBoundingClientRect().right)),\
           h2: h2,\
           toc_ok: toc.length > 0 && toc.every(t => document.querySelector(t) !== null),\
           chosen: document.querySelector('#summary + .summary img[src^=\"figures/chosen.\"]') !== null,\
           interval: document.querySelector('.summary table') !== null &&\
             document.querySelector('.summary table').innerText.includes('95 % interval'),\
           height: document.documentElement.scrollHeight\
         };",
    );
    let inner = layout["inner"].as_f64().unwrap();
    assert!(
        layout["scroll"].as_f64().unwrap() <= inner,
        "the page scrolls sideways at {WIDTH} px: {layout}"
    );
    assert!(
        layout["widest"].as_f64().unwrap() <= inner,
        "an image overflows: {layout}"
    );
    assert_eq!(layout["h2"][0], "summary", "{layout}");
    for key in ["toc_ok", "chosen", "interval"] {
        assert!(layout[key] == true, "{key}: {layout}");
    }

    // The whole page as one screenshot.
    let height = layout["height"].as_u64().unwrap();
    driver.call(
        "POST",
        &s("/window/rect"),
        Some(json!({"width": WIDTH, "height": height + 100})),
    );
    let shot = driver.call("GET", &s("/screenshot"), None);
    let png = base64::engine::general_purpose::STANDARD
        .decode(shot.as_str().unwrap())
        .unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let out = Path::new(KEPT_REPORT).join("report-1280.png");
    std::fs::write(&out, &png).unwrap();
    eprintln!(
        "{} images loaded, no errors; screenshot {} ({} bytes, page {} px high)",
        images.len(),
        out.display(),
        png.len(),
        height
    );
    driver.call("DELETE", &s(""), None);
}
