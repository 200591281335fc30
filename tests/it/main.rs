//! ftrnav integration tests, one module per area.

mod determinism;
mod engine;
mod maps;
