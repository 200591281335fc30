#![no_main]
//! Fuzz target `ros_yaml`: see `ftrnav_tests::fuzz::ros_yaml`.

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    ftrnav_tests::fuzz::ros_yaml(data);
});
