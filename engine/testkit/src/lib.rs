//! Test support: a counting global allocator, for the architecture invariant "no allocation per
//! tick". A test binary installs it with
//! `#[global_allocator] static A: mocaman_testkit::CountingAllocator = mocaman_testkit::CountingAllocator;`
//! and measures with [`allocations_during`]. Counts are per thread, so tests running in parallel in
//! the same binary do not disturb each other.

#![allow(unsafe_code)] // a GlobalAlloc implementation is unsafe by definition

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

/// Forwards to the system allocator and counts allocations and reallocations of the calling thread.
pub struct CountingAllocator;

// SAFETY: every call forwards to `System` with the caller's arguments; counting has no effect on them.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// How many allocations the calling thread made while `f` ran (requires [`CountingAllocator`] to be
/// the global allocator).
pub fn allocations_during(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

/// Make a named pipe (FIFO) at `path`, for tests of readers that must refuse one rather than
/// block on it; false when `mkfifo` fails.
pub fn mkfifo(path: &std::path::Path) -> bool {
    std::process::Command::new("mkfifo")
        .arg(path)
        .status()
        .is_ok_and(|s| s.success())
}
