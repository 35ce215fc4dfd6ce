//! What every subcommand shares: its error type and writing to standard output.

/// Errors of the CLI are reported as text; library errors convert into it.
pub type CliError = Box<dyn std::error::Error + Send + Sync>;

/// Writes `text` to standard output. A reader that went away (`trilab presets | head`)
/// ends the output quietly, where `print!` would panic on the broken pipe.
pub fn print_stdout(text: &str) -> Result<(), CliError> {
    write_stdout(text.as_bytes())
}

/// [`print_stdout`] of bytes.
pub fn write_stdout(bytes: &[u8]) -> Result<(), CliError> {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    match stdout.write_all(bytes).and_then(|()| stdout.flush()) {
        Err(error) if error.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        written => Ok(written?),
    }
}
