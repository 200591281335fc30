//! `keep_freed_memory` on glibc: blocks of a few MiB come from the heap
//! instead of their own mappings, and the heap keeps its freed top. A test
//! binary of its own with a single test, so no other test allocates
//! meanwhile (keep it the only one here).

#![cfg(all(target_os = "linux", target_env = "gnu"))]

use std::hint::black_box;

/// glibc's counts: (blocks held in their own mappings, heap bytes).
/// `mallinfo`, not `mallinfo2`, which glibc before 2.33 lacks; its `int`
/// fields hold these small counts.
fn counts() -> (usize, usize) {
    // SAFETY: `mallinfo` only reads glibc's allocator statistics.
    #[allow(unsafe_code, deprecated)]
    let info = unsafe { libc::mallinfo() };
    (info.hblks as usize, info.arena as usize)
}

#[test]
fn a_kept_process_serves_megabytes_from_its_heap_and_keeps_them() {
    // Settings from the environment would move the thresholds this test
    // relies on.
    if std::env::vars().any(|(k, _)| k.starts_with("MALLOC_") || k == "GLIBC_TUNABLES") {
        eprintln!("skipped: glibc's allocator is configured from the environment");
        return;
    }
    // By default a block of 8 MiB gets its own mapping (glibc's threshold
    // starts at 128 KiB; freeing it raises the threshold to 8 MiB).
    let (maps, _) = counts();
    let block = black_box(vec![1u8; 8 << 20]);
    assert_eq!(counts().0, maps + 1, "without the setting, 8 MiB is mapped on its own");
    drop(block);

    ftrnav_lstm::keep_freed_memory();
    // 24 MiB, above the threshold the free just set, would be mapped too.
    let maps = counts().0;
    let block = black_box(vec![1u8; 24 << 20]);
    let (maps_during, heap) = counts();
    assert_eq!(maps_during, maps, "24 MiB comes from the heap");
    assert!(heap >= 24 << 20, "the heap holds the block: {heap} bytes");
    drop(block);
    assert_eq!(counts().1, heap, "the freed top of the heap is kept, not trimmed");
}
