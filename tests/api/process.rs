//! The binary: `trilab serve` stops gracefully on SIGTERM; `trilab healthcheck` exits 0
//! exactly when `/health` answers 200.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::app::{Backing, Store};

const BINARY: &str = env!("CARGO_BIN_EXE_trilab");

crate::on_each_store!(serve_stops_on_sigterm_and_healthcheck_follows_it);

async fn serve_stops_on_sigterm_and_healthcheck_follows_it(store: Store) {
    let backing = Backing::new(store).await;
    // The server is another process: drive it from a thread that may block.
    tokio::task::spawn_blocking(move || serve_and_stop(&backing))
        .await
        .unwrap();
}

/// `trilab serve` on `backing`: healthcheck answers, SIGTERM stops it with status 0, and
/// healthcheck then fails.
fn serve_and_stop(backing: &Backing) {
    let mut child = Command::new(BINARY)
        .args(["serve", "--bind", "127.0.0.1:0"])
        .args(backing.serve_args())
        .env("RUST_LOG", "info")
        .env("NO_COLOR", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The log line "listening address=127.0.0.1:PORT" names the port.
    let stdout = BufReader::new(child.stdout.take().unwrap());
    let mut address = None;
    for line in stdout.lines() {
        let line = line.unwrap();
        if let Some(at) = line.find("address=") {
            let rest = &line[at + "address=".len()..];
            address = Some(rest.split_whitespace().next().unwrap().to_owned());
            break;
        }
    }
    let address = address.expect("the server logs its address");
    let healthcheck = |url: &str| {
        Command::new(BINARY)
            .args(["healthcheck", "--url", url])
            .status()
            .unwrap()
            .success()
    };
    assert!(healthcheck(&format!("http://{address}/health")));
    assert!(!healthcheck(&format!("http://{address}/no-such-page")));

    let pid = child.id().to_string();
    assert!(
        Command::new("kill")
            .args(["-TERM", &pid])
            .status()
            .unwrap()
            .success()
    );
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "still running after SIGTERM"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(status.success(), "graceful exit: {status}");
    assert!(!healthcheck(&format!("http://{address}/health")));
}
