//! Shared helpers for the integration tests.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

/// SplitMix64 (Steele, Lea & Flood, OOPSLA 2014), the reference `splitmix64.c` constants: a small
/// deterministic generator for property tests.
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [a, b).
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }
}

use gearsfd::case::stability::{StabilityOptions, StabilityReport, analyse_case};
use gearsfd::case::{CaseResult, CaseSink, CaseSpec, Completion, Interrupt, Setup, run_case};
use gearsfd::config::RunConfig;
use gearsfd::vocab::DamperKind;

/// One case of `cfg` at `speed` with `damper`, from the configured start, streamed to `sink`.
pub fn simulate(
    cfg: &RunConfig,
    setup: &Setup,
    speed: f64,
    damper: DamperKind,
    sink: &mut dyn CaseSink,
) -> CaseResult {
    let mut spec = CaseSpec::single(cfg, setup, speed);
    spec.damper = damper;
    match run_case(cfg, setup, &spec, sink, &Interrupt::never()).unwrap() {
        Completion::Done(r) => r,
        Completion::Interrupted => panic!("not interrupted"),
    }
}

/// `gearsfd stability` as a function: 200 stroboscopic points, then `lyapunov_periods` settle +
/// accumulated periods of all 16 exponents.
pub fn analyse(
    cfg: &RunConfig,
    setup: &Setup,
    speed: f64,
    damper: DamperKind,
    lyapunov_periods: u32,
) -> StabilityReport {
    let mut spec = CaseSpec::single(cfg, setup, speed);
    spec.damper = damper;
    spec.window.poincare_points = spec.window.poincare_points.max(200);
    let Completion::Done(r) =
        run_case(cfg, setup, &spec, &mut gearsfd::case::NoSink, &Interrupt::never()).unwrap()
    else {
        panic!("not interrupted")
    };
    let opts = StabilityOptions::single(lyapunov_periods, None, 8);
    let Completion::Done(p) = analyse_case(cfg, setup, damper, &r, None, &opts, &Interrupt::never()).unwrap()
    else {
        panic!("not interrupted")
    };
    StabilityReport::of(cfg, &r, &p, 8)
}

/// Poll the recording at `path` (a live `.partial` too) until `what` holds of it; panics after 30 s.
pub fn wait_for(path: &std::path::Path, what: impl Fn(&gearsfd::record::Reader) -> bool) {
    for _ in 0..1500 {
        if let Ok(bytes) = std::fs::read(path)
            && let Ok(r) = gearsfd::record::Reader::from_bytes(&bytes, path)
            && what(&r)
        {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    panic!("{} never reached the expected state", path.display());
}

/// A tmpfs of `kib` KiB mounted at `DIR/mnt` (root only; the CI runs as root), unmounted when dropped.
pub struct Tmpfs(pub std::path::PathBuf);

impl Tmpfs {
    /// Mount it; fails the test (naming why) when mounting is not possible.
    pub fn mount(dir: &std::path::Path, kib: u64) -> Self {
        let p = dir.join("mnt");
        std::fs::create_dir_all(&p).unwrap();
        let ok = std::process::Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={kib}k"), "tmpfs", p.to_str().unwrap()])
            .status()
            .is_ok_and(|s| s.success());
        assert!(ok, "this test mounts a small tmpfs to fill a disk: it needs root");
        Self(p)
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount").arg(&self.0).status();
    }
}
