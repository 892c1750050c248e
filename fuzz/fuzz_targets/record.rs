#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| macs_fuzz::record(data));
