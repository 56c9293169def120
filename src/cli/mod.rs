//! One file per subcommand: argument parsing and printing; the work happens in the library.

/// `println!` that returns the write error instead of panicking (stdout closed by `| head`).
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)
    }};
}

/// `print!` that returns the write error instead of panicking.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        write!(std::io::stdout().lock(), $($arg)*)
    }};
}

pub mod dataset;
pub mod demo;
pub mod eval;
pub mod filter;
pub mod plan;
pub mod run;
pub mod sensors;
pub mod serve;
pub mod signature;
pub mod sim;
