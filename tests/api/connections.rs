//! Slow and greedy clients: the header and body read timeouts, the cap on open connections
//! and the time budget of a synchronous triangulation. None depends on the store, so each
//! runs on the file store only.

use std::time::Duration;

use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

use crate::common::app::{Store, TestApp, problem};
use crate::common::bodies::two_view_request;

/// Generous bound for what must happen "at once" on a loaded CI machine; the timeouts under
/// test are a fraction of it.
const PATIENCE: Duration = Duration::from_secs(20);

async fn connect(app: &TestApp) -> TcpStream {
    TcpStream::connect(app.address.trim_start_matches("http://"))
        .await
        .unwrap()
}

/// Reads until the server closes the connection (or `PATIENCE` passes, which fails).
async fn read_to_close(stream: &mut TcpStream) -> String {
    let mut answer = Vec::new();
    let read = async {
        let mut chunk = [0u8; 4096];
        loop {
            match stream.read(&mut chunk).await {
                Ok(0) | Err(_) => break,
                Ok(n) => answer.extend_from_slice(&chunk[..n]),
            }
        }
    };
    tokio::time::timeout(PATIENCE, read)
        .await
        .expect("the server closes the connection");
    String::from_utf8_lossy(&answer).into_owned()
}

/// A client that sends half a request line and then nothing loses its connection once the
/// header read timeout passes; the closure is counted in `/metrics`.
#[tokio::test]
async fn headers_that_never_finish_lose_their_connection() {
    let app = TestApp::spawn_with(Store::File, |c| {
        c.connections.header_read_timeout = Duration::from_millis(300);
    })
    .await;
    let mut stream = connect(&app).await;
    stream.write_all(b"GET /health HTT").await.unwrap();
    let answer = read_to_close(&mut stream).await;
    assert!(
        !answer.contains("200 OK"),
        "no request was completed: {answer}"
    );
    // The count follows the closure by a moment: the connection's task counts it after
    // dropping the socket.
    let counted = async {
        loop {
            let metrics = app.get_metrics().await.text().await.unwrap();
            if metrics.contains("\ntrilab_http_header_timeouts_total 1\n") {
                break;
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    };
    tokio::time::timeout(PATIENCE, counted)
        .await
        .expect("the timeout is counted in /metrics");
}

/// A body that trickles in slower than the body read timeout gets a 408 problem and the
/// connection is closed, whatever its headers promised.
#[tokio::test]
async fn a_body_that_arrives_too_slowly_is_408() {
    let app = TestApp::spawn_with(Store::File, |c| {
        c.connections.body_read_timeout = Duration::from_millis(300);
    })
    .await;
    let body = serde_json::to_vec(&two_view_request(1)).unwrap();
    let mut stream = connect(&app).await;
    let head = format!(
        "POST /v1/triangulate HTTP/1.1\r\nHost: trilab\r\n\
         Content-Type: application/json\r\nContent-Length: {}\r\n\r\n",
        body.len()
    );
    stream.write_all(head.as_bytes()).await.unwrap();
    stream.write_all(&body[..10]).await.unwrap();
    let answer = read_to_close(&mut stream).await;
    assert!(answer.starts_with("HTTP/1.1 408"), "{answer}");
    assert!(
        answer.to_ascii_lowercase().contains("connection: close"),
        "{answer}"
    );
    assert!(answer.contains("/problems/request-timeout"), "{answer}");
    assert!(
        answer.contains("the request body did not arrive within 0.3 s"),
        "{answer}"
    );
    let whole = app.post_triangulate(&two_view_request(1)).await;
    assert_eq!(whole.status(), 200, "a body sent at once is unaffected");
}

/// With two connections allowed and two held open by idle clients, a third client is not
/// served; as soon as one idle client leaves, it is.
#[tokio::test]
async fn connections_over_the_cap_wait_until_one_closes() {
    let app = TestApp::spawn_with(Store::File, |c| {
        c.connections.max_connections = 2;
    })
    .await;
    let first = connect(&app).await;
    let second = connect(&app).await;
    let client = reqwest::Client::new();
    let health = format!("{}/health", app.address);
    let refused = client
        .get(&health)
        .timeout(Duration::from_millis(500))
        .send()
        .await;
    assert!(
        refused.is_err(),
        "a third connection is not served while two are open: {refused:?}"
    );
    drop(first);
    let served = client
        .get(&health)
        .timeout(PATIENCE)
        .send()
        .await
        .expect("served once a connection closed");
    assert_eq!(served.status(), 200);
    drop(second);
}

/// A triangulation still computing at the end of its time budget is a 503 with
/// `Retry-After` pointing at the job endpoint, counted in `/metrics`.
#[tokio::test]
async fn a_triangulation_over_its_time_budget_is_503() {
    let app = TestApp::spawn_with(Store::File, |c| {
        c.limits.triangulate_time_budget = Duration::from_nanos(1);
    })
    .await;
    for points in [1, 5000] {
        let response = app.post_triangulate(&two_view_request(points)).await;
        assert_eq!(response.headers()["retry-after"], "5");
        let body = problem(response, 503).await;
        assert_eq!(body["type"], "/problems/time-budget-exceeded");
        assert!(
            body["detail"]
                .as_str()
                .unwrap()
                .contains("POST /v1/triangulations"),
            "{body}"
        );
    }
    let metrics = app.get_metrics().await.text().await.unwrap();
    assert!(
        metrics.contains("\ntrilab_triangulate_time_budget_exceeded_total 2\n"),
        "{metrics}"
    );
    let budget = app.budget.clone().unwrap();
    assert_eq!(budget.in_flight(), 0, "the points returned to the budget");
}
