//! `gearsfd sfd`: the damper-design helper — film force, peak pressure and cavitated fraction at one journal
//! state, from the exact FEM and the configured evaluator.
use crate::Outcome;
use crate::case_args::ConfigArgs;
use crate::output::print_json;
use gearsfd::sfd::{SfdForceModel, closed_form, film_state_from_polar};
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `gearsfd sfd`. Give the state either in polar form (`--eps`, `--attitude-deg`, `--eps-dot`,
/// `--phi-dot`) or in the fixed frame (`--x-m`, `--y-m`, `--vx-m-s`, `--vy-m-s`).
#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("polar").multiple(true).args(["eps", "attitude_deg", "eps_dot", "phi_dot"]).conflicts_with("cartesian")))]
#[command(group(clap::ArgGroup::new("cartesian").multiple(true).args(["x_m", "y_m", "vx_m_s", "vy_m_s"])))]
pub struct Args {
    /// Eccentricity ratio ε = e/c.
    #[arg(long, allow_negative_numbers = true)]
    pub eps: Option<f64>,
    /// Attitude angle φ of the journal centre (degrees from the x axis).
    #[arg(long, allow_negative_numbers = true)]
    pub attitude_deg: Option<f64>,
    /// Radial squeeze rate ε̇ (1/s).
    #[arg(long, allow_negative_numbers = true)]
    pub eps_dot: Option<f64>,
    /// Whirl rate φ̇ (rad/s).
    #[arg(long, allow_negative_numbers = true)]
    pub phi_dot: Option<f64>,
    /// Journal x position (m).
    #[arg(long, allow_negative_numbers = true)]
    pub x_m: Option<f64>,
    /// Journal y position (m).
    #[arg(long, allow_negative_numbers = true)]
    pub y_m: Option<f64>,
    /// Journal x velocity (m/s).
    #[arg(long, allow_negative_numbers = true)]
    pub vx_m_s: Option<f64>,
    /// Journal y velocity (m/s).
    #[arg(long, allow_negative_numbers = true)]
    pub vy_m_s: Option<f64>,
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Write the pressure field as CSV (theta_rad, z_m, p_pa).
    #[arg(long)]
    pub csv: Option<PathBuf>,
}

pub fn main(a: Args) -> anyhow::Result<Outcome> {
    let cfg = gearsfd::config::RunConfig::from_toml(a.config.load("default")?.0)?;
    let c = cfg.sfd.clearance_m;
    let (x, y, vx, vy) = if a.x_m.is_some() || a.y_m.is_some() || a.vx_m_s.is_some() || a.vy_m_s.is_some() {
        (a.x_m.unwrap_or(0.0), a.y_m.unwrap_or(0.0), a.vx_m_s.unwrap_or(0.0), a.vy_m_s.unwrap_or(0.0))
    } else {
        let eps = a.eps.unwrap_or(0.0);
        if !(eps.is_finite() && (0.0..1.0).contains(&eps)) {
            return Err(crate::Usage(format!("--eps = {eps}: must be in [0, 1)")).into());
        }
        film_state_from_polar(
            eps,
            a.attitude_deg.unwrap_or(0.0).to_radians(),
            a.eps_dot.unwrap_or(0.0),
            a.phi_dot.unwrap_or(0.0),
            c,
        )
    };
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
        // written to PATH.partial and renamed, so a failed write (a full disk) leaves no truncated file
        let tmp = gearsfd::record::partial_path(&path);
        let write = || -> std::io::Result<()> {
            let mut w = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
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
            w.into_inner().map_err(std::io::IntoInnerError::into_error)?.sync_all()?;
            std::fs::rename(&tmp, &path)
        };
        if let Err(e) = write() {
            let _ = std::fs::remove_file(&tmp);
            return Err(anyhow::Error::new(e).context(format!("writing {}", path.display())));
        }
    }
    Ok(Outcome::Complete)
}
