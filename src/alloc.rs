//! The process's allocator: the system's, with every allocation counted for the memory budget
//! (`mirrorball_core::memory`), so that a large buffer is refused before it is asked for when
//! what the process already holds and the buffer together would pass `--max-memory`.
//!
//! On Linux, large buffers (images, maps) come straight from the kernel ([`tune`]), and those
//! of 4 to 64 MB are marked for transparent huge pages: a 2048 x 1024 float image is then 16
//! page faults instead of 8,192.

use std::alloc::{GlobalAlloc, Layout, System};

/// The system allocator, reporting every allocation and free to the memory budget.
pub struct Counting;

/// Buffers from this size up to [`HUGE_MAX`] are asked to be backed by huge pages. Larger ones
/// are not: the kernel compacting memory for hundreds of megabytes of huge pages made an
/// 8192 x 4096 conversion slower (read 0.9 s against 0.6 s), while for a 2048 x 1024 one the
/// huge pages of its 4-32 MB buffers save a quarter of the time.
#[cfg(target_os = "linux")]
const HUGE: usize = 4 << 20;
#[cfg(target_os = "linux")]
const HUGE_MAX: usize = 64 << 20;

/// Free memory a heap keeps before it hands some back to the kernel. With the `mmap`
/// threshold fixed, glibc's default is 128 KiB: the scratch buffers of a render's bands (a few
/// hundred KiB each, freed band after band) went back to the kernel and came back as fresh
/// pages to clear, every band.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
const TRIM: usize = 64 << 20;

/// Has the core's zeroed texel buffers come zeroed from the allocator. Sets glibc's
/// threshold for serving allocations by `mmap` to 1 MiB and keeps it there
/// (glibc otherwise raises it to the size of the last large block freed, then serves blocks
/// that large from its heap and zeroes them by hand), and lets a heap keep up to [`TRIM`] of
/// free memory. Called first thing in `main`.
pub fn tune() {
    // zeroed texel buffers straight from the allocator (calloc: fresh pages, no pass of zeros)
    mirrorball_core::set_zeroed_texels(bytemuck::zeroed_vec::<glam::Vec4>);
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets a tunable of the allocator; called before any thread starts.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 1 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, TRIM as libc::c_int);
    }
}

/// Asks the kernel for huge pages under the `size` bytes at `p` (a hint; errors are ignored).
#[inline]
fn advise(p: *mut u8, size: usize) {
    #[cfg(target_os = "linux")]
    if (HUGE..=HUGE_MAX).contains(&size) {
        let page = 4096usize;
        let start = (p as usize).next_multiple_of(page);
        let end = (p as usize + size) & !(page - 1);
        if end > start {
            // SAFETY: the range lies inside the block just allocated; madvise only hints.
            unsafe {
                libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = (p, size);
}

// SAFETY: every call is passed to the system allocator unchanged; the counters are atomics.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = System.alloc(layout);
        if !p.is_null() {
            mirrorball_core::memory::note_alloc(layout.size());
            advise(p, layout.size());
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = System.alloc_zeroed(layout);
        if !p.is_null() {
            mirrorball_core::memory::note_alloc(layout.size());
            advise(p, layout.size());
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
            advise(p, new_size);
        }
        p
    }
}
