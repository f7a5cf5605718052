//! Heat maps of a stability map (`/map`, schema 3): λ1, max|μ| and the motion class over (speed, value),
//! one figure per quantity and sweep direction, the damper variants side by side, bistable cells hatched.

use gearsfd::record::{MapCell, MapResult, MapScale};

use super::{Cell, Figure, Palette, Panel, Rgb};
use gearsfd::vocab::{Direction, MotionClass};

/// The motion classes of the class map, in legend order (value = index).
pub const CLASSES: [(&str, Rgb); 7] = [
    ("period 1", (44, 160, 44)),
    ("period 2", (31, 119, 180)),
    ("period ≥ 3", (148, 103, 189)),
    ("quasi-periodic", (255, 127, 14)),
    ("chaotic", (214, 39, 40)),
    ("unclassified", (160, 160, 160)),
    ("failed", (20, 20, 20)),
];

/// Index in [`CLASSES`] of a cell.
pub fn class_index(c: &MapCell) -> usize {
    if c.failed {
        return 6;
    }
    match c.motion_class {
        MotionClass::Periodic => match c.period_n {
            Some(1) => 0,
            Some(2) => 1,
            Some(_) => 2,
            None => 5,
        },
        MotionClass::QuasiPeriodic => 3,
        MotionClass::Chaotic => 4,
        MotionClass::Unresolved => 5,
    }
}

/// The quantities drawn, with their file-name part.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// Leading Lyapunov exponent (diverging colours, white at 0).
    Lambda1,
    /// Largest Floquet multiplier modulus (viridis).
    Multiplier,
    /// Motion class and period (one colour per class).
    Class,
}

impl Quantity {
    fn stem(self) -> &'static str {
        match self {
            Quantity::Lambda1 => "lambda1",
            Quantity::Multiplier => "multiplier",
            Quantity::Class => "class",
        }
    }

    fn title(self) -> &'static str {
        match self {
            Quantity::Lambda1 => "λ1 (1/s)",
            Quantity::Multiplier => "max|μ|",
            Quantity::Class => "motion class",
        }
    }

    /// Value of a cell (NaN: not recorded).
    pub fn value(self, c: &MapCell) -> f64 {
        match self {
            Quantity::Lambda1 => c.lambda_1_s.unwrap_or(f64::NAN),
            Quantity::Multiplier => c.max_multiplier.unwrap_or(f64::NAN),
            Quantity::Class => class_index(c) as f64,
        }
    }
}

/// Display scale and unit of a key's values: lengths below 1 cm in µm (clearances, eccentricities);
/// anything else unscaled, in the SI unit its key's suffix names (the label is the key alone).
pub fn value_unit(key: &str, values: &[f64]) -> (f64, String) {
    let max = values.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let base = key.split('[').next().unwrap_or(key);
    if base.ends_with("_m") && max < 1e-2 { (1e6, "µm".into()) } else { (1.0, String::new()) }
}

/// Cell edges of centres `v`: midpoints between neighbours, half a step beyond the ends (a single value:
/// ±10 %, or ±0.5 at 0).
fn edges(v: &[f64]) -> Vec<(f64, f64)> {
    if v.len() == 1 {
        let w = if v[0] == 0.0 { 0.5 } else { 0.1 * v[0].abs() };
        return vec![(v[0] - w, v[0] + w)];
    }
    (0..v.len())
        .map(|i| {
            let lo = if i == 0 { v[0] - 0.5 * (v[1] - v[0]) } else { 0.5 * (v[i - 1] + v[i]) };
            let hi = if i + 1 < v.len() { 0.5 * (v[i] + v[i + 1]) } else { v[i] + 0.5 * (v[i] - v[i - 1]) };
            (lo, hi)
        })
        .collect()
}

/// The panel of one damper's map, direction `dir`, quantity `q`; None when the map has no such direction.
pub fn panel(m: &MapResult, dir: Direction, q: Quantity) -> Option<Panel> {
    let layer = m.directions.iter().find(|l| l.direction == dir)?;
    let (scale, unit) = value_unit(&m.key, &m.values);
    // rows on the display axis: log10 of the value on a log grid, so that the rows are equally tall
    let log = m.scale == MapScale::Log;
    let rows: Vec<f64> = m.values.iter().map(|v| if log { (v * scale).log10() } else { v * scale }).collect();
    let (xe, ye) = (edges(&m.speeds_rpm), edges(&rows));
    let mut cells = Vec::with_capacity(rows.len() * m.speeds_rpm.len());
    for (r, row) in layer.cells.iter().enumerate() {
        for (s, c) in row.iter().enumerate() {
            let (Some(&x), Some(&y)) = (xe.get(s), ye.get(r)) else { continue };
            let hatched = m.bistable.get(r).and_then(|b| b.get(s)).copied().unwrap_or(false);
            cells.push(Cell { x, y, value: q.value(c), hatched });
        }
    }
    let shown = if unit.is_empty() { m.key.clone() } else { format!("{} ({unit})", m.key) };
    let y_label = if log { format!("log10 {shown}") } else { shown };
    let mut p = Panel::new(
        format!("{} ({}), {}: {}", m.label, m.damper.name(), dir.name(), q.title()),
        "input speed (rpm)",
        y_label,
    );
    let finite: Vec<f64> = cells.iter().map(|c| c.value).filter(|v| v.is_finite()).collect();
    let (lo, hi) = finite.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
    match q {
        Quantity::Lambda1 => {
            p.palette = Palette::Diverging;
            p.color_scale = Some((lo, hi, "λ1 (1/s)".into()));
        }
        Quantity::Multiplier => {
            p.palette = Palette::Viridis;
            p.color_scale = Some((lo, if hi > lo { hi } else { lo + 1.0 }, "max|μ|".into()));
        }
        Quantity::Class => {
            p.palette = Palette::Classes(CLASSES.iter().map(|(n, c)| ((*n).to_owned(), *c)).collect());
            p.color_scale = Some((0.0, (CLASSES.len() - 1) as f64, "class".into()));
        }
    }
    if !m.depends_on_key {
        p.notes.push(format!("independent of {}: one chain pair in every row", m.key));
    }
    if !m.bistable.is_empty() && m.bistable.iter().flatten().any(|b| *b) {
        p.notes.push("hatched: bistable (the two directions differ)".into());
    }
    p.cells = cells;
    p.autoscale();
    Some(p)
}

/// Every heat map of the scan's maps: for each direction and quantity one figure, one panel per damper.
pub fn figures(maps: &[MapResult]) -> Vec<Figure> {
    let mut out = Vec::new();
    for dir in [Direction::Forward, Direction::Backward] {
        for q in [Quantity::Lambda1, Quantity::Multiplier, Quantity::Class] {
            let panels: Vec<Panel> = maps.iter().filter_map(|m| panel(m, dir, q)).collect();
            if panels.is_empty() {
                continue;
            }
            let key = maps.first().map_or("", |m| m.key.as_str());
            out.push(Figure {
                name: format!("map-{}-{}", q.stem(), dir.name()),
                caption: format!(
                    "Stability map over speed and {key}, {} sweep: {} per cell, dampers side by side; hatched cells are bistable",
                    dir.name(),
                    q.title()
                ),
                panels,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_of_keys() {
        assert_eq!(value_unit("sfd.clearance_m", &[80e-6, 250e-6]), (1e6, "µm".to_owned()));
        assert_eq!(value_unit("supports.cage_stiffness_n_m[*]", &[1e7, 2e7]), (1.0, String::new()));
        assert_eq!(edges(&[1.0, 2.0, 4.0]), vec![(0.5, 1.5), (1.5, 3.0), (3.0, 5.0)]);
    }

    #[test]
    fn diverging_is_white_at_zero_and_saturated_at_the_ends() {
        assert_eq!(super::super::diverging(0.0, 5.0), (255, 255, 255));
        assert_eq!(super::super::diverging(-5.0, 5.0), (59, 76, 192));
        assert_eq!(super::super::diverging(9.0, 5.0), (180, 4, 38));
    }
}
