//! Temporary: profile the whole chain.
use gyrofree::{Kinematics, Method, Options, Readings, Workspace, reconstruct, reconstruct_into};
use gyrofree_so3::{Mat3, Vec3, hat, hat_squared};
const N: usize = 1_000_000;
const FS: f64 = 20_000.0;
fn motion(t: f64) -> (Vec3, Vec3) {
    let w = Vec3::new(
        20.0 * (7.0 * t).sin() + 5.0,
        15.0 * (3.0 * t).cos(),
        -10.0 + 8.0 * (11.0 * t).sin(),
    );
    let a = Vec3::new(
        140.0 * (7.0 * t).cos(),
        -45.0 * (3.0 * t).sin(),
        88.0 * (11.0 * t).cos(),
    );
    (w, a)
}
fn main() {
    let method: Method = std::env::args()
        .nth(1)
        .unwrap_or("fused".into())
        .parse()
        .unwrap();
    let reps: usize = std::env::args().nth(2).map_or(5, |s| s.parse().unwrap());
    let skip_quality = std::env::args().nth(3).is_some();
    let t: Vec<f64> = (0..N).map(|i| i as f64 / FS).collect();
    let p: Vec<Mat3> = t
        .iter()
        .map(|&t| {
            let (w, a) = motion(t);
            hat_squared(&w) + hat(&a)
        })
        .collect();
    let array = gyrofree::builtin::array();
    let ref_q = Vec3::new(1.0, -2.0, 9.0);
    let mut values = Vec::with_capacity(N * array.len());
    for pk in &p {
        values.extend(array.ideal_readings(pk, &ref_q));
    }
    let readings = Readings {
        t: t.clone(),
        values,
        channels: array.len(),
    };
    let opts = Options {
        method,
        skip_quality,
        ..Options::default()
    };
    let (mut ws, mut out) = (Workspace::default(), Kinematics::default());
    for _ in 0..reps {
        let s = std::time::Instant::now();
        reconstruct_into(&array, &readings, &opts, &mut ws, &mut out).unwrap();
        eprintln!("into {:?} {}", s.elapsed(), out.omega[N / 2].x);
    }
    let s = std::time::Instant::now();
    let k = reconstruct(&array, &readings, &opts).unwrap();
    eprintln!("fresh {:?} {}", s.elapsed(), k.omega[N / 2].x);
}
