//! `gyrofree filter`: SAE J211 zero-phase filtering of the columns of any CSV with a t column.

use super::warn_all;
use crate::cli::FilterArgs;
use crate::error::CliError;
use gyrofree::metrics::filter::filter;
use gyrofree_io::refuse_overwriting;
use gyrofree_io::{read_table, write_table};

pub fn run(a: &FilterArgs) -> super::Result {
    refuse_overwriting(&[("--data", &a.data)], &[("--out", &a.out)])?;
    let table = read_table(&a.data)?;
    let tc = table.column("t")?;
    let t = table.numbers(tc)?;
    let dt = uniform_step(&t, &table)?;
    let columns: Vec<usize> = match &a.columns {
        Some(names) => names
            .iter()
            .map(|n| {
                if n == "t" {
                    Err(CliError::Usage(format!(
                        "{}: --columns names t, which is not filtered",
                        a.data.display()
                    )))
                } else {
                    Ok(table.column(n)?)
                }
            })
            .collect::<Result<_, _>>()?,
        None => (0..table.header.len()).filter(|&i| i != tc).collect(),
    };
    let mut replaced = Vec::with_capacity(columns.len());
    let mut low_rate = None;
    for c in columns {
        let x = table.numbers(c)?;
        let (y, w) = filter(&x, dt, a.cfc, a.padding)
            .map_err(|e| gyrofree::Error::from(e).in_file(Some(&a.data)))?;
        low_rate = low_rate.or(w);
        replaced.push((c, y));
    }
    warn_all(low_rate.as_slice());
    write_table(&a.out, &table, &replaced)?;
    Ok(())
}

/// The common sample interval, or an error naming the first line whose interval differs.
fn uniform_step(t: &[f64], table: &gyrofree_io::Table) -> Result<f64, CliError> {
    let named = |what: String, line: usize| {
        CliError::File(gyrofree_io::Error::csv(&table.path, line, Some("t"), what))
    };
    if t.len() < 2 {
        return Err(named(
            format!("{} sample(s): filtering needs at least 2", t.len()),
            table.header_line,
        ));
    }
    let h = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    for (k, w) in t.windows(2).enumerate() {
        let d = w[1] - w[0];
        if d <= 0.0 {
            return Err(named(
                format!("time {} does not increase (previous {})", w[1], w[0]),
                table.lines[k + 1],
            ));
        }
        if (d - h).abs() > gyrofree::record::UNIFORM_TOLERANCE * h {
            return Err(named(
                format!(
                    "sampling interval {d} s differs from the record's {h} s: filtering needs uniform sampling"
                ),
                table.lines[k + 1],
            ));
        }
    }
    Ok(h)
}
