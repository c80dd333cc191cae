//! `gyrofree design`: places an array on a device's surface for the least error (FORMATS.md
//! "Array design"). The search is the library's ([`gyrofree::design::design`]); this command
//! reads the surface, the motions and the start, writes the array file and prints the figures.

use crate::cli::DesignArgs;
use crate::error::CliError;
use crate::stdout::{Stdout, outln};
use gyrofree::design::{DesignMotion, Kind, RateSensor, Request, Surface};
use gyrofree::so3::{Mat3, Vec3};
use gyrofree_io::{read_array, read_scenario, refuse_overwriting};
use gyrofree_mesh::{Mesh, Topology};

/// VTK cell types that are surfaces: triangle, polygon, pixel, quad (and strips, fanned by
/// their triangles).
const SURFACE_CELLS: [u32; 5] = [5, 6, 7, 8, 9];

/// The gyroscope of `--rate-sensor`: noise and bias prior, rad/s.
const RATE_NOISE: f64 = 0.017;
const RATE_BIAS_SD: f64 = 0.05;

pub fn run(a: &DesignArgs, out: &mut Stdout) -> super::Result {
    let mut inputs = vec![("--surface", a.surface.as_path())];
    inputs.extend(a.start.as_deref().map(|p| ("--start", p)));
    refuse_overwriting(&inputs, &[("--out", &a.out)])?;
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
    let opt = |x: Option<f64>| x.map_or(serde_json::Value::Null, serde_json::Value::from);
    if a.json {
        let v = serde_json::json!({
            "bound_omega": d.bound_omega,
            "bound_alpha": d.bound_alpha,
            "start_bound_omega": opt(d.start_bound.map(|b| b.0)),
            "start_bound_alpha": opt(d.start_bound.map(|b| b.1)),
            "condition": if d.condition.is_finite() { serde_json::Value::from(d.condition) } else { serde_json::Value::Null },
            "min_spacing_mm": d.min_spacing_mm,
        });
        outln!(
            out,
            "{}",
            serde_json::to_string_pretty(&v).unwrap_or_default()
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

/// The triangles (faces fanned) or points of a mesh read by `read_mesh`, times `scale`.
fn surface_of(mesh: &Mesh, scale: f64) -> Result<Surface, gyrofree::Error> {
    let p = |i: usize| mesh.points.get(i).map(|x| x * scale);
    let mut triangles = Vec::new();
    let mut fan = |cell: &[usize]| {
        for w in 1..cell.len().saturating_sub(1) {
            if let (Some(a), Some(b), Some(c)) = (p(cell[0]), p(cell[w]), p(cell[w + 1])) {
                triangles.push([a, b, c]);
            }
        }
    };
    let points = match &mesh.topology {
        Topology::Points => mesh.points.iter().map(|x| x * scale).collect(),
        Topology::Polygons(cells) => {
            cells.iter().for_each(|c| fan(c));
            Vec::new()
        }
        Topology::Unstructured { cells, types } => {
            if let Some(t) = types.iter().find(|t| !SURFACE_CELLS.contains(t)) {
                return Err(gyrofree::Error::Design(format!(
                    "the mesh has cells of VTK type {t}, which are not surface cells (triangles, \
                     quads or polygons): sensors sit on a surface"
                )));
            }
            for (c, t) in cells.iter().zip(types) {
                match (*t, c.len()) {
                    // A pixel's corners go 0, 1, 3, 2 around it.
                    (8, 4) => fan(&[c[0], c[1], c[3], c[2]]),
                    // A strip: triangles of consecutive corners.
                    (6, _) => c.windows(3).for_each(&mut fan),
                    _ => fan(c),
                }
            }
            Vec::new()
        }
    };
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
        let omega: Vec<Vec3> = tr.samples.iter().map(|s| s.omega).collect();
        let dt = 1.0 / tr.sample_rate;
        if demo {
            // The impact about each body axis in turn: the axes cycled.
            let cycle = Mat3::new(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
            let mut r = Mat3::identity();
            for _ in 0..3 {
                out.push(DesignMotion {
                    omega: omega.iter().map(|w| r * w).collect(),
                    dt,
                });
                r = cycle * r;
            }
        } else {
            out.push(DesignMotion { omega, dt });
        }
    }
    Ok(out)
}
