#![no_main]
//! Fuzz target `map_toml`: see `ftrnav_tests::fuzz::map_toml`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    ftrnav_tests::fuzz::map_toml(data);
});
