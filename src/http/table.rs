//! The columnar form of an answer: equally long numeric columns, written
//! as CSV ([`Table::to_csv`]) or as an Arrow IPC stream
//! ([`super::arrow::encode`]).

use super::finite::NotFinite;

/// The values of one column.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// Numbers, all present.
    Numbers(Vec<f64>),
    /// Numbers with gaps (`None`: an empty CSV cell, an Arrow null).
    Gaps(Vec<Option<f64>>),
    /// Indices (DOFs, modes), as unsigned integers.
    Indices(Vec<u64>),
}

impl Values {
    /// The number of rows.
    pub fn len(&self) -> usize {
        match self {
            Self::Numbers(v) => v.len(),
            Self::Gaps(v) => v.len(),
            Self::Indices(v) => v.len(),
        }
    }

    /// Whether the column has no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Row `r` as CSV text (empty for a gap or past the end).
    fn cell(&self, r: usize) -> String {
        match self {
            Self::Numbers(v) => v.get(r).map_or_else(String::new, |&x| csv_number(x)),
            Self::Gaps(v) => v
                .get(r)
                .copied()
                .flatten()
                .map_or_else(String::new, csv_number),
            Self::Indices(v) => v.get(r).map_or_else(String::new, u64::to_string),
        }
    }
}

/// A named column, the unit of its values ("" when dimensionless), and
/// the JSON pointer of the array of the JSON answer it holds (none for a
/// column the JSON answer has no array of, such as the DOF indices of mode
/// shapes).
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    pub name: String,
    pub unit: &'static str,
    pub pointer: Option<String>,
    pub values: Values,
}

impl Column {
    /// A column of numbers.
    pub fn numbers(name: impl Into<String>, unit: &'static str, values: Vec<f64>) -> Self {
        Self {
            name: name.into(),
            unit,
            pointer: None,
            values: Values::Numbers(values),
        }
    }

    /// A column of numbers with gaps.
    pub fn gaps(name: impl Into<String>, unit: &'static str, values: Vec<Option<f64>>) -> Self {
        Self {
            name: name.into(),
            unit,
            pointer: None,
            values: Values::Gaps(values),
        }
    }

    /// A column of indices.
    pub fn indices(name: impl Into<String>, values: impl IntoIterator<Item = usize>) -> Self {
        Self {
            name: name.into(),
            unit: "",
            pointer: None,
            values: Values::Indices(values.into_iter().map(|i| i as u64).collect()),
        }
    }
}

impl Column {
    /// A column of numbers holding the JSON answer's top-level array `name`.
    pub fn field(name: &str, unit: &'static str, values: Vec<f64>) -> Self {
        Self::numbers(name, unit, values).at(format!("/{name}"))
    }

    /// A column of numbers with gaps holding the top-level array `name`.
    pub fn field_gaps(name: &str, unit: &'static str, values: Vec<Option<f64>>) -> Self {
        Self::gaps(name, unit, values).at(format!("/{name}"))
    }

    /// The column, as the array at `pointer` of the JSON answer.
    pub fn at(mut self, pointer: impl Into<String>) -> Self {
        self.pointer = Some(pointer.into());
        self
    }
}

/// A table of equally long columns.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    pub columns: Vec<Column>,
}

impl Table {
    /// A table from its columns.
    pub fn new(columns: Vec<Column>) -> Self {
        Self { columns }
    }

    /// `Ok(())` when every number is finite, else the first bad one's JSON
    /// pointer (its column's, with the row): a tight pass over the
    /// columns, where walking the answer through serde cost a tenth of a
    /// large Arrow answer's time.
    pub fn check_finite(&self) -> Result<(), NotFinite> {
        for col in &self.columns {
            let bad = match &col.values {
                Values::Numbers(v) => v.iter().position(|x| !x.is_finite()),
                Values::Gaps(v) => v.iter().position(|x| x.is_some_and(|x| !x.is_finite())),
                _ => None,
            };
            if let Some(row) = bad {
                let at = col.pointer.clone().unwrap_or_else(|| col.name.clone());
                return Err(NotFinite(format!("{at}/{row}")));
            }
        }
        Ok(())
    }

    /// The number of rows (of the longest column).
    pub fn rows(&self) -> usize {
        self.columns
            .iter()
            .map(|c| c.values.len())
            .max()
            .unwrap_or(0)
    }

    /// RFC 4180 CSV with a header row; numbers in shortest round-trip form.
    pub fn to_csv(&self) -> String {
        let rows = self.rows();
        let mut out = String::with_capacity(rows * self.columns.len() * 20);
        let names: Vec<&str> = self.columns.iter().map(|c| c.name.as_str()).collect();
        out.push_str(&names.join(","));
        out.push_str("\r\n");
        for r in 0..rows {
            for (i, col) in self.columns.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                out.push_str(&col.values.cell(r));
            }
            out.push_str("\r\n");
        }
        out
    }
}

/// `v` in the shortest form that reads back to it, with an exponent where
/// that is shorter (`1e-20`, not `0.00000000000000000001`): JSON's number
/// syntax, which every CSV reader takes.
fn csv_number(v: f64) -> String {
    serde_json::to_string(&v).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_non_finite_number_is_named_by_its_pointer_and_row() {
        let t = |b: Vec<Option<f64>>| {
            Table::new(vec![
                Column::numbers("a", "m", vec![1.0, 2.5, 0.0]),
                Column::gaps("b", "", b).at("/b"),
            ])
        };
        assert!(t(vec![None, Some(1.0), None]).check_finite().is_ok());
        let bad = t(vec![None, Some(1.0), Some(f64::NAN)]).check_finite();
        assert_eq!(bad.unwrap_err().0, "/b/2");
        let inf = Table::new(vec![Column::numbers("a", "m", vec![f64::INFINITY])]);
        assert_eq!(inf.check_finite().unwrap_err().0, "a/0");
    }

    #[test]
    fn csv_has_header_and_empty_cells() {
        let t = Table::new(vec![
            Column::numbers("a", "m", vec![1.0, 2.5]),
            Column::gaps("b", "", vec![None, Some(-3.0)]),
            Column::indices("dof", [0, 7]),
        ]);
        assert_eq!(t.rows(), 2);
        assert_eq!(t.to_csv(), "a,b,dof\r\n1.0,,0\r\n2.5,-3.0,7\r\n");
    }

    #[test]
    fn csv_numbers_are_shortest_round_trip_with_exponents() {
        for v in [1e-20, 1.0 / 3.0, -2.5e300, 123456789.0, 5e-324] {
            let text = csv_number(v);
            assert_eq!(text.parse::<f64>().unwrap(), v, "{text}");
            assert!(text.len() <= 24, "{text}");
        }
        assert_eq!(csv_number(1e-20), "1e-20");
    }
}
