//! sin and cos of a phase given in turns, for the mesh excitation.
//!
//! The argument is reduced exactly by whole turns first (u − round(u)), so the cost and accuracy do not degrade
//! as the simulated time grows; then to an octant by multiples of π/2 (Cody & Waite, *Software Manual for the
//! Elementary Functions*, 1980, with the two-part π/2 of fdlibm `e_rem_pio2.c`), and evaluated with the
//! minimax kernels of fdlibm `k_sin.c` / `k_cos.c` (Sun Microsystems, 1993; error < 1 ulp on [−π/4, π/4]).

#![allow(clippy::excessive_precision)] // the constants as printed in fdlibm

const PIO2_1: f64 = 1.570_796_326_734_125_614_17; // first 33 bits of π/2
const PIO2_1T: f64 = 6.077_100_506_506_192_249_32e-11; // π/2 − PIO2_1
const S: [f64; 6] = [
    -1.666_666_666_666_663_243_48e-01,
    8.333_333_333_322_489_461_24e-03,
    -1.984_126_982_985_794_931_34e-04,
    2.755_731_370_707_006_767_89e-06,
    -2.505_076_025_340_686_341_95e-08,
    1.589_690_995_211_550_102_21e-10,
];
const C: [f64; 6] = [
    4.166_666_666_666_660_190_37e-02,
    -1.388_888_888_887_410_957_49e-03,
    2.480_158_728_947_672_941_78e-05,
    -2.755_731_435_139_066_330_35e-07,
    2.087_572_321_298_174_827_90e-09,
    -1.135_964_755_778_819_482_65e-11,
];

#[inline(always)]
fn kernel(r: f64) -> (f64, f64) {
    let z = r * r;
    let sp = S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * S[5])));
    let s = r + r * z * (S[0] + z * sp);
    let cp = C[0] + z * (C[1] + z * (C[2] + z * (C[3] + z * (C[4] + z * C[5]))));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    // fdlibm k_cos.c: w + (((1 − w) − hz) + z²·cp) recovers the bits lost in 1 − hz
    let c = w + (((1.0 - w) - hz) + z * z * cp);
    (s, c)
}

/// (sin 2πu, cos 2πu) for a phase `u` in turns.
#[inline]
pub fn sin_cos_turns(u: f64) -> (f64, f64) {
    let f = u - u.round(); // exact: |f| ≤ 1/2
    let x = std::f64::consts::TAU * f; // |x| ≤ π
    let k = (x * std::f64::consts::FRAC_2_PI).round(); // quadrant, −2 … 2
    let r = (x - k * PIO2_1) - k * PIO2_1T;
    let (s, c) = kernel(r);
    match k as i32 {
        0 => (s, c),
        1 => (c, -s),
        -1 => (-c, s),
        _ => (-s, -c), // ±2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_std_to_a_few_ulp_over_many_turns() {
        let mut worst = 0.0f64;
        for i in 0..200_000 {
            let u = (i as f64) * 0.618_033_988_749_894_9 - 50_000.0 + (i as f64 * 1e-7);
            let (s, c) = sin_cos_turns(u);
            let f = u - u.round();
            let (se, ce) = (std::f64::consts::TAU * f).sin_cos();
            worst = worst.max((s - se).abs()).max((c - ce).abs());
        }
        assert!(worst < 4.0 * f64::EPSILON, "worst deviation {worst:e}");
        // exact quadrant points
        assert_eq!(sin_cos_turns(0.0), (0.0, 1.0));
        let (s, c) = sin_cos_turns(0.25);
        assert!((s - 1.0).abs() < 1e-16 && c.abs() < 1e-16);
        let (s, c) = sin_cos_turns(-0.5);
        assert!(s.abs() < 1e-15 && (c + 1.0).abs() < 1e-16);
    }
}
