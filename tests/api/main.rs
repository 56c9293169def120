//! Black-box tests of the HTTP API: a real server on 127.0.0.1, a real SQLite file in a
//! temporary directory, a reqwest client.

mod bad_input;
mod crash;
mod demo;
mod equivalence;
mod flow;
mod helpers;
mod openapi;
mod plan;
mod relocalise;
mod sim_frames;
