//! `gyrofree design`: places an array on a device's surface for the least error (FORMATS.md
//! "Array design"). The search is the library's ([`gyrofree::design::design`]); this command
//! reads the surface, the motions and the start, writes the array file and prints the figures.

use crate::cli::DesignArgs;
use crate::error::CliError;
use crate::stdout::{Stdout, outln};
use gyrofree::design::{DesignMotion, Kind, RateSensor, Request, Surface};
use gyrofree::so3::Vec3;
use gyrofree_io::{read_array, read_scenario, refuse_overwriting};
use gyrofree_mesh::Mesh;

/// The gyroscope of `--rate-sensor`: noise and bias prior, rad/s.
const RATE_NOISE: f64 = 0.017;
const RATE_BIAS_SD: f64 = 0.05;

pub fn run(a: &DesignArgs, out: &mut Stdout) -> super::Result {
    let mut inputs = vec![("--surface", a.surface.as_path())];
    inputs.extend(a.start.as_deref().map(|p| ("--start", p)));
    inputs.extend(
        a.motion
            .iter()
            .filter(|m| *m != "demo")
            .map(|m| ("--motion", std::path::Path::new(m))),
    );
    refuse_overwriting(&inputs, &[("--out", &a.out)])?;
    if !(a.noise.is_finite() && a.noise > 0.0) {
        return Err(CliError::Usage(format!(
            "--noise {}: must be a positive noise level in m/s²",
            a.noise
        )));
    }
    if !(a.min_spacing.is_finite() && a.min_spacing >= 0.0) {
        return Err(CliError::Usage(format!(
            "--min-spacing {}: must be a distance of 0 mm or more",
            a.min_spacing
        )));
    }
    if let Some(r) = a.rate
        && !(r.is_finite() && r > 0.0)
    {
        return Err(CliError::Usage(format!(
            "--rate {r}: must be a positive rate in Hz"
        )));
    }
    let scale = a.unit.metres();
    let mesh = gyrofree_mesh::read_mesh(&a.surface)?;
    let surface = surface_of(&mesh, scale).map_err(|e| in_surface(e, a))?;
    let start = a.start.as_deref().map(read_array).transpose()?;
    let motions = motions(a)?;
    let kind = match (a.triads, a.single) {
        (Some(n), _) => Kind::Triads(n),
        (_, Some(n)) => Kind::Single(n),
        _ => unreachable!("clap requires one of --triads and --single"),
    };
    let req = Request {
        surface: &surface,
        kind,
        rate_sensor: a.rate_sensor.then_some(RateSensor {
            noise: RATE_NOISE,
            bias_sd: RATE_BIAS_SD,
        }),
        motions: &motions,
        noise: a.noise,
        start: start.as_ref(),
        min_spacing: a.min_spacing * 1e-3,
        reference_point: a.reference_point.unwrap_or_else(Vec3::zeros) * scale,
        seed: a.seed,
    };
    let d = gyrofree::design::design(&req).map_err(|e| in_surface(e, a))?;
    gyrofree_io::write_array(&a.out, &d.array)?;
    if a.json {
        outln!(
            out,
            "{}",
            serde_json::to_string_pretty(&d.figures()).unwrap_or_default()
        );
    } else {
        outln!(
            out,
            "wrote {} ({} channels)",
            a.out.display(),
            d.array.len()
        );
        outln!(
            out,
            "information limit, RMS over the motions: ω {:.4} rad/s, α {:.1} rad/s²",
            d.bound_omega,
            d.bound_alpha
        );
        if let Some((w, al)) = d.start_bound {
            outln!(out, "--start's: ω {w:.4} rad/s, α {al:.1} rad/s²");
        } else if a.start.is_some() {
            outln!(out, "--start's: it does not determine the motion");
        }
        outln!(
            out,
            "design matrix condition number {:.1}; smallest spacing {:.2} mm",
            d.condition,
            d.min_spacing_mm
        );
    }
    Ok(())
}

fn in_surface(e: gyrofree::Error, a: &DesignArgs) -> CliError {
    match e {
        gyrofree::Error::Design(m) => CliError::Usage(format!("{}: {m}", a.surface.display())),
        other => other.into(),
    }
}

/// The surface of a mesh or point set read by `read_mesh`, times `scale` (to m).
fn surface_of(mesh: &Mesh, scale: f64) -> Result<Surface, gyrofree::Error> {
    let (triangles, points) = mesh.surface(scale).map_err(gyrofree::Error::Design)?;
    Surface::new(triangles, points)
}

/// The motions: the built-in impact turned to each body axis, or the scenarios given.
fn motions(a: &DesignArgs) -> Result<Vec<DesignMotion>, CliError> {
    let names: Vec<String> = if a.motion.is_empty() {
        vec!["demo".into()]
    } else {
        a.motion.clone()
    };
    let mut out = Vec::new();
    for name in &names {
        let demo = name == "demo";
        let mut scenario = if demo {
            gyrofree_io::builtin::scenario()
        } else {
            read_scenario(std::path::Path::new(name))?
        };
        if let Some(r) = a.rate {
            scenario.sample_rate = r;
        }
        let tr =
            gyrofree::sim::simulate(&scenario).map_err(|source| gyrofree::Error::Scenario {
                path: (!demo).then(|| name.into()),
                source,
            })?;
        let motion = DesignMotion::from_trajectory(&tr);
        if demo {
            out.extend(motion.about_each_axis());
        } else {
            out.push(motion);
        }
    }
    Ok(out)
}
