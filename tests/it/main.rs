//! ftrnav integration tests, one module per area.
