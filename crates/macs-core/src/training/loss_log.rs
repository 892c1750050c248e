//! [`LossLog`]: the per-step losses of a run, kept in memory and written as CSV.

use std::fmt::Write as _;
use std::path::Path;

use super::TrainError;
use super::error::io_error;

/// One row per step: the step, its learning rate, the seconds spent so far, and the losses.
#[derive(Debug, Clone, PartialEq)]
pub struct LossLog {
    names: Vec<String>,
    rows: Vec<LossRow>,
}

/// One step of a [`LossLog`].
#[derive(Debug, Clone, PartialEq)]
pub struct LossRow {
    /// The 0-based step.
    pub step: usize,
    /// The learning rate used.
    pub learning_rate: f64,
    /// Training seconds spent up to the end of this step, over all resumed calls.
    pub seconds: f64,
    /// The losses, labelled by the log's names.
    pub losses: Vec<f64>,
}

impl LossLog {
    /// An empty log with one column per loss name.
    pub fn new(names: &[&str]) -> Self {
        Self {
            names: names.iter().map(|&n| n.to_owned()).collect(),
            rows: Vec::new(),
        }
    }

    /// The loss names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The rows in step order.
    pub fn rows(&self) -> &[LossRow] {
        &self.rows
    }

    /// Appends a row.
    pub fn push(&mut self, row: LossRow) {
        self.rows.push(row);
    }

    /// Drops the rows of steps ≥ `steps` (work done after the last checkpoint).
    pub fn truncate(&mut self, steps: usize) {
        self.rows.retain(|row| row.step < steps);
    }

    /// The log as CSV text: a header `step,learning_rate,seconds,<names…>`, then one line per
    /// step. Floats are written in Rust's shortest round-tripping form, so reading gives back
    /// the same numbers.
    pub fn to_csv(&self) -> String {
        let mut text = format!("step,learning_rate,seconds,{}\n", self.names.join(","));
        for row in &self.rows {
            let _ = write!(
                text,
                "{},{},{:.3}",
                row.step, row.learning_rate, row.seconds
            );
            for loss in &row.losses {
                let _ = write!(text, ",{loss}");
            }
            text.push('\n');
        }
        text
    }

    /// Reads a log written by [`LossLog::to_csv`] to `path`.
    ///
    /// # Errors
    ///
    /// [`TrainError::Io`] when the file cannot be read, [`TrainError::Corrupt`] when it is not
    /// such a log.
    pub fn read(path: &Path) -> Result<Self, TrainError> {
        let text = std::fs::read_to_string(path).map_err(io_error(path))?;
        let corrupt = |reason: String| TrainError::Corrupt {
            path: path.to_owned(),
            reason,
        };
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
        if header.len() < 4 || header[..3] != ["step", "learning_rate", "seconds"] {
            return Err(corrupt(
                "the header is not step,learning_rate,seconds,…".into(),
            ));
        }
        let mut log = LossLog::new(&header[3..]);
        for (number, line) in lines.enumerate() {
            let fields: Vec<&str> = line.split(',').collect();
            let bad = || corrupt(format!("line {} is malformed", number + 2));
            if fields.len() != header.len() {
                return Err(bad());
            }
            let float = |s: &str| s.parse::<f64>().map_err(|_| bad());
            log.push(LossRow {
                step: fields[0].parse().map_err(|_| bad())?,
                learning_rate: float(fields[1])?,
                seconds: float(fields[2])?,
                losses: fields[3..]
                    .iter()
                    .map(|s| float(s))
                    .collect::<Result<_, _>>()?,
            });
        }
        Ok(log)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trips_every_loss_bit_for_bit() {
        let mut log = LossLog::new(&["total", "simple"]);
        for step in 0..3 {
            log.push(LossRow {
                step,
                learning_rate: 1e-4 * (step + 1) as f64,
                seconds: 0.5 * step as f64,
                losses: vec![1.0 / 3.0 + step as f64, 0.1f32 as f64],
            });
        }
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("losses.csv");
        std::fs::write(&path, log.to_csv()).unwrap();
        assert_eq!(LossLog::read(&path).unwrap(), log);

        std::fs::write(&path, "step,seconds\n").unwrap();
        assert!(matches!(
            LossLog::read(&path),
            Err(TrainError::Corrupt { .. })
        ));
        std::fs::write(&path, "step,learning_rate,seconds,total\n0,1e-4,0.1\n").unwrap();
        let error = LossLog::read(&path).unwrap_err().to_string();
        assert!(error.contains("line 2"), "{error}");
    }
}
