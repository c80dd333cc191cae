//! Readers and writers of gyrofree's file formats (FORMATS.md), one module per format:
//!
//! | module | format |
//! |---|---|
//! | [`json`] | array file and scenario file (capped size, serde, validated; scenarios with the feature `sim`) |
//! | [`builtin`] | the demo's built-in array and scenario |
//! | [`isomme`] | ISO-MME tests (ISO/TS 13499): `.mme`, folder or `.zip`, in and out |
//! | [`data`] | data CSV: what the sensors read (streamed in blocks, two parser threads) |
//! | [`kinematics`] | kinematics CSV: what `reconstruct` writes (formatted by two threads) |
//! | [`export`] | brain-model inputs: LS-DYNA keyword deck, Abaqus input, MAT-file level 5 (`impact`) |
//! | [`formats`] | every record format behind one entry each way: open, write, the files of an output |
//! | [`atomic`] | atomic output (temporary file beside the target, then rename) |
//! | [`guard`] | the one output guard: no output names an input or another output |
//! | [`table`] | any CSV with `t`, whole, written back with the same header and rows |
//! | [`number`] | exact decimal parsing (fast path) and shortest round-trip printing |
//!
//! Every reader names the file and the line and column (CSV) or the line/column or field (JSON)
//! of what is wrong; every writer is atomic and refuses non-finite values, so no NaN and no
//! half-written file reaches a user.

pub mod atomic;
pub mod builtin;
pub mod data;
pub mod dts;
mod error;
pub mod export;
pub mod formats;
pub mod guard;
pub mod iso_array;
pub mod isomme;
pub mod json;
pub mod kinematics;
pub mod number;
mod ordered;
pub mod table;

pub use atomic::{
    Outputs, Sink, Target, remove_temporaries, resolve, stage_text, write_atomic, write_text,
};
pub use data::{read_data_from, stage_data, write_data};
pub use error::Error;
pub use export::{
    AxisMap, ExportOptions, ExportTarget, OptionError, RotationAs, Units, stage_export,
    write_export,
};
pub use formats::{
    OpenedRecord, Origin, batch_output, input_paths, open_record, output_paths, read_data,
    write_output,
};
pub use guard::refuse_overwriting;
pub use iso_array::iso_array;
pub use json::{array_from_str, array_to_string, read_array, write_array};
#[cfg(feature = "sim")]
pub use json::{read_scenario, scenario_from_str};
pub use kinematics::{
    KINEMATICS_HEADER, read_kinematics, read_series, stage_kinematics, write_kinematics,
    write_kinematics_to,
};
pub use number::{push_f64, push_row};
pub use table::{Table, read_table, write_table};
