//! `RapierWorld::step` allocates nothing of its own once the world is built (issue 13): a counting
//! global allocator (this test binary's own) counts the heap allocations of the steps of a whole
//! `panda_type01` run, free flight, impact and resting contact, with both contact laws. Allocations
//! inside calls into Rapier are counted apart (`impact_map::rapier::in_rapier_call`) and reported, not
//! asserted: rapier3d 0.36 allocates in every step (`Multibody::update_mass_matrix` builds an LU and a
//! `Vec`, the velocity solver zero-allocates its buffers, `RigidBodySet::index_mut` regrows its list of
//! modified bodies); that is upstream's, not ours.
//!
//! What may allocate by design, and is switched off or excluded here: the recording (a growing
//! buffer; `set_recording(false)`), the impact monitor's capture at a contact start (the three
//! predictions and the buffers of the 100 ms fit, once per contact start) and a completed impact report
//! (once per impact): the steps in which a contact starts or a report completes are not counted.
#![cfg(feature = "rapier")]

use impact_map::assets;
use impact_map::rapier::{ContactMode, RapierSettings, RapierWorld};
use impact_map::sim::Stop;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

struct Counting;

static COUNTING: AtomicBool = AtomicBool::new(false);

thread_local! {
    /// Whether this thread is the one whose steps are counted: the allocator is the whole binary's, and
    /// the test harness's own thread allocates now and then (4 allocations at step 30 of a CI run,
    /// counted as ours before this flag).
    static STEPPING_THREAD: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
static RAPIER_ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

/// Count one allocation: Rapier's when inside its pipeline step, else ours.
fn count() {
    if COUNTING.load(Ordering::Relaxed) && STEPPING_THREAD.try_with(|t| t.get()).unwrap_or(false) {
        if impact_map::rapier::in_rapier_call() {
            RAPIER_ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        } else {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn rapier_world_step_allocates_nothing_once_built() {
    STEPPING_THREAD.with(|t| t.set(true));
    for mode in [ContactMode::Rapier, ContactMode::HuntCrossley] {
        let sc = assets::embedded_scenario("panda_type01").unwrap();
        let mut w = RapierWorld::from_scenario(
            &sc,
            RapierSettings {
                contact: mode,
                ..Default::default()
            },
        )
        .unwrap();
        w.set_recording(false);
        let steps = (1.0 * w.settings().physics_hz) as usize;
        let (mut counted, mut allocations, mut first_step) = (0, 0, None);
        let mut contacts = 0;
        RAPIER_ALLOCATIONS.store(0, Ordering::Relaxed);
        for k in 0..steps {
            let reports_before = w.reports().len();
            ALLOCATIONS.store(0, Ordering::Relaxed);
            COUNTING.store(true, Ordering::Relaxed);
            let stop = w.step();
            COUNTING.store(false, Ordering::Relaxed);
            let n = ALLOCATIONS.load(Ordering::Relaxed);
            let stop = stop.unwrap();
            contacts += usize::from(stop.is_some());
            if w.reports().len() != reports_before || matches!(stop, Some(Stop::ContactStarted(_)))
            {
                continue; // the monitor's capture or a completed report: once per contact start
            }
            counted += 1;
            if n > 0 {
                allocations += n;
                first_step.get_or_insert((k, n));
            }
        }
        println!(
            "{mode:?}: {counted} steps counted, {allocations} allocations of ours (first at {first_step:?}), {} inside Rapier ({:.1} per step), {contacts} contact events, {} reports",
            RAPIER_ALLOCATIONS.load(Ordering::Relaxed),
            RAPIER_ALLOCATIONS.load(Ordering::Relaxed) as f64 / steps as f64,
            w.reports().len()
        );
        assert!(contacts >= 1, "{mode:?}: the run has its impact");
        assert_eq!(w.reports().len(), 1, "{mode:?}: the impact's report");
        assert_eq!(
            allocations, 0,
            "{mode:?}: our code allocated; first allocating step (index, count) {first_step:?}"
        );
    }
}
