//! `gyrofree simulate`: a scenario and an array in, readings (and the ground truth) out.

use super::progress;
use crate::cli::SimulateArgs;
use crate::error::CliError;
use gyrofree::truth_kinematics;
use gyrofree_io::refuse_overwriting;
use gyrofree_io::{Outputs, read_array, read_scenario, stage_data, stage_kinematics};

pub fn run(a: &SimulateArgs) -> super::Result {
    let mut outputs = vec![("--data", a.data.as_path())];
    if let Some(t) = &a.truth {
        outputs.push(("--truth", t.as_path()));
    }
    refuse_overwriting(
        &[("--scenario", &a.scenario), ("--array", &a.array)],
        &outputs,
    )?;
    let scenario = read_scenario(&a.scenario)?;
    let array = read_array(&a.array)?;
    let scenario_error = |source| gyrofree::Error::Scenario {
        path: Some(a.scenario.clone()),
        source,
    };
    // Refuse what would not fit in memory before allocating any of it.
    scenario
        .check_record_size(array.len())
        .map_err(scenario_error)?;
    let mut bar = progress("simulating");
    let tr = gyrofree::sim::simulate_with_progress(&scenario, &mut bar).map_err(scenario_error)?;
    let rec = gyrofree::sim::record(&tr, &array, &scenario.sensor_errors);
    if let Some(s) = rec.first_non_finite() {
        return Err(CliError::Usage(format!(
            "{}: the readings of {} overflow at sample {} (t = {} s, line {} of {}): the scenario's motion is too violent to read; nothing was written",
            a.scenario.display(),
            a.array.display(),
            s + 1,
            gyrofree::record::describe_time(rec.readings.t()[s]),
            s + 2,
            a.data.display()
        )));
    }
    // Both files or neither: each is staged in a temporary file, both are renamed at the end.
    let mut out = Outputs::new();
    let r = &rec.readings;
    stage_data(
        &mut out,
        &a.data,
        &array,
        r,
        &rec.clipped,
        &rec.rate_clipped,
    )?;
    if let Some(truth) = &a.truth {
        stage_kinematics(
            &mut out,
            truth,
            &truth_kinematics(&tr, &array.reference_point()),
        )?;
    }
    out.commit()?;
    Ok(())
}
