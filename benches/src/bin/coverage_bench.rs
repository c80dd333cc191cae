//! Whether each method's error bars cover the truth (issue #41): on noisy, biased records of
//! the planted-fault benchmark's motions and arrays (`gyrofree_benches::faults`, no fault), the
//! share of samples whose true ω, α and specific force lie within 2 sd, per axis, with the
//! median sd over the median |error|; and per measure (PLA, PRV, PRA, HIC15, BrIC, DAMAGE) the
//! share of records within 2 sd and the same ratio.
//!
//! `cargo run --release -p gyrofree-benches --bin coverage_bench [RECORDS]` (env `METHOD`:
//! fused, integrate or sqrt, default all three; `MOTION`: impact (default), tumble, slow or
//! long (50 s at 1 kHz, its measures only with `LONG_MEASURES`); `TRIADS`: 4 (default) or 6;
//! `DURATION`: the records cut to this many seconds; `VERBOSE`: each record's measures). Integrate starts from the true ω(0).

use gyrofree::metrics::{MeasureOptions, Measures};
use gyrofree::{Method, Options, Pipeline};
use gyrofree_benches::faults::{Motion, array, scenario};
use gyrofree_truth::coverage::{Coverage, median};

/// One line of a series' coverage.
fn line(c: &Coverage, name: &str) -> String {
    let s = c.shares().map(|x| 100.0 * x);
    format!(
        "{name:>6}: within 2 sd {:5.1} {:5.1} {:5.1} %, median sd / median |error| {:.2}",
        s[0],
        s[1],
        s[2],
        c.ratio()
    )
}

fn pick(m: &Measures) -> [Option<f64>; 6] {
    [m.pla_g, m.prv, m.pra, m.hic15, m.bric, m.damage]
}

fn main() {
    let records: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(20);
    let motion = match std::env::var("MOTION").as_deref() {
        Ok("tumble") => Motion::Tumble,
        Ok("slow") => Motion::Slow,
        Ok("long") => Motion::LongSlow,
        _ => Motion::Impact,
    };
    let triads: usize = std::env::var("TRIADS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(4);
    let methods = match std::env::var("METHOD").as_deref() {
        Ok("fused") => vec![Method::Fused],
        Ok("integrate") => vec![Method::Integrate],
        Ok("sqrt") => vec![Method::Sqrt],
        _ => vec![Method::Fused, Method::Integrate, Method::Sqrt],
    };
    let names = ["PLA", "PRV", "PRA", "HIC15", "BrIC", "DAMAGE"];
    for method in methods {
        let (mut w, mut a, mut f) = (
            Coverage::default(),
            Coverage::default(),
            Coverage::default(),
        );
        let mut inside = [0usize; 6];
        let mut counted = [0usize; 6];
        let (mut sds, mut errs) = (vec![Vec::new(); 6], vec![Vec::new(); 6]);
        for seed in 0..records {
            let geo = array(triads, seed);
            let mut sc = scenario(motion, seed, 0.0);
            if let Some(d) = std::env::var("DURATION").ok().and_then(|s| s.parse().ok()) {
                sc.duration = d;
            }
            let (tr, rec) = gyrofree::simulate_record(&sc, &geo).expect("simulates");
            let truth = gyrofree::truth_kinematics(&tr, &geo.reference_point());
            let options = Options {
                method,
                uncertainty: true,
                omega0: (method == Method::Integrate).then_some(truth.omega[0]),
                ..Options::default()
            };
            let out = Pipeline::new(&geo, options)
                .expect("pipeline")
                .run(rec.readings.clone())
                .expect("runs");
            let k = &out.kinematics;
            let Some(sd) = k.sd.as_ref() else {
                println!("{method} seed {seed}: no figures");
                continue;
            };
            w.add(&k.omega, &sd.omega, &truth.omega);
            a.add(&k.alpha, &sd.alpha, &truth.alpha);
            f.add(&k.acc, &sd.acc, &truth.acc);
            if motion == Motion::LongSlow && std::env::var_os("LONG_MEASURES").is_none() {
                continue;
            }
            let anat = geo.anatomical_from_body();
            let opts = MeasureOptions::default();
            let tm = gyrofree::kinematics_measures(&truth, &anat, &opts).expect("truth measures");
            let Some(post) = out.posterior.as_ref() else {
                continue;
            };
            let (m, s) =
                gyrofree::measures_with_uncertainty(k, post, &anat, &opts, gyrofree::DEFAULT_DRAWS)
                    .expect("measures");
            for (i, ((v, t), s)) in pick(&m)
                .into_iter()
                .zip(pick(&tm))
                .zip([s.pla_g, s.prv, s.pra, s.hic15, s.bric, s.damage])
                .enumerate()
            {
                if let (Some(v), Some(t), Some(s)) = (v, t, s) {
                    let e = (v - t).abs();
                    counted[i] += 1;
                    inside[i] += usize::from(e <= 2.0 * s);
                    sds[i].push(s);
                    errs[i].push(e);
                    if std::env::var_os("VERBOSE").is_some() {
                        println!("  seed {seed} {}: {v:.5} ± {s:.5}, truth {t:.5}", names[i]);
                    }
                }
            }
        }
        println!("{method}, {records} records of {motion:?} on {triads} triads");
        println!("{}", line(&w, "omega"));
        println!("{}", line(&a, "alpha"));
        println!("{}", line(&f, "acc"));
        for i in 0..6 {
            if counted[i] > 0 {
                println!(
                    "{:>6}: within 2 sd {:5.1} % of {}, median sd / median |error| {:.2}",
                    names[i],
                    100.0 * inside[i] as f64 / counted[i] as f64,
                    counted[i],
                    median(sds[i].clone()) / median(errs[i].clone())
                );
            }
        }
    }
}
