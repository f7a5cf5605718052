//! SFD benchmarks (divan): exact FEM solve at the default mesh, fast force + Jacobian, fast-table build.
//! States are the reference problems of `tests/sfd_fast.rs` (random ε ≤ 0.9, any direction).

use divan::{Bencher, black_box};
use gearsfd::sfd::*;

fn main() {
    divan::main();
}

fn states(n: usize, c: f64) -> Vec<[f64; 4]> {
    // SplitMix64 as in the tests
    let mut s: u64 = 0x5fd_2024;
    let mut u = move || {
        s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            let (eps, phi, dir, v) =
                (0.9 * u(), std::f64::consts::TAU * u(), std::f64::consts::TAU * u(), 0.01 + u());
            [eps * c * phi.cos(), eps * c * phi.sin(), v * dir.cos(), v * dir.sin()]
        })
        .collect()
}

#[divan::bench(args = [Cavitation::FullFilm, Cavitation::Gumbel, Cavitation::Reynolds])]
fn exact_force_default_mesh(b: Bencher, cav: Cavitation) {
    let p = SfdParams { cavitation: cav, mode: EvaluatorMode::Exact, ..SfdParams::default() };
    let Ok(mut m) = SfdForceModel::new(&p) else { return };
    let st = states(64, p.clearance_m);
    let mut k = 0;
    b.bench_local(|| {
        let s = st[k % st.len()];
        k += 1;
        black_box(m.force(s[0], s[1], s[2], s[3]).ok())
    });
}

#[divan::bench(args = [Cavitation::FullFilm, Cavitation::Gumbel])]
fn exact_force_and_jacobian_default_mesh(b: Bencher, cav: Cavitation) {
    let p = SfdParams { cavitation: cav, mode: EvaluatorMode::Exact, ..SfdParams::default() };
    let Ok(mut m) = SfdForceModel::new(&p) else { return };
    let st = states(64, p.clearance_m);
    let mut k = 0;
    b.bench_local(|| {
        let s = st[k % st.len()];
        k += 1;
        black_box(m.force_and_jacobian(s[0], s[1], s[2], s[3]).ok())
    });
}

/// 1000 fast force + Jacobian evaluations per iteration (divide the median by 1000).
#[divan::bench(args = [Cavitation::FullFilm, Cavitation::Gumbel])]
fn fast_force_and_jacobian_x1000(b: Bencher, cav: Cavitation) {
    let p = SfdParams { cavitation: cav, ..SfdParams::default() };
    let Ok(mut m) = SfdForceModel::new(&p) else { return };
    let st = states(1000, p.clearance_m);
    b.bench_local(|| {
        for s in &st {
            black_box(m.force_and_jacobian(s[0], s[1], s[2], s[3]).ok());
        }
    });
}

#[divan::bench(args = [Cavitation::FullFilm, Cavitation::Gumbel], sample_count = 10)]
fn fast_table_build(b: Bencher, cav: Cavitation) {
    let p = SfdParams { cavitation: cav, ..SfdParams::default() };
    b.bench_local(|| black_box(SfdForceModel::new(&p).ok()));
}
