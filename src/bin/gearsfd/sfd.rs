//! `gearsfd sfd`: the damper-design helper — film force, peak pressure and cavitated fraction at one journal
//! state, from the exact FEM and the configured evaluator.
use crate::case_args::ConfigArgs;
use crate::output::print_json;
use crate::{Outcome, Usage};
use anyhow::Context as _;
use gearsfd::config::fmt_value;
use gearsfd::sfd::{SfdForceModel, closed_form, film_state_from_polar};
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `gearsfd sfd`. Give the complete state either in polar form (all of `--eps`,
/// `--attitude-deg`, `--eps-dot`, `--phi-dot`) or in the fixed frame (all of `--x-m`, `--y-m`, `--vx-m-s`,
/// `--vy-m-s`).
#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("polar").multiple(true).args(["eps", "attitude_deg", "eps_dot", "phi_dot"]).conflicts_with("cartesian")))]
#[command(group(clap::ArgGroup::new("cartesian").multiple(true).args(["x_m", "y_m", "vx_m_s", "vy_m_s"])))]
pub struct Args {
    /// Eccentricity ratio ε = e/c.
    #[arg(long, allow_hyphen_values = true)]
    pub eps: Option<f64>,
    /// Attitude angle φ of the journal centre (degrees from the x axis).
    #[arg(long, allow_hyphen_values = true)]
    pub attitude_deg: Option<f64>,
    /// Radial squeeze rate ε̇ (1/s).
    #[arg(long, allow_hyphen_values = true)]
    pub eps_dot: Option<f64>,
    /// Whirl rate φ̇ (rad/s).
    #[arg(long, allow_hyphen_values = true)]
    pub phi_dot: Option<f64>,
    /// Journal x position (m).
    #[arg(long, allow_hyphen_values = true)]
    pub x_m: Option<f64>,
    /// Journal y position (m).
    #[arg(long, allow_hyphen_values = true)]
    pub y_m: Option<f64>,
    /// Journal x velocity (m/s).
    #[arg(long, allow_hyphen_values = true)]
    pub vx_m_s: Option<f64>,
    /// Journal y velocity (m/s).
    #[arg(long, allow_hyphen_values = true)]
    pub vy_m_s: Option<f64>,
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Write the pressure field as CSV (theta_rad, z_m, p_pa).
    #[arg(long)]
    pub csv: Option<PathBuf>,
}

/// The largest journal speed accepted (m/s): squeeze velocities are about c ω, a few m/s.
const MAX_JOURNAL_SPEED_M_S: f64 = 1000.0;

/// The polar state flags and the fixed-frame ones, by name.
fn groups(a: &Args) -> [[(&'static str, Option<f64>); 4]; 2] {
    [
        [
            ("--eps", a.eps),
            ("--attitude-deg", a.attitude_deg),
            ("--eps-dot", a.eps_dot),
            ("--phi-dot", a.phi_dot),
        ],
        [("--x-m", a.x_m), ("--y-m", a.y_m), ("--vx-m-s", a.vx_m_s), ("--vy-m-s", a.vy_m_s)],
    ]
}

/// The complete journal state of one group of flags, each finite (clap refuses mixing the groups).
fn journal_state(a: &Args) -> Result<(bool, [f64; 4]), Usage> {
    let [polar, cartesian] = groups(a);
    let is_polar = !cartesian.iter().any(|(_, v)| v.is_some());
    let group = if is_polar { polar } else { cartesian };
    let missing: Vec<&str> = group.iter().filter(|(_, v)| v.is_none()).map(|(n, _)| *n).collect();
    if !missing.is_empty() {
        return Err(Usage(format!(
            "the journal state is incomplete (missing {}): give all of --eps, --attitude-deg, --eps-dot, \
             --phi-dot (polar) or all of --x-m, --y-m, --vx-m-s, --vy-m-s (fixed frame)",
            missing.join(", ")
        )));
    }
    let mut v = [0.0; 4];
    for (k, (name, value)) in group.iter().enumerate() {
        let x = value.unwrap_or(0.0);
        if !x.is_finite() {
            return Err(Usage(format!("{name} = {x}: must be a finite number")));
        }
        v[k] = x;
    }
    if is_polar && !(0.0..1.0).contains(&v[0]) {
        return Err(Usage(format!("--eps = {}: must be in [0, 1)", fmt_value(v[0]))));
    }
    Ok((is_polar, v))
}

pub fn main(a: Args) -> anyhow::Result<Outcome> {
    let (is_polar, v) = journal_state(&a)?;
    let cfg = a.config.validate(a.config.load("default")?.0)?;
    let c = cfg.sfd.clearance_m;
    let (x, y, vx, vy) = if is_polar {
        if v[0] >= cfg.sfd.eps_max {
            return Err(Usage(format!(
                "--eps = {}: must be below sfd.eps_max = {} of the configuration",
                fmt_value(v[0]),
                fmt_value(cfg.sfd.eps_max)
            ))
            .into());
        }
        film_state_from_polar(v[0], v[1].to_radians(), v[2], v[3], c)
    } else {
        (v[0], v[1], v[2], v[3])
    };
    let speed = vx.hypot(vy);
    if speed.is_nan() || speed > MAX_JOURNAL_SPEED_M_S {
        let flags = if is_polar { "--eps-dot, --phi-dot" } else { "--vx-m-s, --vy-m-s" };
        return Err(Usage(format!(
            "journal speed |v| = {} m/s (from {flags}): must be ≤ {MAX_JOURNAL_SPEED_M_S} m/s (film velocities \
             are about c ω, a few m/s)",
            fmt_value(speed)
        ))
        .into());
    }
    let mut m = SfdForceModel::new(&cfg.sfd)?;
    let field = m.pressure_field(x, y, vx, vy)?;
    let fast = m.force(x, y, vx, vy)?;
    let out = serde_json::json!({
        "journal": { "x_m": x, "y_m": y, "vx_m_s": vx, "vy_m_s": vy, "eccentricity_ratio": x.hypot(y) / c },
        "force_n": field.force_n,
        "force_magnitude_n": field.force_n[0].hypot(field.force_n[1]),
        "evaluator_force_n": fast,
        "evaluator": gearsfd::model::SupportForce::describe(&m),
        "power_w": field.force_n[0] * vx + field.force_n[1] * vy,
        "peak_pressure_pa": field.peak_pressure_pa,
        "cavitated_fraction": field.cavitated_fraction,
        "centred_damping_n_s_m": m.centred_damping_n_s_m(),
        "short_bearing_centred_damping_2pi_n_s_m": closed_form::short_bearing_centred_damping_n_s_m(&cfg.sfd),
        "l_over_d": cfg.sfd.length_m / (2.0 * cfg.sfd.radius_m),
    });
    print_json(&out)?;
    if let Some(path) = a.csv {
        write_csv(&path, &field)?;
    }
    Ok(Outcome::Complete)
}

/// The pressure field as CSV at `path`: an existing character device or FIFO (`/dev/stdout`, a pipe) is
/// written in place; anything else is written beside it and renamed, so a failed write (a full disk)
/// leaves no truncated file (`gearsfd::record::target`).
fn write_csv(path: &std::path::Path, field: &gearsfd::sfd::PressureField) -> anyhow::Result<()> {
    use gearsfd::record::target::{TextSink, text_sink};
    let rows = |w: &mut dyn Write| -> std::io::Result<()> {
        writeln!(w, "theta_rad,z_m,p_pa")?;
        let nz = field.z_m.len();
        for (i, th) in field.theta_rad.iter().enumerate() {
            for (k, z) in field.z_m.iter().enumerate() {
                writeln!(
                    w,
                    "{},{},{}",
                    th.rem_euclid(2.0 * std::f64::consts::PI),
                    z,
                    field.p_pa[i * nz + k]
                )?;
            }
        }
        Ok(())
    };
    let context = || format!("writing {}", path.display());
    match text_sink(path, false)? {
        TextSink::InPlace => {
            let mut w = std::io::BufWriter::new(
                std::fs::OpenOptions::new().write(true).open(path).with_context(context)?,
            );
            rows(&mut w).and_then(|()| w.flush()).with_context(context)
        }
        TextSink::Replace => {
            gearsfd::record::target::check_replaceable(&gearsfd::record::target::beside(path), true, false)?;
            gearsfd::record::target::write_replacing(path, |w| rows(w)).with_context(context)
        }
    }
}
