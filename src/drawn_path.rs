//! Reading a drawn path from a file: the CLI's `--trajectory` and the viewer's.

use std::path::Path;

use crate::PipelineError;

/// How a drawn path is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathFormat {
    /// One `x,y,z` per line; blank lines and `#` comments skipped.
    Csv,
    /// A JSON array of `[x, y, z]`.
    Json,
}

impl PathFormat {
    /// JSON for a `.json` file (any case), CSV otherwise.
    pub fn of(path: &Path) -> PathFormat {
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("json"))
        {
            PathFormat::Json
        } else {
            PathFormat::Csv
        }
    }
}

/// The points of a drawn path in the file `path`, in the format its extension names
/// ([`PathFormat::of`]). Metres, world frame. Whether the points make a followable path is
/// [`crate::Pipeline::synthesize`]'s check, not this one's.
///
/// # Errors
///
/// [`PipelineError::Read`] when the file cannot be read, [`PipelineError::InvalidTrajectory`]
/// naming the file and the line that is not three numbers (or why the JSON does not parse).
pub fn read_drawn_path(path: &Path) -> Result<Vec<[f64; 3]>, PipelineError> {
    let text = std::fs::read_to_string(path).map_err(|source| PipelineError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse(&text, PathFormat::of(path)).map_err(|reason| PipelineError::InvalidTrajectory {
        reason: format!("{}: {reason}", path.display()),
    })
}

/// The points of a drawn path written as `text` in `format`.
///
/// # Errors
///
/// [`PipelineError::InvalidTrajectory`] naming the line that is not three numbers (or why the
/// JSON does not parse).
pub fn parse_drawn_path(text: &str, format: PathFormat) -> Result<Vec<[f64; 3]>, PipelineError> {
    parse(text, format).map_err(|reason| PipelineError::InvalidTrajectory { reason })
}

fn parse(text: &str, format: PathFormat) -> Result<Vec<[f64; 3]>, String> {
    match format {
        PathFormat::Json => serde_json::from_str(text)
            .map_err(|e| format!("expected a JSON array of [x, y, z]: {e}")),
        PathFormat::Csv => parse_csv(text),
    }
}

fn parse_csv(text: &str) -> Result<Vec<[f64; 3]>, String> {
    text.lines()
        .enumerate()
        .filter(|(_, line)| !line.trim().is_empty() && !line.trim_start().starts_with('#'))
        .map(|(number, line)| {
            let line_number = number + 1;
            let values: Vec<f64> = line
                .split(',')
                .map(|v| v.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|_| format!("line {line_number}: not numbers: {line}"))?;
            match values.as_slice() {
                &[x, y, z] => Ok([x, y, z]),
                _ => Err(format!(
                    "line {line_number}: expected x,y,z, got {} values",
                    values.len()
                )),
            }
        })
        .collect()
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn csv_and_json_read_with_line_numbers_in_errors() {
        let dir = tempfile::tempdir().unwrap();
        let csv = dir.path().join("path.csv");
        std::fs::write(&csv, "# a drawn line\n0, 1, -0.3\n\n0.2,1.1,-0.3\n").unwrap();
        assert_eq!(
            read_drawn_path(&csv).unwrap(),
            vec![[0.0, 1.0, -0.3], [0.2, 1.1, -0.3]]
        );
        std::fs::write(&csv, "0,1,2\n0,1\n").unwrap();
        let error = read_drawn_path(&csv).unwrap_err().to_string();
        assert!(
            error.contains("line 2: expected x,y,z, got 2 values"),
            "{error}"
        );
        std::fs::write(&csv, "0,1,2\n0,one,2\n").unwrap();
        let error = read_drawn_path(&csv).unwrap_err().to_string();
        assert!(error.contains("line 2: not numbers"), "{error}");

        let json = dir.path().join("path.JSON");
        std::fs::write(&json, "[[0,1,2],[3,4,5]]").unwrap();
        assert_eq!(read_drawn_path(&json).unwrap().len(), 2);
        std::fs::write(&json, "[[0,1],[3,4,5]]").unwrap();
        assert!(matches!(
            read_drawn_path(&json),
            Err(PipelineError::InvalidTrajectory { .. })
        ));
        assert!(matches!(
            read_drawn_path(&dir.path().join("missing.csv")),
            Err(PipelineError::Read { .. })
        ));
    }
}
