//! For the unit tests only: a global allocator that tracks, per thread, the bytes live and
//! their peak, so a test can show that a pipeline's memory does not grow with its run's length
//! (the other tests, running in parallel on their own threads, do not disturb it).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Tracking;

thread_local! {
    static LIVE: Cell<i64> = const { Cell::new(0) };
    static PEAK: Cell<i64> = const { Cell::new(0) };
}

fn add(bytes: i64) {
    // `try_with`: the allocator may run while this thread's locals are being torn down.
    let _ = LIVE.try_with(|l| {
        let v = l.get() + bytes;
        l.set(v);
        let _ = PEAK.try_with(|p| p.set(p.get().max(v)));
    });
}

unsafe impl GlobalAlloc for Tracking {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        add(layout.size() as i64);
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        add(layout.size() as i64);
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        add(new_size as i64 - layout.size() as i64);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        add(-(layout.size() as i64));
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static TRACKING: Tracking = Tracking;

/// The peak of this thread's live heap bytes while `f` runs, above what was live when it
/// started, and `f`'s result.
pub(crate) fn peak_bytes_in<T>(f: impl FnOnce() -> T) -> (i64, T) {
    let start = LIVE.with(Cell::get);
    let saved = PEAK.with(|p| p.replace(start));
    let out = f();
    let peak = PEAK.with(|p| p.replace(saved.max(p.get())));
    (peak - start, out)
}
