#![no_main]
//! Fuzz target `movingai_scen`: see `ftrnav_tests::fuzz::movingai_scen`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    ftrnav_tests::fuzz::movingai_scen(data);
});
