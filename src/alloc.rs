//! The process's allocator: the system's, with every allocation counted for the memory budget
//! (`mirrorball_core::memory`), so that a large buffer is refused before it is asked for when
//! what the process already holds and the buffer together would pass `--max-memory`.

use std::alloc::{GlobalAlloc, Layout, System};

/// The system allocator, reporting every allocation and free to the memory budget.
pub struct Counting;

// SAFETY: every call is passed to the system allocator unchanged; the counters are atomics.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = System.alloc(layout);
        if !p.is_null() {
            mirrorball_core::memory::note_alloc(layout.size());
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = System.alloc_zeroed(layout);
        if !p.is_null() {
            mirrorball_core::memory::note_alloc(layout.size());
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout);
        mirrorball_core::memory::note_free(layout.size());
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = System.realloc(ptr, layout, new_size);
        if !p.is_null() {
            mirrorball_core::memory::note_free(layout.size());
            mirrorball_core::memory::note_alloc(new_size);
        }
        p
    }
}
