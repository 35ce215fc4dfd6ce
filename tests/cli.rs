//! The `trilab` binary's output commands end quietly when their reader goes away, as
//! `trilab openapi | head` does, instead of panicking on the broken pipe.

use std::io::Read;
use std::process::{Command, Stdio};

/// Runs `trilab args`, reads the first bytes of its output, closes the pipe, and returns
/// the exit status and standard error.
fn read_head_then_close(args: &[&str]) -> (std::process::ExitStatus, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_trilab"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("trilab starts");
    let mut head = [0u8; 16];
    child
        .stdout
        .take()
        .expect("stdout piped")
        .read_exact(&mut head)
        .expect("trilab writes at least 16 bytes");
    // the read end is dropped here: the rest of the output meets a closed pipe
    let output = child.wait_with_output().expect("trilab exits");
    (
        output.status,
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

#[test]
fn output_larger_than_a_pipe_buffer_to_a_closed_reader_exits_cleanly() {
    // the OpenAPI document (~145 kB) and a 100-trial sweep's result (~1 MB) exceed the
    // 64 kB pipe buffer, so the write after the reader left fails with EPIPE
    for args in [
        &["openapi"][..],
        &["run", "fig3-position", "--trials", "100", "--quiet"],
    ] {
        let (status, stderr) = read_head_then_close(args);
        assert!(
            status.success(),
            "trilab {args:?}: {status}, stderr: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "trilab {args:?}: {stderr}");
    }
}
