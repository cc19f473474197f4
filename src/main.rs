//! The `jounce` command-line tool: a thin layer over the library.

// The doc comments of the command line's flags are its `--help` text, where a unit reads
// `[m/s]` as typed; rustdoc would take `[m]` for a link.
#![allow(rustdoc::broken_intra_doc_links)]

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    cli::main()
}
