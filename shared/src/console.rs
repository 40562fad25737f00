//! Standard output and error written without panicking. `print!` and `eprint!` panic when their
//! stream cannot be written (a closed pipe, a log on a full disk), which turns a lost line into an
//! abort with exit status 101; these return the error (output a command exists to print) or drop
//! the line (a note to the operator).

use std::io::Write;

/// Write `text` to standard output and flush it; the error names the stream.
pub fn print_out(text: &str) -> Result<(), String> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(|e| format!("cannot write standard output: {e}"))
}

/// Write `text` to standard error; a line that cannot be written is lost, nothing else.
pub fn print_err(text: &str) {
    let mut err = std::io::stderr().lock();
    let _ = err.write_all(text.as_bytes()).and_then(|()| err.flush());
}

/// `eprintln!` that never panics: the line goes to standard error if it can (see [`print_err`]).
#[macro_export]
macro_rules! note {
    ($($arg:tt)*) => {
        $crate::console::print_err(&format!("{}\n", format_args!($($arg)*)))
    };
}
