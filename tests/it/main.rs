//! ftrnav integration tests, one module per area.

mod collect;
mod determinism;
mod engine;
mod fuzz;
mod maps;
