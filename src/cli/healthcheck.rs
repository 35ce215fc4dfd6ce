//! `trilab healthcheck`: exit 0 when a running server answers `GET /health` with 2xx.
//!
//! For container healthchecks (the Docker image has no curl): one HTTP/1.1 request over a
//! plain TCP connection, bounded by a timeout.

use std::net::{IpAddr, Ipv4Addr, Ipv6Addr, SocketAddr};
use std::time::Duration;

use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

use crate::cli::output::CliError;

/// Address asked when neither `--url` nor `TRILAB_BIND` says otherwise.
const DEFAULT_BIND: SocketAddr = SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), 8080);
/// Enough for a status line and headers; the body is not read.
const MAX_RESPONSE_HEAD: u64 = 16 * 1024;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// URL to ask (http only). Default: /health on the loopback address of the port that
    /// TRILAB_BIND names, else http://127.0.0.1:8080/health.
    #[arg(long)]
    url: Option<String>,
    /// Seconds to wait for the whole exchange.
    #[arg(long, default_value_t = 3)]
    timeout_secs: u64,
}

pub fn run(args: Args) -> Result<(), CliError> {
    let url = match args.url {
        Some(url) => url,
        None => default_url(std::env::var("TRILAB_BIND").ok().as_deref())?,
    };
    let target = Target::parse(&url)?;
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    let timeout = Duration::from_secs(args.timeout_secs);
    let status = runtime
        .block_on(async { tokio::time::timeout(timeout, get_status(&target)).await })
        .map_err(|_| format!("no answer from {url} within {}s", args.timeout_secs))??;
    if (200..300).contains(&status) {
        println!("healthy: {url} answered {status}");
        Ok(())
    } else {
        Err(format!("unhealthy: {url} answered {status}").into())
    }
}

/// `/health` on the address the server binds, with an unspecified IP (0.0.0.0, ::) replaced by
/// the loopback address of the same family.
fn default_url(bind: Option<&str>) -> Result<String, CliError> {
    let mut addr = match bind {
        Some(bind) => bind
            .parse::<SocketAddr>()
            .map_err(|e| format!("TRILAB_BIND: not an address:port ({bind}): {e}"))?,
        None => DEFAULT_BIND,
    };
    if addr.ip().is_unspecified() {
        addr.set_ip(match addr.ip() {
            IpAddr::V4(_) => IpAddr::V4(Ipv4Addr::LOCALHOST),
            IpAddr::V6(_) => IpAddr::V6(Ipv6Addr::LOCALHOST),
        });
    }
    Ok(format!("http://{addr}/health"))
}

/// The parts of an `http://authority/path` URL that the request needs.
#[derive(Debug, PartialEq)]
struct Target {
    /// `host:port`, also sent as the Host header.
    authority: String,
    path: String,
}

impl Target {
    fn parse(url: &str) -> Result<Self, CliError> {
        let rest = url
            .strip_prefix("http://")
            .ok_or_else(|| format!("--url: only http:// URLs are supported, got {url}"))?;
        let (authority, path) = match rest.find('/') {
            Some(slash) => (&rest[..slash], &rest[slash..]),
            None => (rest, "/"),
        };
        if authority.is_empty() {
            return Err(format!("--url: no host in {url}").into());
        }
        // "[::1]" has colons but no port; "[::1]:81" and "host:81" have one.
        let has_port = authority
            .rsplit_once(':')
            .is_some_and(|(_, port)| !port.contains(']'));
        let authority = if has_port {
            authority.to_owned()
        } else {
            format!("{authority}:80")
        };
        Ok(Self {
            authority,
            path: path.to_owned(),
        })
    }
}

async fn get_status(target: &Target) -> Result<u16, CliError> {
    let mut stream = TcpStream::connect(&target.authority)
        .await
        .map_err(|e| format!("cannot connect to {}: {e}", target.authority))?;
    let request = format!(
        "GET {} HTTP/1.1\r\nHost: {}\r\nUser-Agent: trilab-healthcheck\r\nConnection: close\r\n\r\n",
        target.path, target.authority
    );
    stream.write_all(request.as_bytes()).await?;
    let mut head = Vec::new();
    let mut limited = stream.take(MAX_RESPONSE_HEAD);
    let mut chunk = [0u8; 1024];
    while !head.windows(2).any(|w| w == b"\r\n") {
        let n = limited.read(&mut chunk).await?;
        if n == 0 {
            break;
        }
        head.extend_from_slice(&chunk[..n]);
    }
    parse_status_line(&head)
}

/// The status code of `HTTP/1.x NNN reason`.
fn parse_status_line(head: &[u8]) -> Result<u16, CliError> {
    let line_end = head
        .windows(2)
        .position(|w| w == b"\r\n")
        .unwrap_or(head.len());
    let line = String::from_utf8_lossy(&head[..line_end]);
    let mut parts = line.split_whitespace();
    match (parts.next(), parts.next().map(str::parse::<u16>)) {
        (Some(version), Some(Ok(status))) if version.starts_with("HTTP/1.") => Ok(status),
        _ => Err(format!(
            "not an HTTP response: {:?}",
            line.chars().take(80).collect::<String>()
        )
        .into()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tokio::net::TcpListener;

    #[test]
    fn default_url_follows_the_bind_port_on_loopback() {
        assert_eq!(default_url(None).unwrap(), "http://127.0.0.1:8080/health");
        assert_eq!(
            default_url(Some("0.0.0.0:9000")).unwrap(),
            "http://127.0.0.1:9000/health"
        );
        assert_eq!(
            default_url(Some("[::]:9000")).unwrap(),
            "http://[::1]:9000/health"
        );
        assert_eq!(
            default_url(Some("10.1.2.3:81")).unwrap(),
            "http://10.1.2.3:81/health"
        );
        let error = default_url(Some("localhost")).unwrap_err().to_string();
        assert!(
            error.starts_with("TRILAB_BIND: not an address:port"),
            "{error}"
        );
    }

    #[test]
    fn target_parses_authority_and_path() {
        let parse = |url| Target::parse(url).unwrap();
        assert_eq!(
            parse("http://127.0.0.1:8080/health"),
            Target {
                authority: "127.0.0.1:8080".into(),
                path: "/health".into()
            }
        );
        assert_eq!(
            parse("http://example.org"),
            Target {
                authority: "example.org:80".into(),
                path: "/".into()
            }
        );
        assert_eq!(parse("http://[::1]/x").authority, "[::1]:80");
        assert_eq!(parse("http://[::1]:81/x").authority, "[::1]:81");
        let error = Target::parse("https://example.org/")
            .unwrap_err()
            .to_string();
        assert_eq!(
            error,
            "--url: only http:// URLs are supported, got https://example.org/"
        );
        assert!(Target::parse("http:///health").is_err());
    }

    #[test]
    fn status_line_is_parsed_or_rejected() {
        assert_eq!(
            parse_status_line(b"HTTP/1.1 200 OK\r\nx: y\r\n").unwrap(),
            200
        );
        assert_eq!(
            parse_status_line(b"HTTP/1.0 503 Service Unavailable\r\n").unwrap(),
            503
        );
        assert!(parse_status_line(b"SSH-2.0-OpenSSH_9.2\r\n").is_err());
        assert!(parse_status_line(b"").is_err());
    }

    /// A one-shot server answering the first request with `response`, and the request it got.
    async fn serve_once(response: &'static str) -> (Target, tokio::task::JoinHandle<String>) {
        let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
        let authority = listener.local_addr().unwrap().to_string();
        let server = tokio::spawn(async move {
            let (mut socket, _) = listener.accept().await.unwrap();
            let mut request = vec![0u8; 1024];
            let n = socket.read(&mut request).await.unwrap();
            socket.write_all(response.as_bytes()).await.unwrap();
            String::from_utf8_lossy(&request[..n]).into_owned()
        });
        (
            Target {
                authority,
                path: "/health".into(),
            },
            server,
        )
    }

    #[tokio::test]
    async fn get_status_sends_a_get_and_reads_the_status() {
        let (target, server) = serve_once("HTTP/1.1 200 OK\r\ncontent-length: 2\r\n\r\nok").await;
        assert_eq!(get_status(&target).await.unwrap(), 200);
        let request = server.await.unwrap();
        assert!(request.starts_with("GET /health HTTP/1.1\r\n"), "{request}");
        assert!(request.contains(&format!("Host: {}\r\n", target.authority)));

        let (target, _) = serve_once("HTTP/1.1 503 Service Unavailable\r\n\r\n").await;
        assert_eq!(get_status(&target).await.unwrap(), 503);
    }

    #[tokio::test]
    async fn get_status_fails_without_a_server() {
        let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
        let authority = listener.local_addr().unwrap().to_string();
        drop(listener);
        let target = Target {
            authority,
            path: "/health".into(),
        };
        let error = get_status(&target).await.unwrap_err().to_string();
        assert!(error.starts_with("cannot connect to 127.0.0.1:"), "{error}");
    }

    #[test]
    fn run_gives_up_on_a_server_that_never_answers() {
        // The kernel accepts the connection into the backlog; nobody reads or writes.
        let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        let url = format!("http://{}/health", listener.local_addr().unwrap());
        let args = Args {
            url: Some(url.clone()),
            timeout_secs: 1,
        };
        let error = run(args).unwrap_err().to_string();
        assert_eq!(error, format!("no answer from {url} within 1s"));
    }

    #[tokio::test]
    async fn run_reports_a_non_2xx_status_as_unhealthy() {
        let (target, _) = serve_once("HTTP/1.1 500 Internal Server Error\r\n\r\n").await;
        let url = format!("http://{}/health", target.authority);
        let args = Args {
            url: Some(url.clone()),
            timeout_secs: 2,
        };
        let error = tokio::task::spawn_blocking(move || run(args).unwrap_err().to_string())
            .await
            .unwrap();
        assert_eq!(error, format!("unhealthy: {url} answered 500"));
    }
}
