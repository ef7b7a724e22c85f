//! The Modelica Association's reference results in `tests/data/*.csv`: a header of quoted
//! signal names, then rows of numbers; the rows repeat at events (the left and the right limit).

/// A reference result, by column.
pub struct ReferenceCsv {
    names: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl ReferenceCsv {
    /// Reads the text of a reference CSV.
    pub fn parse(text: &str) -> Self {
        let mut lines = text.lines();
        let names = lines
            .next()
            .expect("a header")
            .split(',')
            .map(|h| h.trim_matches('"').to_string())
            .collect();
        let rows = lines
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect();
        ReferenceCsv { names, rows }
    }

    /// The column of signal `name` (`time`, `J1.w`, `clutch1.w_rel`, ...).
    pub fn column(&self, name: &str) -> Vec<f64> {
        let k = self
            .names
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.names));
        self.rows.iter().map(|r| r[k]).collect()
    }
}

/// True when row `k` shares its time with a neighbour: one limit of an event, not a point of
/// the output grid.
pub fn at_event(time: &[f64], k: usize) -> bool {
    (k > 0 && time[k - 1] == time[k]) || (k + 1 < time.len() && time[k + 1] == time[k])
}
