//! Tables of named columns, the one source of the CSV files the CLI writes and of the
//! pandas DataFrames the Python module returns for the same results (`dec frf --measured
//! --format csv` and `dec.frf(..., as_frame=True)`, `dec group --format long` and
//! `dec.group(..., as_frame=True)`): a front end only writes the table out.

use std::fmt::Write as _;

use crate::measured::MeasuredPoint;

/// One column of a table.
#[derive(Debug, Clone, PartialEq)]
pub enum TidyColumn {
    /// Numbers; NaN is a missing value (an empty CSV field, NaN in a frame).
    Float(Vec<f64>),
    /// Whole numbers.
    Int(Vec<i64>),
    /// Text.
    Text(Vec<String>),
}

impl TidyColumn {
    fn len(&self) -> usize {
        match self {
            Self::Float(v) => v.len(),
            Self::Int(v) => v.len(),
            Self::Text(v) => v.len(),
        }
    }
}

/// Columns in order, all of one length.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TidyTable {
    /// (name, values).
    pub columns: Vec<(&'static str, TidyColumn)>,
}

impl TidyTable {
    /// The number of rows (that of the first column).
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, |(_, c)| c.len())
    }

    /// The CSV text: a header of the names, then one line per row; numbers in Rust's
    /// shortest round-trip form (`{:?}`: read back bit for bit), NaN as an empty field,
    /// text quoted as RFC 4180 quotes it when it holds a comma, quote or line break.
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        let names: Vec<&str> = self.columns.iter().map(|(n, _)| *n).collect();
        out.push_str(&names.join(","));
        out.push('\n');
        for row in 0..self.rows() {
            for (k, (_, column)) in self.columns.iter().enumerate() {
                if k > 0 {
                    out.push(',');
                }
                match column {
                    TidyColumn::Float(v) => {
                        if let Some(x) = v.get(row).filter(|x| !x.is_nan()) {
                            let _ = write!(out, "{x:?}");
                        }
                    }
                    TidyColumn::Int(v) => {
                        if let Some(x) = v.get(row) {
                            let _ = write!(out, "{x}");
                        }
                    }
                    TidyColumn::Text(v) => {
                        if let Some(s) = v.get(row) {
                            out.push_str(&quote(s));
                        }
                    }
                }
            }
            out.push('\n');
        }
        out
    }
}

fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The table of a measured FRF (`dec frf --measured --format csv`): its harmonics then
/// its bins, `kind` saying which, with the coherence, the 95% bounds (missing where
/// ν ≤ 2) and the degrees of freedom.
pub fn measured_table(harmonics: &[MeasuredPoint], bins: &[MeasuredPoint]) -> TidyTable {
    let mut kind = Vec::new();
    let mut dof = Vec::new();
    let mut values: [Vec<f64>; 10] = Default::default();
    let or_nan = |v: Option<f64>| v.unwrap_or(f64::NAN);
    for (name, points) in [("harmonic", harmonics), ("bin", bins)] {
        for p in points {
            kind.push(name.to_string());
            dof.push(i64::try_from(p.dof).unwrap_or(i64::MAX));
            for (column, v) in values.iter_mut().zip([
                p.frequency_hz,
                p.re,
                p.im,
                p.gain,
                p.phase_deg,
                p.coherence,
                or_nan(p.gain_ci95[0]),
                or_nan(p.gain_ci95[1]),
                or_nan(p.phase_ci95_deg[0]),
                or_nan(p.phase_ci95_deg[1]),
            ]) {
                column.push(v);
            }
        }
    }
    let names = [
        "frequency_hz",
        "re",
        "im",
        "gain",
        "phase_deg",
        "coherence",
        "gain_ci95_lo",
        "gain_ci95_hi",
        "phase_ci95_lo_deg",
        "phase_ci95_hi_deg",
    ];
    let mut columns = vec![("kind", TidyColumn::Text(kind))];
    columns.extend(
        names
            .into_iter()
            .zip(values)
            .map(|(n, v)| (n, TidyColumn::Float(v))),
    );
    columns.push(("dof", TidyColumn::Int(dof)));
    TidyTable { columns }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_writes_missing_values_empty_and_quotes_text() {
        let table = TidyTable {
            columns: vec![
                (
                    "name",
                    TidyColumn::Text(vec!["a,b".into(), "say \"hi\"".into()]),
                ),
                ("x", TidyColumn::Float(vec![0.1, f64::NAN])),
                ("n", TidyColumn::Int(vec![3, -1])),
            ],
        };
        assert_eq!(
            table.to_csv(),
            "name,x,n\n\"a,b\",0.1,3\n\"say \"\"hi\"\"\",,-1\n"
        );
        assert_eq!(table.rows(), 2);
    }

    #[test]
    fn numbers_round_trip_bit_for_bit() {
        let values = [std::f64::consts::PI, 1e-300, -2.5e17, 0.1 + 0.2];
        let table = TidyTable {
            columns: vec![("v", TidyColumn::Float(values.to_vec()))],
        };
        let text = table.to_csv();
        let back: Vec<f64> = text
            .lines()
            .skip(1)
            .map(|l| l.parse().expect("number"))
            .collect();
        assert_eq!(back, values);
    }
}
