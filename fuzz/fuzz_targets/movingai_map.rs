#![no_main]
//! Fuzz target `movingai_map`: see `ftrnav_tests::fuzz::movingai_map`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    ftrnav_tests::fuzz::movingai_map(data);
});
