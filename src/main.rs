//! `erhu`: the headless command line. Parsing and printing only; the physics lives in the
//! library.

mod cli;

fn main() -> std::process::ExitCode {
    cli::run()
}
