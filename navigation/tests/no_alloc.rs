//! No heap allocation after construction: a counting global allocator around every
//! `handle_*` and query call over 60 s of simulation, fixes, spikes and a dropout
//! included. One test in this binary, so no other thread allocates meanwhile.

mod sim;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

use navigation::{NavConfig, Navigator};
use sim::{Setup, Sim, feed};

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn steps_fixes_and_queries_do_not_allocate() {
    let setup = Setup {
        spike_every: Some(7),
        fix_dropout: Some((30.0, 45.0)),
        dvl_dropout: Some((35.0, 40.0)),
        fix_jump: Some((45.0, [3.0, 0.0])),
        ..Setup::default()
    };
    let mut sim = Sim::new(setup);
    let mut nav = Navigator::new(&NavConfig::default()).unwrap();
    let mut during = 0;
    let mut calls = 0u64;
    while sim.next_time() <= 60.0 {
        let tick = sim.next();
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        feed(&mut nav, &tick);
        let e = nav.estimate(tick.imu.t);
        let q = nav.quality(tick.imu.t);
        while nav.poll_event().is_some() {}
        during += ALLOCATIONS.load(Ordering::Relaxed) - before;
        calls += 1;
        std::hint::black_box((e, q));
    }
    assert!(calls > 10_000);
    assert_eq!(during, 0, "allocations in {calls} ticks");
}
