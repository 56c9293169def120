//! One file per subcommand: argument parsing and printing; the work happens in the library.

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
