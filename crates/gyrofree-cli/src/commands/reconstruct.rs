//! `gyrofree reconstruct`: readings in, kinematics out.

use super::warn_all;
use crate::cli::ReconstructArgs;
use crate::guard::refuse_overwriting;
use gyrofree::{Options, Pipeline};
use gyrofree_io::{read_array, read_data, write_kinematics};

pub fn run(a: &ReconstructArgs) -> super::Result {
    // An ISO-MME test given as a folder: its .mme file is the input an output may not replace.
    let data_mme = gyrofree_io::isomme::mme_path(&a.data).unwrap_or_else(|| a.data.clone());
    refuse_overwriting(
        &[
            ("--array", &a.array),
            ("--data", &a.data),
            ("--data", &data_mme),
        ],
        &[("--out", &a.out)],
    )?;
    let array = read_array(&a.array)?;
    let options = Options {
        method: a.method.into(),
        omega0: a.omega0,
        skip_quality: !a.quality,
        ..Options::default()
    };
    // The array is factored once, before the (large) data file is read.
    let mut pipeline = Pipeline::new(&array, options).map_err(|e| e.in_file(Some(&a.array)))?;
    super::warn_conditioning(&pipeline, &a.array);
    let readings = read_data(&a.data, &array)?;
    let (kin, warnings) = pipeline.run_filtered(readings, a.cfc, a.output_cfc, a.padding.into())?;
    warn_all(&warnings);
    super::warn_diagnostics(&kin, &a.data);
    if gyrofree_io::isomme::is_output(&a.out) {
        let meta = if gyrofree_io::isomme::is_test(&a.data) {
            gyrofree_io::isomme::meta(&a.data, &array)?
        } else {
            gyrofree_io::isomme::Meta::default()
        };
        let cfc = a.output_cfc.map(|c| c.number() as u32);
        gyrofree_io::isomme::write_test(&a.out, &kin, &meta, cfc)?;
    } else {
        write_kinematics(&a.out, &kin)?;
    }
    Ok(())
}
