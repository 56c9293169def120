//! One file per subcommand: argument parsing and printing; the work happens in the library.

pub mod dataset;
pub mod filter;
pub mod sensors;
pub mod signature;
