#![no_main]
//! Fuzz target `barn_path`: see `ftrnav_tests::fuzz::barn_path`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    ftrnav_tests::fuzz::barn_path(data);
});
