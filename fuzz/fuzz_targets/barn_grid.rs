#![no_main]
//! Fuzz target `barn_grid`: see `ftrnav_tests::fuzz::barn_grid`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    ftrnav_tests::fuzz::barn_grid(data);
});
