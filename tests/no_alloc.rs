//! No allocation in the step loop (house style §8): a counting global allocator around integrations of the
//! gear model with both steppers, and around RHS + Jacobian evaluations.
#![allow(clippy::unwrap_used, clippy::expect_used, unsafe_code)] // unsafe: the counting allocator only
use gearsfd::integrate::{Dopri5, Jacobian, Limits, OdeSystem, Rk4, State, Tolerances, integrate};
use gearsfd::model::{DIM, GearParams, GearRotor, LinearDamper};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;
thread_local! {
    // Per thread: the test harness's other threads may allocate while this test runs.
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn allocs() -> usize {
    ALLOCS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // `try_with`: no count while the thread-local is being torn down
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn integration_and_jacobian_do_not_allocate() {
    let p = GearParams::default();
    let mut m = GearRotor::new(
        &p,
        9000.0,
        [
            Some(Box::new(LinearDamper { damping_n_s_m: 3000.0 })),
            Some(Box::new(LinearDamper { damping_n_s_m: 3000.0 })),
        ],
    );
    let mut y = m.static_state();
    y[13] += 4.0; // contact loss on the way
    let period = m.period();
    let mut rk = Rk4::with_steps_per_period(DIM, period, 80).unwrap();
    let mut dp = Dopri5::new(DIM, Tolerances::default()).unwrap();
    let mut st = State::new(0.0, y.to_vec());
    let mut st2 = st.clone();
    let mut dy = [0.0; DIM];
    let mut jac = [0.0; DIM * DIM];
    let before = allocs();
    integrate(&mut m, &mut rk, &mut st, 50.0 * period, &Limits::default(), &mut ()).unwrap();
    integrate(&mut m, &mut dp, &mut st2, 50.0 * period, &Limits::default(), &mut ()).unwrap();
    for k in 0..100 {
        m.rhs(k as f64, &st.y, &mut dy).unwrap();
        m.jacobian(k as f64, &st.y, &mut jac).unwrap();
    }
    let after = allocs();
    assert_eq!(after - before, 0, "allocations inside the step loop");
    // the counter does count
    let v = std::hint::black_box(vec![1u8; 64]);
    assert_eq!(allocs(), after + 1, "{}", v.len());
    assert!(st.t > 49.0 * period && st2.t > 49.0 * period);
}
