//! A global allocator that counts every allocation and reallocation of the process (every
//! thread's), shared by `tests/skinning_alloc.rs` and the skinning example's frame loop (each
//! binary that includes this module gets it as its `#[global_allocator]`). While
//! [`watch`] is on, the first allocation also records its backtrace ([`first_seen`]), so a
//! failing zero-allocation test says where the allocation came from.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

/// Counts allocations, then forwards to the system allocator.
pub struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);
static WATCH: AtomicBool = AtomicBool::new(false);
static FIRST: Mutex<Option<String>> = Mutex::new(None);

thread_local! {
    /// Set while this thread records a backtrace (whose own allocations are not counted).
    static TRACING: Cell<bool> = const { Cell::new(false) };
}

/// Allocations and reallocations so far.
pub fn allocations() -> usize {
    ALLOCS.load(Ordering::Relaxed)
}

/// Starts (clearing what was recorded) or stops recording the first allocation's backtrace.
#[allow(dead_code, reason = "used by the test, not by the example")]
pub fn watch(on: bool) {
    if on {
        *FIRST
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner) = None;
    }
    WATCH.store(on, Ordering::SeqCst);
}

/// The backtrace of the first allocation while [`watch`] was on, if there was one.
#[allow(dead_code, reason = "used by the test, not by the example")]
pub fn first_seen() -> Option<String> {
    FIRST
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .clone()
}

/// Counts one allocation and, when watched, records where the first one came from (not
/// counting the recording's own).
fn count() {
    if TRACING.with(Cell::get) {
        return;
    }
    ALLOCS.fetch_add(1, Ordering::Relaxed);
    if WATCH.swap(false, Ordering::SeqCst) {
        TRACING.with(|t| t.set(true));
        let bt = std::backtrace::Backtrace::force_capture().to_string();
        let thread = std::thread::current().name().unwrap_or("?").to_string();
        *FIRST
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner) =
            Some(format!("on thread {thread}:\n{bt}"));
        TRACING.with(|t| t.set(false));
    }
}

// SAFETY: forwards to the system allocator unchanged; the counter has no effect on memory.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        count();
        // SAFETY: the caller's contract is passed on unchanged.
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        count();
        // SAFETY: as above.
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;
