//! What every subcommand shares: its error type, reading a request file and writing to
//! standard output.

use std::io::Read;

use serde::de::DeserializeOwned;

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

/// Writes `bytes` to the file `out`, or to standard output without one.
pub fn write_output(out: Option<&std::path::Path>, bytes: &[u8]) -> Result<(), CliError> {
    match out {
        Some(path) => {
            std::fs::write(path, bytes).map_err(|e| format!("{}: {e}", path.display()))?;
            Ok(())
        }
        None => write_stdout(bytes),
    }
}

/// How errors name the input `path`: the path, or `<stdin>` for `-`.
pub fn input_name(path: &str) -> &str {
    if path == "-" { "<stdin>" } else { path }
}

/// The bytes of the file `path`, or of standard input for `-`; errors name `name`.
pub fn read_input(path: &str, name: &str) -> Result<Vec<u8>, CliError> {
    if path == "-" {
        let mut bytes = Vec::new();
        std::io::stdin()
            .read_to_end(&mut bytes)
            .map_err(|e| format!("{name}: {e}"))?;
        Ok(bytes)
    } else {
        Ok(std::fs::read(path).map_err(|e| format!("{name}: {e}"))?)
    }
}

/// `bytes` as JSON of `T`; errors name `name` and the position, and the field (a JSON
/// pointer) of a data error, as the API's 400 and 422 do.
pub fn parse_json<T: DeserializeOwned>(bytes: Vec<u8>, name: &str) -> Result<T, CliError> {
    let text = String::from_utf8(bytes).map_err(|e| format!("{name}: {e}"))?;
    let mut deserializer = serde_json::Deserializer::from_str(&text);
    let value = serde_path_to_error::deserialize(&mut deserializer).map_err(|error| {
        let pointer = trilab::api::extract::pointer(error.path());
        let inner = error.into_inner();
        if inner.classify() == serde_json::error::Category::Data && !pointer.is_empty() {
            format!("{name}: {pointer}: {inner}")
        } else {
            format!("{name}: {inner}")
        }
    })?;
    deserializer.end().map_err(|e| format!("{name}: {e}"))?;
    Ok(value)
}
