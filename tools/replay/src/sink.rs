//! The thin layer that sends [`Item`]s to a Rerun recording stream, and the default blueprint.
//!
//! Temporal items go in bulk with `send_columns` (one time column, component columns of unit
//! batches), so no `log_tick`/`log_time` timelines are added; static items with `log_static`.
//! API as in the Rerun 0.36 Rust SDK docs (`RecordingStream::send_columns`,
//! `TimeColumn::new_duration_secs`, `Scalars::columns_of_unit_batches`, `rerun::blueprint`).

use rerun::blueprint::components::PanelState;
use rerun::blueprint::{
    Blueprint, BlueprintActivation, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel, Spatial2DView,
    Tabs, TextDocumentView, TimePanel, TimeSeriesView, Vertical,
};
use rerun::{AsComponents, RecordingStream, RecordingStreamError, TimeColumn};

use crate::items::{Data, Index, Item, Rgba, SIM_TIME, SPEED_RPM, SeriesKind};
use crate::mapping::{CaseView, case_prefix};

/// The gears drawn in the default layout: (entity name, view title).
const GEAR_VIEWS: [(&str, &str); 3] = [("gear1", "gear 1"), ("gear2", "gear 2"), ("gear4", "gear 4")];

fn color(c: Rgba) -> rerun::Color {
    rerun::Color::from_unmultiplied_rgba(c[0], c[1], c[2], c[3])
}

fn time_column(index: &Index) -> Option<TimeColumn> {
    match index {
        Index::Static => None,
        Index::SimTime(t) => Some(TimeColumn::new_duration_secs(SIM_TIME, t.iter().copied())),
        Index::SpeedRpm(s) => Some(TimeColumn::new_sequence(SPEED_RPM, s.iter().copied())),
    }
}

/// Why an item could not be sent.
#[derive(Debug, thiserror::Error)]
pub enum SendError {
    /// The recording stream refused the data.
    #[error("{path}: {source}")]
    Stream {
        /// Entity path of the item.
        path: String,
        /// Underlying error.
        source: RecordingStreamError,
    },
    /// A component could not be serialised.
    #[error("{path}: {source}")]
    Serialization {
        /// Entity path of the item.
        path: String,
        /// Underlying error.
        source: rerun::SerializationError,
    },
    /// The mapping produced a combination this layer does not send (a bug in the mapping).
    #[error("{path}: {what}")]
    Unsupported {
        /// Entity path of the item.
        path: String,
        /// What was asked.
        what: &'static str,
    },
}

/// Send one item.
pub fn send(rec: &RecordingStream, item: &Item) -> Result<(), SendError> {
    let path = item.path.as_str();
    let stream = |source| SendError::Stream { path: path.to_owned(), source };
    let ser = |source| SendError::Serialization { path: path.to_owned(), source };
    send_inner(rec, item).map_err(|e| match e {
        Inner::Stream(e) => stream(e),
        Inner::Ser(e) => ser(e),
        Inner::Unsupported(what) => SendError::Unsupported { path: path.to_owned(), what },
    })
}

enum Inner {
    Stream(RecordingStreamError),
    Ser(rerun::SerializationError),
    Unsupported(&'static str),
}

impl From<RecordingStreamError> for Inner {
    fn from(e: RecordingStreamError) -> Self {
        Inner::Stream(e)
    }
}

impl From<rerun::SerializationError> for Inner {
    fn from(e: rerun::SerializationError) -> Self {
        Inner::Ser(e)
    }
}

fn send_inner(rec: &RecordingStream, item: &Item) -> Result<(), Inner> {
    let path = item.path.as_str();
    let times = time_column(&item.index);
    match (&item.data, times) {
        (Data::Scalars(values), Some(t)) => Ok(rec.send_columns(
            path,
            [t],
            rerun::Scalars::new(values.iter().copied()).columns_of_unit_batches()?,
        )?),
        (Data::DepthImage { width, height, values, range }, Some(t)) => {
            let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
            let image = rerun::DepthImage::from_data_type_and_bytes(
                bytes,
                [*width, *height],
                rerun::datatypes::ChannelDatatype::F32,
            )
            .with_colormap(rerun::components::Colormap::Viridis)
            .with_depth_range(rerun::components::ValueRange::new(range[0], range[1]));
            Ok(rec.send_columns(path, [t], image.columns_of_unit_batches()?)?)
        }
        (data, None) => Ok(rec.log_static(path, &archetype(data)?)?),
        (_, Some(_)) => Err(Inner::Unsupported("only scalars and depth images are sent on a timeline")),
    }
}

/// A static item as one row of components.
fn archetype(data: &Data) -> Result<Vec<Box<dyn AsComponents>>, Inner> {
    Ok(match data {
        Data::SeriesStyle { name, color: c, kind } => {
            let mut out: Vec<Box<dyn AsComponents>> = Vec::new();
            if *kind != SeriesKind::Markers {
                out.push(Box::new(
                    rerun::SeriesLines::new().with_names([name.as_str()]).with_colors([color(*c)]),
                ));
            }
            if *kind != SeriesKind::Lines {
                out.push(Box::new(
                    rerun::SeriesPoints::new()
                        .with_names([name.as_str()])
                        .with_colors([color(*c)])
                        .with_marker_sizes([if *kind == SeriesKind::Markers { 4.5 } else { 3.0 }]),
                ));
            }
            out
        }
        Data::LineStrips2D { strips, colors, labels, radius_ui } => {
            let mut a = rerun::LineStrips2D::new(strips.iter().map(|s| s.iter().copied()))
                .with_colors(colors.iter().map(|c| color(*c)))
                .with_radii([rerun::Radius::new_ui_points(*radius_ui)]);
            if !labels.is_empty() {
                a = a.with_labels(labels.iter().map(String::as_str)).with_show_labels(true);
            }
            vec![Box::new(a)]
        }
        Data::Points2D { positions, colors, labels, radius_ui } => {
            let mut a = rerun::Points2D::new(positions.iter().copied())
                .with_colors(colors.iter().map(|c| color(*c)))
                .with_radii([rerun::Radius::new_ui_points(*radius_ui)]);
            if !labels.is_empty() {
                a = a.with_labels(labels.iter().map(String::as_str)).with_show_labels(true);
            }
            vec![Box::new(a)]
        }
        Data::TextDocument(md) => {
            vec![Box::new(rerun::TextDocument::from_markdown(md.as_str()))]
        }
        Data::Scalars(_) | Data::DepthImage { .. } => {
            return Err(Inner::Unsupported("scalars and depth images need a timeline"));
        }
    })
}

/// What the default layout shows.
#[derive(Debug, Clone, Default)]
pub struct Layout<'a> {
    /// The case of the top row (the first replayed case).
    pub first_case: Option<&'a CaseView>,
    /// The (damper, direction) groups of the sweep plots, in tab order.
    pub groups: Vec<(String, String)>,
    /// More than one case in the file: the sweep plots, on the `speed_rpm` timeline.
    pub multi_case: bool,
    /// Entity paths of the `/sweep` documents (`sweep_results/{label}`).
    pub sweep_documents: Vec<String>,
    /// The file has failed points (`recording/failures`).
    pub failures: bool,
}

impl<'a> Layout<'a> {
    /// The layout of a replay: `first_case` on top; the sweep groups of all `views`, ordered by
    /// damper (`sfd`, `linear`, `none`, others) and direction (`forward`, `backward`, `none`).
    pub fn new(first_case: Option<&'a CaseView>, views: &[CaseView], sweep_documents: Vec<String>) -> Self {
        let rank = |s: &str, order: &[&str]| order.iter().position(|o| *o == s).unwrap_or(order.len());
        let mut groups: Vec<(String, String)> =
            views.iter().map(|v| (v.group(), v.direction.clone())).collect();
        // a map chain's group is `damper/tag`: ranked by its damper
        let damper = |g: &str| g.split('/').next().unwrap_or("").to_owned();
        groups.sort_by(|a, b| {
            (
                rank(&damper(&a.0), &["sfd", "linear", "none"]),
                &a.0,
                rank(&a.1, &["forward", "backward", "none"]),
            )
                .cmp(&(
                    rank(&damper(&b.0), &["sfd", "linear", "none"]),
                    &b.0,
                    rank(&b.1, &["forward", "backward", "none"]),
                ))
        });
        groups.dedup();
        Layout {
            first_case,
            groups,
            multi_case: views.len() > 1,
            sweep_documents,
            failures: views.iter().any(|v| v.failure.is_some()),
        }
    }
}

/// The default layout. Top: the first replayed case — state time series, orbits with their
/// Poincaré points, Floquet multipliers, the two pressure fields, and its summary beside the
/// recording's config. For files with more than one case the top row gives its first column to
/// the sweep documents (the time series, on `sim_time`, move to tabs behind them) and the bottom
/// row holds the sweep plots, one tab per damper and direction: the bifurcation diagram with the
/// `/sweep` marks, λ1 with its ±2·spread band, max|μ|, PPV, transmitted and film force, film
/// eccentricity against speed. The blueprint and selection panels start collapsed to leave the
/// room to the plots.
pub fn blueprint(layout: &Layout<'_>) -> Blueprint {
    let multi_case = layout.multi_case;
    let mut rows: Vec<ContainerLike> = Vec::new();
    if let Some(v) = layout.first_case {
        let p = case_prefix(v.info.case_id);
        let displacement =
            TimeSeriesView::new("displacement (µm)").with_origin(format!("{p}/displacement_um")).into();
        let mesh = TimeSeriesView::new("mesh deflection (µm)").with_origin(format!("{p}/mesh_um")).into();
        let series: ContainerLike = if multi_case {
            let mut tabs: Vec<ContainerLike> = layout
                .sweep_documents
                .iter()
                .map(|d| {
                    TextDocumentView::new(d.trim_start_matches("sweep_results/").replace('_', " "))
                        .with_origin(d.clone())
                        .into()
                })
                .collect();
            tabs.extend([displacement, mesh]);
            Tabs::new(tabs).into()
        } else {
            Vertical::new([displacement, mesh]).into()
        };
        // One view per gear: its orbit with its Poincaré points on top (the gears' static
        // deflections differ by tens of µm, so a shared view would shrink each orbit to a dash).
        let gears: Vec<ContainerLike> = GEAR_VIEWS
            .iter()
            .map(|(gear, title)| {
                Spatial2DView::new(format!("{title}: orbit + Poincaré (µm)"))
                    .with_origin(p.clone())
                    .with_contents([
                        format!("$origin/orbit_um/{gear}"),
                        format!("$origin/poincare_um/{gear}"),
                    ])
                    .into()
            })
            .collect();
        let floquet: ContainerLike =
            Spatial2DView::new("Floquet multipliers").with_origin(format!("{p}/floquet")).into();
        // A study records pressure fields only at `--pressure-at` speeds, on `sim_time`: its
        // layout gives their place to the multipliers.
        let lower: ContainerLike = if multi_case {
            floquet
        } else {
            Horizontal::new([
                floquet,
                Vertical::new([
                    Spatial2DView::new("SFD 1 pressure (kPa), Θ →, z ↓")
                        .with_origin(format!("{p}/sfd/damper1/pressure_kpa"))
                        .into(),
                    Spatial2DView::new("SFD 2 pressure (kPa), Θ →, z ↓")
                        .with_origin(format!("{p}/sfd/damper2/pressure_kpa"))
                        .into(),
                ])
                .into(),
            ])
            .into()
        };
        let planes = Vertical::new([Horizontal::new(gears).into(), lower]);
        let mut text: Vec<ContainerLike> = vec![
            TextDocumentView::new(format!(
                "case {} · {} rpm · {} · {}",
                v.info.case_id, v.info.speed_rpm, v.damper, v.direction
            ))
            .with_origin(format!("{p}/summary"))
            .into(),
            TextDocumentView::new("recording").with_origin("recording/config").into(),
        ];
        if layout.failures {
            text.push(TextDocumentView::new("failed points").with_origin("recording/failures").into());
        }
        rows.push(
            Horizontal::new([series, planes.into(), Tabs::new(text).into()])
                .with_column_shares(if multi_case { [1.5, 2.0, 1.0] } else { [2.0, 2.0, 1.0] })
                .into(),
        );
    }
    let mut sweeps: Vec<ContainerLike> = Vec::new();
    for (damper, direction) in &layout.groups {
        let b = format!("sweep/{damper}/{direction}");
        let column = |views: [ContainerLike; 2]| -> ContainerLike { Vertical::new(views).into() };
        let sweep = Horizontal::new([
            Spatial2DView::new(format!("bifurcation {damper} {direction}: x1 (µm) vs speed (krpm)"))
                .with_origin(format!("{b}/bifurcation_x1_um_vs_krpm"))
                .into(),
            column([
                TimeSeriesView::new("λ1 ± 2·spread (1/s)").with_origin(format!("{b}/lambda1_1_s")).into(),
                TimeSeriesView::new("max |μ|").with_origin(format!("{b}/max_modulus")).into(),
            ]),
            column([
                TimeSeriesView::new("PPV (µm)").with_origin(format!("{b}/ppv_um")).into(),
                TimeSeriesView::new("transmitted force, max |F| (N)")
                    .with_origin(format!("{b}/transmitted_force_n"))
                    .with_contents(
                        ["support_1", "support_2", "gear4_bearing"].map(|s| format!("$origin/{s}/max")),
                    )
                    .into(),
            ]),
            column([
                TimeSeriesView::new("film force, max |F| (N)")
                    .with_origin(format!("{b}/film_force_peak_n"))
                    .into(),
                TimeSeriesView::new("film eccentricity, max ε")
                    .with_origin(format!("{b}/film_eccentricity_max"))
                    .into(),
            ]),
        ])
        .with_column_shares([2.0, 1.0, 1.0, 1.0]);
        sweeps.push(sweep.with_name(format!("sweep {damper} {direction}")).into());
    }
    if multi_case && !sweeps.is_empty() {
        rows.push(Tabs::new(sweeps).into());
    }
    let shares: Vec<f32> = if rows.len() == 2 { vec![1.0, 1.3] } else { vec![1.0; rows.len()] };
    // Sweeps open on their speed axis, a single run on simulated time: time series views plot
    // against the active timeline.
    let timeline = if multi_case { SPEED_RPM } else { SIM_TIME };
    Blueprint::new(Vertical::new(rows).with_row_shares(shares))
        .with_auto_views(false)
        .with_time_panel(TimePanel::new().with_timeline(timeline))
        .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
}

/// Send the blueprint as the recording's active and default one.
pub fn send_blueprint(rec: &RecordingStream, blueprint: &Blueprint) -> Result<(), RecordingStreamError> {
    blueprint.send(rec, BlueprintActivation { make_active: true, make_default: true })
}
