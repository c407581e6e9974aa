//! # neuromotor-testkit
//!
//! Test support shared by the workspace's allocation tests: linking this crate installs a
//! global allocator that counts, per thread, every allocation and reallocation, so a test can
//! show that a step allocates nothing after set-up while other tests run in parallel.
//!
//! ```
//! let v: Vec<f64> = Vec::with_capacity(8);
//! let n = neuromotor_testkit::allocations(|| {
//!     let _ = v.len();
//! });
//! assert_eq!(n, 0);
//! assert_eq!(neuromotor_testkit::allocations(|| drop(vec![1.0; 3])), 1);
//! ```

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded unchanged to the system allocator; counting touches only a
// thread-local cell, which allocates nothing.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        COUNT.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        COUNT.with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations (and reallocations) this thread makes while `f` runs.
pub fn allocations(f: impl FnOnce()) -> usize {
    let before = COUNT.with(|c| c.get());
    f();
    COUNT.with(|c| c.get()) - before
}
