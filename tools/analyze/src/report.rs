//! `report`: one self-contained `index.html` (figures inlined as SVG, tables, the configuration, the
//! producer's version) that opens offline: no script, no external style sheet, font or image.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::classify::classify_all;
use crate::figures::build::{PlotOptions, all, read};
use crate::figures::svg_string;
use crate::recording::{AnalyzeError, Status};
use crate::summary::{render_text, summarize};

/// HTML-escape text.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

const STYLE: &str = "body{font-family:'DejaVu Sans',Verdana,sans-serif;margin:2em auto;max-width:1400px;color:#222}\
h1{font-size:1.5em}h2{font-size:1.2em;border-bottom:1px solid #ccc;margin-top:2em}\
table{border-collapse:collapse;font-size:0.85em}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}\
th{background:#f0f0f0}td.l{text-align:left}pre{background:#f7f7f7;padding:0.8em;overflow-x:auto;font-size:0.8em}\
figure{margin:1.5em 0}figure svg{max-width:100%;height:auto;border:1px solid #eee}figcaption{font-size:0.9em;color:#444}\
.warn{color:#a40}";

/// What `report` wrote.
#[derive(Debug, serde::Serialize)]
pub struct ReportOutput {
    /// The HTML file.
    pub index: PathBuf,
    /// Figures inlined.
    pub figures: usize,
    /// Status of the input.
    pub status: Status,
    /// Warnings.
    pub warnings: Vec<String>,
}

/// Write `DIR/index.html` for the recording at `path`.
pub fn report(path: &Path, dir: &Path, opts: &PlotOptions) -> Result<ReportOutput, AnalyzeError> {
    let input = read(path, opts)?;
    let scan = &input.scan;
    let sum = summarize(scan);
    let (figs, skipped) = all(&input);
    let mut h = String::new();
    let title = format!(
        "gearsfd recording {}",
        path.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned())
    );
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title><style>{STYLE}</style></head><body>\n",
        escape(&title)
    );
    let _ = writeln!(h, "<h1>{}</h1>", escape(&title));
    let _ = writeln!(
        h,
        "<p>Status: <b>{}</b>. Producer: gearsfd {} (schema version {}). Report by gearsfd-analyze {}.</p>",
        escape(&sum.status),
        escape(sum.software_version.as_deref().unwrap_or("?")),
        escape(sum.schema_version.as_deref().unwrap_or("?")),
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        h,
        "<p>Command line: <code>{}</code></p>",
        escape(sum.command_line.as_deref().unwrap_or("?"))
    );
    for w in &sum.warnings {
        let _ = writeln!(h, "<p class=\"warn\">Warning: {}</p>", escape(w));
    }
    let _ = writeln!(
        h,
        "<h2>Cases</h2><table><tr><th>id</th><th>damper</th><th>direction</th><th>speed (rpm)</th><th>class</th><th>n</th><th>λ1 (1/s)</th><th>max|μ|</th><th>PPV x1 (µm)</th><th>recorded PPV x1 (µm)</th><th>samples</th><th>recomputed class</th></tr>"
    );
    let f = |v: Option<f64>, d: usize| v.map_or_else(|| "–".to_owned(), |x| format!("{x:.d$}"));
    let classes = classify_all(scan);
    for (c, rc) in sum.cases.iter().zip(&classes) {
        let recomputed = match (&rc.class, rc.period_n) {
            (Some(k), Some(n)) => format!("{k} (n = {n})"),
            (Some(k), None) => k.clone(),
            _ => "–".into(),
        };
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class=\"l\">{}{}</td></tr>",
            c.case_id,
            escape(&c.damper),
            escape(&c.direction),
            c.speed_rpm,
            escape(c.motion_class.as_deref().unwrap_or("(unfinished)")),
            c.period_n.map_or_else(|| "–".into(), |n| n.to_string()),
            f(c.lambda_max_1_s, 3),
            f(c.max_floquet_modulus, 4),
            f(c.ppv_x1_um, 4),
            f(c.ppv_recorded_x1_um, 4),
            c.samples,
            escape(&recomputed),
            if rc.agrees || rc.recorded_class.is_none() { "" } else { " (differs)" }
        );
    }
    let _ = writeln!(h, "</table>");
    let _ = writeln!(h, "<h2>Topics</h2><table><tr><th>topic</th><th>messages</th><th>bytes</th></tr>");
    for (t, s) in &sum.topics {
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{}</td><td>{}</td><td>{}</td></tr>",
            escape(t),
            s.messages,
            s.bytes
        );
    }
    let _ = writeln!(h, "</table>");
    let _ = writeln!(h, "<h2>Summary</h2><pre>{}</pre>", escape(&render_text(&sum)));
    let _ = writeln!(h, "<h2>Figures</h2>");
    let mut n = 0;
    for fig in &figs {
        let svg =
            svg_string(fig).map_err(|problem| AnalyzeError::Figure { name: fig.name.clone(), problem })?;
        let body = svg.find("<svg").map_or(svg.as_str(), |i| &svg[i..]);
        let _ = writeln!(
            h,
            "<figure id=\"{}\">{body}<figcaption>{}</figcaption></figure>",
            escape(&fig.name),
            escape(&fig.caption)
        );
        n += 1;
    }
    if !skipped.is_empty() {
        let _ = writeln!(h, "<p>Not drawn:</p><ul>");
        for (name, why) in &skipped {
            let _ = writeln!(h, "<li>{}: {}</li>", escape(name), escape(why));
        }
        let _ = writeln!(h, "</ul>");
    }
    if let Some(m) = &scan.metadata {
        let _ = writeln!(
            h,
            "<h2>Configuration (embedded in the recording)</h2><pre>{}</pre>",
            escape(&m.config_toml)
        );
    }
    let _ = writeln!(h, "</body></html>");
    std::fs::create_dir_all(dir)
        .map_err(|source| AnalyzeError::Output { path: dir.to_path_buf(), source })?;
    let index = dir.join("index.html");
    gearsfd::record::target::check_replaceable(&index, true, false).map_err(AnalyzeError::Target)?;
    gearsfd::record::target::write_replacing(&index, |w| std::io::Write::write_all(w, h.as_bytes()))
        .map_err(|source| AnalyzeError::Output { path: index.clone(), source })?;
    Ok(ReportOutput { index, figures: n, status: scan.status, warnings: scan.warnings() })
}
