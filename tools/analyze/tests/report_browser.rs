//! The HTML report opens offline in headless Chromium (tools/browser/screenshot.mjs) and its screenshot
//! shows the figures: the report of the committed reference recording, loaded from a `file://` URL with
//! every outside request impossible, must draw its inlined SVG figures — coloured curve pixels in the
//! figure area, which a blank page, an error page or a report with broken figures lacks.
//! Fails without Chromium or the npm harness (`tools/test.sh` installs them).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `node tools/browser/screenshot.mjs` is usable: Chromium and playwright-core are installed.
fn harness() -> PathBuf {
    let ready = Path::new("/usr/bin/chromium").exists()
        && root().join("tools/browser/node_modules/playwright-core").exists()
        && Command::new("node").arg("--version").output().is_ok_and(|o| o.status.success());
    assert!(
        ready,
        "this test needs Debian's chromium, node and `npm ci` in tools/browser (see tools/browser/README.md; \
         tools/test.sh installs them)"
    );
    root().join("tools/browser/screenshot.mjs")
}

#[test]
fn the_report_opens_offline_in_chromium_and_shows_its_figures() {
    let script = harness();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("report-browser");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let reference = root().join("recordings/reference/run-8000rpm.mcap");
    let out = Command::new(env!("CARGO_BIN_EXE_gearsfd-analyze"))
        .args([
            "report",
            reference.to_str().unwrap(),
            "--out",
            dir.join("report").to_str().unwrap(),
            "--quiet",
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let index = dir.join("report/index.html").canonicalize().unwrap();
    let html = std::fs::read_to_string(&index).unwrap();
    let figures = html.matches("<svg").count();
    assert!(figures >= 4, "{figures} inlined figures");
    let shot = dir.join("report.png");
    let url = format!("file://{}", index.display());
    let o = Command::new("node")
        .arg(&script)
        .args([&url, shot.to_str().unwrap(), "--wait-for", "svg", "--width", "1200", "--height", "6000"])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let line: serde_json::Value =
        serde_json::from_slice(o.stdout.split(|b| *b == b'\n').next().unwrap()).unwrap();
    assert_eq!(line["page_errors"], 0, "{line}");
    let img = image::open(&shot).unwrap().to_rgb8();
    assert_eq!((img.width(), img.height()), (1200, 6000));
    // Pixel statistics: the page is mostly light; the figures add saturated, coloured curve pixels (a
    // channel spread of more than 80 between the strongest and weakest colour channel) and dark text and
    // axes. A blank page has neither; an error page has text but no coloured pixels.
    let (mut coloured, mut dark, mut light) = (0u64, 0u64, 0u64);
    for p in img.pixels() {
        let [r, g, b] = p.0.map(i32::from);
        let spread = r.max(g).max(b) - r.min(g).min(b);
        if spread > 80 {
            coloured += 1;
        } else if r + g + b < 200 {
            dark += 1;
        } else if r + g + b > 700 {
            light += 1;
        }
    }
    let total = u64::from(img.width()) * u64::from(img.height());
    println!("{figures} figures; pixels: {coloured} coloured, {dark} dark, {light} light of {total}");
    assert!(light > total / 2, "a report page is mostly light background");
    assert!(coloured > 2_000, "the figures' curves are drawn ({coloured} coloured pixels)");
    assert!(dark > 2_000, "text and axes are drawn ({dark} dark pixels)");
    std::fs::copy(&shot, dir.join("report-screenshot.png")).unwrap();
}
