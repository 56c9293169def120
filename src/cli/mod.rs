//! One file per subcommand: argument parsing and printing; the work happens in the library.

pub mod dataset;
pub mod eval;
pub mod plan;
pub mod run;
pub mod sensors;
pub mod sim;
