//! What the mapping produces: a list of (entity path, timeline values, component arrays), free of
//! any viewer type. [`crate::sink`] turns each [`Item`] into Rerun calls; tests inspect the list.

/// Timeline of the per-case histories: simulated time of the case, a duration in seconds.
pub const SIM_TIME: &str = "sim_time";

/// Timeline of the sweep-level series: the case's shaft speed in rpm, rounded to an integer
/// (Rerun has no float timeline; sequence timelines are integers).
pub const SPEED_RPM: &str = "speed_rpm";

/// An RGBA colour.
pub type Rgba = [u8; 4];

/// Where the rows of an item sit in time.
#[derive(Debug, Clone, PartialEq)]
pub enum Index {
    /// Static data: one row on every timeline.
    Static,
    /// One row per value, on [`SIM_TIME`] (seconds).
    SimTime(Vec<f64>),
    /// One row per value, on [`SPEED_RPM`] (integer rpm).
    SpeedRpm(Vec<i64>),
}

/// The component arrays of an item.
#[derive(Debug, Clone, PartialEq)]
pub enum Data {
    /// One scalar per row (`Scalars`, sent in bulk as a column of unit batches).
    Scalars(Vec<f64>),
    /// Name and colour of the series at this entity, static: `SeriesLines` for a line,
    /// `SeriesPoints` for markers, both for [`SeriesKind::LinesAndMarkers`].
    SeriesStyle {
        /// Series name shown in the legend.
        name: String,
        /// Line / marker colour.
        color: Rgba,
        /// How the values are drawn.
        kind: SeriesKind,
    },
    /// Polylines (`LineStrips2D`).
    LineStrips2D {
        /// The strips, each a list of (x, y).
        strips: Vec<Vec<[f32; 2]>>,
        /// One colour for every strip, or one per strip.
        colors: Vec<Rgba>,
        /// No labels, or one per strip (drawn by the viewer next to the strip).
        labels: Vec<String>,
        /// Line radius in UI points.
        radius_ui: f32,
    },
    /// Points (`Points2D`).
    Points2D {
        /// Positions (x, y).
        positions: Vec<[f32; 2]>,
        /// One colour for every point, or one per point.
        colors: Vec<Rgba>,
        /// No labels, or one per point.
        labels: Vec<String>,
        /// Point radius in UI points.
        radius_ui: f32,
    },
    /// A colour-mapped field (`DepthImage` with a colormap): `values[row * width + col]`.
    DepthImage {
        /// Pixels per row.
        width: u32,
        /// Rows.
        height: u32,
        /// Pixel values, row-major.
        values: Vec<f32>,
        /// Value range mapped onto the colormap.
        range: [f64; 2],
    },
    /// A markdown document (`TextDocument`).
    TextDocument(String),
}

/// How a series is drawn in a time-series view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeriesKind {
    /// A line through the values (dense histories).
    Lines,
    /// A line with a marker at every value (sweep series, where a series may have one value only).
    LinesAndMarkers,
    /// Markers only (values that are not a curve: events, non-periodic points).
    Markers,
}

/// One unit of the mapping: an entity path, its timeline values and its component arrays.
#[derive(Debug, Clone, PartialEq)]
pub struct Item {
    /// Rerun entity path, `/`-separated, without a leading `/`.
    pub path: String,
    /// Timeline values of the rows.
    pub index: Index,
    /// Component arrays.
    pub data: Data,
}

impl Item {
    /// Number of rows this item becomes in the recording (1 for static data).
    pub fn rows(&self) -> usize {
        match &self.index {
            Index::Static => 1,
            Index::SimTime(t) => t.len(),
            Index::SpeedRpm(s) => s.len(),
        }
    }
}

/// Number of rows per entity path over a list of items (a path may get several items, e.g. the
/// scalars and the static series style).
pub fn rows_per_path(items: &[Item]) -> std::collections::BTreeMap<String, usize> {
    let mut rows = std::collections::BTreeMap::new();
    for item in items {
        *rows.entry(item.path.clone()).or_insert(0) += item.rows();
    }
    rows
}
