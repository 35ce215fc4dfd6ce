//! The reproduction report's generated files (docs/reproduction/) are exactly what
//! `trilab report` produces from the presets: a committed figure or table whose data no
//! longer matches the code fails here.

use std::process::Command;

#[test]
fn committed_report_figures_and_tables_match_what_trilab_report_produces() {
    let output = Command::new(env!("CARGO_BIN_EXE_trilab"))
        .args(["report", "--check", "--out-dir", "docs/reproduction"])
        .output()
        .expect("trilab runs");
    assert!(
        output.status.success(),
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
}
