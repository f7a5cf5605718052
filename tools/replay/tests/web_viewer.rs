//! Seen in the real viewer: the replayed reference run and a real small study, served by `rerun
//! --serve-web` (Python rerun-sdk 0.36.3, bound to 127.0.0.1) and drawn by the official web
//! viewer in headless Chromium (tools/browser/screenshot.mjs). The screenshots must show the
//! plots: coloured series, orbit, pressure and bifurcation-diagram pixels in the regions of their
//! views, which a blank or error page lacks.
//! Fails without rerun-sdk, Chromium or the npm harness (`tools/test.sh` installs them).
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests may panic

mod support;

use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use support::tools::{self, python, replay, text};

/// Width and height of the browser viewport.
const VIEWPORT: (u32, u32) = (1600, 1000);

/// Time the wasm viewer gets to load and draw (about 40 s with SwiftShader on 2 cores).
const WAIT_MS: u32 = 60_000;

struct Server(Child);

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// The native `rerun` CLI inside the rerun-sdk wheel (the `rerun` script is a Python wrapper
/// that would leave it running when killed).
fn rerun_cli() -> PathBuf {
    let out = Command::new(python())
        .args([
            "-c",
            "import os, rerun_cli; print(os.path.join(os.path.dirname(rerun_cli.__file__), 'rerun'))",
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out.stderr));
    PathBuf::from(text(&out.stdout).trim())
}

struct Image {
    width: u32,
    height: u32,
    rgb: Vec<[u8; 3]>,
}

fn read_png(path: &Path) -> Image {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    assert!(info.bit_depth == png::BitDepth::Eight && channels >= 3, "{info:?}");
    let rgb = buf[..info.buffer_size()].chunks(channels).map(|p| [p[0], p[1], p[2]]).collect();
    Image { width: info.width, height: info.height, rgb }
}

/// Share of pixels in a region (fractions of the image) whose colour is saturated
/// (max − min channel > 60): series lines, orbits, points and the colour-mapped pressure field.
/// The viewer's chrome is grey, a blank or error page has none.
fn saturated_share(img: &Image, region: [f64; 4]) -> f64 {
    let [x0, y0, x1, y1] = region;
    let (w, h) = (img.width as f64, img.height as f64);
    let (mut n, mut hit) = (0usize, 0usize);
    for y in (y0 * h) as u32..(y1 * h) as u32 {
        for x in (x0 * w) as u32..(x1 * w) as u32 {
            let [r, g, b] = img.rgb[(y * img.width + x) as usize];
            let (max, min) = (r.max(g).max(b), r.min(g).min(b));
            n += 1;
            hit += usize::from(max - min > 60);
        }
    }
    hit as f64 / n as f64
}

/// Number of distinct colours in the image.
fn distinct_colours(img: &Image) -> usize {
    let mut c: Vec<u32> = img.rgb.iter().map(|p| u32::from_be_bytes([0, p[0], p[1], p[2]])).collect();
    c.sort_unstable();
    c.dedup();
    c.len()
}

/// Regions of the default blueprint's views ([x0, y0, x1, y1], fractions of the viewport) and the
/// least share of saturated pixels each must have: about a third of what the committed
/// screenshot (tools/replay/web-viewer.png) has — 2.7 %, 1.2 %, 0.66 %, 0.64 %, 32 %.
const REGIONS: [(&str, [f64; 4], f64); 5] = [
    ("displacement series", [0.02, 0.05, 0.40, 0.42], 0.010),
    ("mesh deflection series", [0.02, 0.47, 0.40, 0.83], 0.004),
    ("orbits and Poincaré points", [0.40, 0.05, 0.80, 0.43], 0.002),
    ("Floquet multipliers", [0.40, 0.48, 0.60, 0.83], 0.002),
    ("pressure fields", [0.60, 0.48, 0.80, 0.83], 0.10),
];

/// Regions of the study layout (the bottom row's first tab, SFD forward, and the first case's
/// multipliers) and the least share of saturated pixels each must have: about a third of what a
/// screenshot of the real study had — 0.75 %, 0.98 %, 1.8 %, 1.1 %, 0.62 %.
const STUDY_REGIONS: [(&str, [f64; 4], f64); 5] = [
    ("bifurcation diagram with its class bars", [0.0, 0.43, 0.40, 0.85], 0.0025),
    ("λ1 band and max |μ| against speed", [0.40, 0.43, 0.60, 0.85], 0.003),
    ("PPV and transmitted force against speed", [0.60, 0.43, 0.80, 0.85], 0.006),
    ("film force and eccentricity against speed", [0.80, 0.43, 1.0, 0.85], 0.004),
    ("Floquet multipliers", [0.34, 0.22, 0.78, 0.38], 0.002),
];

/// Share of pixels in a region near the top of the viridis colormap (yellow, #fde725): the
/// pressure fields are drawn over their own range, so each reaches it.
fn viridis_top_share(img: &Image, region: [f64; 4]) -> f64 {
    let [x0, y0, x1, y1] = region;
    let (w, h) = (img.width as f64, img.height as f64);
    let (mut n, mut hit) = (0usize, 0usize);
    for y in (y0 * h) as u32..(y1 * h) as u32 {
        for x in (x0 * w) as u32..(x1 * w) as u32 {
            let [r, g, b] = img.rgb[(y * img.width + x) as usize];
            n += 1;
            hit += usize::from(r > 200 && g > 190 && b < 110);
        }
    }
    hit as f64 / n as f64
}

/// The tools (rerun-sdk, Chromium, the npm harness); a missing one fails the test.
fn tools_present() -> (String, PathBuf) {
    tools::require(tools::rerun_sdk());
    let chromium = tools::require(tools::chromium());
    let harness = tools::require(tools::browser_harness());
    (chromium, harness)
}

/// One browser at a time: the two screenshots would share the 2 cores' software rendering.
static BROWSER: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Replay `mcap` to `{name}.rrd`, serve it with `rerun --serve-web` on 127.0.0.1, and take the
/// web viewer's screenshot `{name}.png` after [`WAIT_MS`].
fn screenshot(mcap: &Path, name: &str, chromium: &str, harness: &Path) -> (PathBuf, Image) {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let rrd = dir.join(format!("{name}.rrd"));
    let out = replay(&[mcap.to_str().unwrap(), "--save", rrd.to_str().unwrap(), "--quiet"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));

    let _one = BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let (grpc, web) = (free_port(), free_port());
    let log = std::fs::File::create(dir.join(format!("{name}-server.log"))).unwrap();
    let _server = Server(
        Command::new(rerun_cli())
            .args(["--serve-web", "--bind", "127.0.0.1", "--port", &grpc.to_string()])
            .args(["--web-viewer-port", &web.to_string()])
            .arg(&rrd)
            .stdout(Stdio::from(log.try_clone().unwrap()))
            .stderr(Stdio::from(log))
            .spawn()
            .unwrap(),
    );
    let started = Instant::now();
    while TcpStream::connect(("127.0.0.1", web)).is_err() {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "the web viewer did not listen on 127.0.0.1:{web}"
        );
        std::thread::sleep(Duration::from_millis(200));
    }

    let png = dir.join(format!("{name}.png"));
    let _ = std::fs::remove_file(&png);
    let url = format!("http://127.0.0.1:{web}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{grpc}%2Fproxy");
    let out = Command::new("node")
        .arg(harness.join("screenshot.mjs"))
        .arg(&url)
        .arg(&png)
        .args([
            "--wait-ms",
            &WAIT_MS.to_string(),
            "--width",
            &VIEWPORT.0.to_string(),
            "--height",
            &VIEWPORT.1.to_string(),
        ])
        .args(["--chromium", chromium])
        .output()
        .unwrap();
    assert!(out.status.success(), "screenshot failed: {}{}", text(&out.stdout), text(&out.stderr));
    assert!(text(&out.stdout).contains("\"page_errors\":0"), "{}", text(&out.stdout));

    let img = read_png(&png);
    assert_eq!((img.width, img.height), VIEWPORT);
    let colours = distinct_colours(&img);
    assert!(colours > 2000, "{colours} distinct colours in {}: a blank or error page?", png.display());
    (png, img)
}

fn check_regions(img: &Image, png: &Path, regions: &[(&str, [f64; 4], f64)]) {
    for (view, region, least) in regions {
        let share = saturated_share(img, *region);
        eprintln!("{view}: {:.2} % saturated pixels", 100.0 * share);
        assert!(
            share >= *least,
            "{view}: {:.3} % saturated pixels, expected ≥ {:.3} % (see {})",
            100.0 * share,
            100.0 * least,
            png.display()
        );
    }
}

#[test]
fn web_viewer_draws_the_replayed_reference_run() {
    let (chromium, harness) = tools_present();
    let (png, img) = screenshot(&support::reference(), "web-reference", &chromium, &harness);
    let yellow = viridis_top_share(&img, REGIONS[4].1);
    eprintln!("pressure fields: {:.2} % pixels at the top of the colormap", 100.0 * yellow);
    assert!(yellow >= 0.005, "pressure fields: {:.3} % yellow pixels, expected ≥ 0.5 %", 100.0 * yellow);
    check_regions(&img, &png, &REGIONS);
}

#[test]
fn web_viewer_draws_the_sweep_plots_of_a_study() {
    let (chromium, harness) = tools_present();
    let (png, img) = screenshot(&support::real_study(), "web-study", &chromium, &harness);
    check_regions(&img, &png, &STUDY_REGIONS);
}
