//! # guppy-alloc-count
//!
//! The one counting allocator of guppy-control's tests. A test binary installs it,
//!
//! ```ignore
//! #[global_allocator]
//! static GLOBAL: guppy_alloc_count::CountingAllocator = guppy_alloc_count::CountingAllocator;
//! ```
//!
//! and reads [`Counts`] around the code under test with [`counts`] or [`measure`]: the
//! allocations (reallocations included) and frees made on the calling thread, and the
//! process's live and peak heap bytes (every thread), so a no-allocation test sees exactly
//! what the control thread does and a bounded-memory test sees the high-water mark of a
//! reader. It forwards to the system allocator and only counts; the counters are atomics and
//! const-initialised thread locals, so counting itself never allocates.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A global allocator that forwards to [`System`] and counts.
#[derive(Clone, Copy, Debug, Default)]
pub struct CountingAllocator;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
    static FREES: Cell<u64> = const { Cell::new(0) };
}

static LIVE_BYTES: AtomicUsize = AtomicUsize::new(0);
static PEAK_BYTES: AtomicUsize = AtomicUsize::new(0);

fn bump(counter: &'static std::thread::LocalKey<Cell<u64>>) {
    // A thread being torn down has no locals left; its last frees go uncounted.
    let _ = counter.try_with(|count| count.set(count.get() + 1));
}

fn grew(bytes: usize) {
    let live = LIVE_BYTES.fetch_add(bytes, Ordering::Relaxed) + bytes;
    PEAK_BYTES.fetch_max(live, Ordering::Relaxed);
}

fn shrank(bytes: usize) {
    LIVE_BYTES.fetch_sub(bytes, Ordering::Relaxed);
}

// SAFETY: forwards every call to the system allocator with the caller's arguments; the
// counting around it touches only atomics and const-initialised thread locals.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        bump(&ALLOCATIONS);
        // SAFETY: same contract as the caller's.
        let ptr = unsafe { System.alloc(layout) };
        if !ptr.is_null() {
            grew(layout.size());
        }
        ptr
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        bump(&ALLOCATIONS);
        // SAFETY: same contract as the caller's.
        let ptr = unsafe { System.alloc_zeroed(layout) };
        if !ptr.is_null() {
            grew(layout.size());
        }
        ptr
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        bump(&FREES);
        shrank(layout.size());
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }

    // Counted by what the block grew or shrank by: glibc moves a large block by remapping
    // it, not by holding two copies.
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        bump(&ALLOCATIONS);
        // SAFETY: same contract as the caller's.
        let new = unsafe { System.realloc(ptr, layout, new_size) };
        if !new.is_null() {
            if new_size >= layout.size() {
                grew(new_size - layout.size());
            } else {
                shrank(layout.size() - new_size);
            }
        }
        new
    }
}

/// What the allocator has counted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    /// Allocations and reallocations made on the calling thread.
    pub allocations: u64,
    /// Frees made on the calling thread.
    pub frees: u64,
    /// Heap bytes live in the process now.
    pub live_bytes: usize,
    /// The most heap bytes live in the process at once since the last [`reset_peak`].
    pub peak_bytes: usize,
}

impl Counts {
    /// The allocations and frees made between `before` and `self` (the byte figures are
    /// `self`'s).
    #[must_use]
    pub fn since(&self, before: &Counts) -> Counts {
        Counts {
            allocations: self.allocations - before.allocations,
            frees: self.frees - before.frees,
            ..*self
        }
    }
}

/// The counts now. Meaningful only in a binary whose global allocator is
/// [`CountingAllocator`]; elsewhere every figure stays 0.
#[must_use]
pub fn counts() -> Counts {
    Counts {
        allocations: ALLOCATIONS.with(Cell::get),
        frees: FREES.with(Cell::get),
        live_bytes: LIVE_BYTES.load(Ordering::Relaxed),
        peak_bytes: PEAK_BYTES.load(Ordering::Relaxed),
    }
}

/// Starts a new peak: from now on [`Counts::peak_bytes`] is the high-water mark above the
/// bytes live at this call.
pub fn reset_peak() {
    PEAK_BYTES.store(LIVE_BYTES.load(Ordering::Relaxed), Ordering::Relaxed);
}

/// Runs `f` and returns its result with what it counted: this thread's allocations and frees
/// during `f`, and the process's peak heap bytes during it (from a fresh peak).
pub fn measure<R>(f: impl FnOnce() -> R) -> (R, Counts) {
    reset_peak();
    let before = counts();
    let result = f();
    (result, counts().since(&before))
}
