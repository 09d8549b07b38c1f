//! The paper's "data file": one path point a line, `x y z [roll pitch yaw] dt`.
//!
//! Positions in metres in the planning frame, angles in radians (fixed-axis roll-pitch-yaw),
//! `dt` in seconds: the time of the move from this point to the next (the first line is the
//! start, its `dt` the time of the first move; the last line's `dt` is the planner's last step).
//! `#` starts a comment; blank lines are allowed. Every line has the same number of fields.
//! Angles are bounded: |roll|, |pitch|, |yaw| <= [`MAX_ANGLE_RAD`] (2π); a value beyond is
//! refused by line and column (a unit or typing error: wrapped, it would turn the tool anywhere).
//! A UTF-8 byte order mark at the start of the file (some Windows editors write one) is
//! skipped: it is not part of the first field.

use std::fmt::Write as _;
use std::path::Path;

use nalgebra::Vector3;
use thiserror::Error;

/// One point of a planned path.
#[derive(Clone, Debug, PartialEq)]
pub struct PathPoint {
    /// End-effector position p_e (m).
    pub position_m: Vector3<f64>,
    /// Optional orientation as fixed-axis roll, pitch, yaw (rad).
    pub rpy_rad: Option<Vector3<f64>>,
    /// Δt: time of the move from this point to the next (s), > 0.
    pub dt_s: f64,
}

/// A data-file error: which file, which line (1-based), which field, what is wrong.
#[derive(Debug, Error)]
pub enum DataFileError {
    #[error("{file}: cannot read: {source}")]
    Io { file: String, source: std::io::Error },
    /// A line with `found` fields, neither 4 nor 7.
    #[error("{file}:{line}: expected 4 fields (x y z dt) or 7 (x y z roll pitch yaw dt), found {found}")]
    FieldCount { file: String, line: usize, found: usize },
    /// A line with `fields` fields after line `first_line` with `first_fields`.
    #[error("{file}:{line}: {fields} fields, but line {first_line} has {first_fields}: every line must have the same fields (roll, pitch, yaw on every line or on none)")]
    MixedFields { file: String, line: usize, fields: usize, first_line: usize, first_fields: usize },
    /// Field `field`'s text `token` is not a number.
    #[error("{file}:{line}: field `{field}`: `{token}` is not a number")]
    NotANumber { file: String, line: usize, field: &'static str, token: String },
    /// Field `field`'s text `token` is NaN or infinite.
    #[error("{file}:{line}: field `{field}`: `{token}` is not a finite number")]
    NotFinite { file: String, line: usize, field: &'static str, token: String },
    /// Roll, pitch or yaw (`token`, rad) beyond ±[`MAX_ANGLE_RAD`]; `column` is the 1-based
    /// column of its first character.
    #[error("{file}:{line}:{column}: field `{field}`: `{token}` rad is beyond ±2π (±{:.4} rad): roll, pitch and yaw are radians in [-2π, 2π]", MAX_ANGLE_RAD)]
    AngleRange { file: String, line: usize, column: usize, field: &'static str, token: String },
    /// A move time `dt_s` (s) that is not > 0.
    #[error("{file}:{line}: field `dt`: {dt_s} s: the time of a move must be > 0")]
    Dt { file: String, line: usize, dt_s: f64 },
    #[error("{file}: no path points (only comments or blank lines)")]
    Empty { file: String },
}

impl DataFileError {
    /// The file named (as given to [`parse`] or [`read`]).
    pub fn file(&self) -> &str {
        match self {
            DataFileError::Io { file, .. }
            | DataFileError::FieldCount { file, .. }
            | DataFileError::MixedFields { file, .. }
            | DataFileError::NotANumber { file, .. }
            | DataFileError::NotFinite { file, .. }
            | DataFileError::AngleRange { file, .. }
            | DataFileError::Dt { file, .. }
            | DataFileError::Empty { file } => file,
        }
    }

    /// The 1-based line refused, if the error is on one line.
    pub fn line(&self) -> Option<usize> {
        match self {
            DataFileError::FieldCount { line, .. }
            | DataFileError::MixedFields { line, .. }
            | DataFileError::NotANumber { line, .. }
            | DataFileError::NotFinite { line, .. }
            | DataFileError::AngleRange { line, .. }
            | DataFileError::Dt { line, .. } => Some(*line),
            DataFileError::Io { .. } | DataFileError::Empty { .. } => None,
        }
    }

    /// The field refused (`x`, `y`, `z`, `roll`, `pitch`, `yaw`, `dt`), if one is.
    pub fn field(&self) -> Option<&'static str> {
        match self {
            DataFileError::NotANumber { field, .. }
            | DataFileError::NotFinite { field, .. }
            | DataFileError::AngleRange { field, .. } => Some(field),
            DataFileError::Dt { .. } => Some("dt"),
            _ => None,
        }
    }
}

/// Largest |roll|, |pitch|, |yaw| a data file may give (rad): one full turn.
pub const MAX_ANGLE_RAD: f64 = std::f64::consts::TAU;

const FIELDS_4: [&str; 4] = ["x", "y", "z", "dt"];
const FIELDS_7: [&str; 7] = ["x", "y", "z", "roll", "pitch", "yaw", "dt"];

/// A parsed data file that remembers where each point came from.
#[derive(Clone, Debug, PartialEq)]
pub struct NumberedPath {
    pub points: Vec<PathPoint>,
    /// 1-based line of the file each point was read from (same length as `points`).
    pub lines: Vec<usize>,
}

/// Parses data-file text; `file` names the source in errors.
pub fn parse(text: &str, file: &str) -> Result<Vec<PathPoint>, DataFileError> {
    parse_numbered(text, file).map(|n| n.points)
}

/// Like [`parse`], keeping each point's line number (for errors found later, e.g. by the
/// feasibility pass, that must name the line).
pub fn parse_numbered(text: &str, file: &str) -> Result<NumberedPath, DataFileError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut points = Vec::new();
    let mut lines = Vec::new();
    let mut width: Option<(usize, usize)> = None; // (field count, line it was set on)
    for (index, raw) in text.lines().enumerate() {
        let line = index + 1;
        let content = raw.split('#').next().unwrap_or("").trim();
        if content.is_empty() {
            continue;
        }
        let tokens: Vec<&str> = content.split_whitespace().collect();
        let names: &[&str] = match tokens.len() {
            4 => &FIELDS_4,
            7 => &FIELDS_7,
            found => return Err(DataFileError::FieldCount { file: file.to_string(), line, found }),
        };
        match width {
            Some((first_fields, first_line)) if first_fields != tokens.len() => {
                return Err(DataFileError::MixedFields {
                    file: file.to_string(),
                    line,
                    fields: tokens.len(),
                    first_line,
                    first_fields,
                })
            }
            None => width = Some((tokens.len(), line)),
            _ => {}
        }
        let mut values = [0.0f64; 7];
        for (k, (token, name)) in tokens.iter().zip(names.iter()).enumerate() {
            let (field, at) = (*name, || (file.to_string(), token.to_string()));
            let value: f64 = match token.parse::<f64>() {
                Ok(v) if v.is_finite() => v,
                Ok(_) => {
                    let (file, token) = at();
                    return Err(DataFileError::NotFinite { file, line, field, token });
                }
                Err(_) => {
                    let (file, token) = at();
                    return Err(DataFileError::NotANumber { file, line, field, token });
                }
            };
            if (3..6).contains(&k) && tokens.len() == 7 && value.abs() > MAX_ANGLE_RAD {
                let offset = token.as_ptr() as usize - raw.as_ptr() as usize;
                let (file, token) = at();
                return Err(DataFileError::AngleRange {
                    file,
                    line,
                    column: raw[..offset].chars().count() + 1,
                    field,
                    token,
                });
            }
            values[k] = value;
        }
        let dt_s = values[tokens.len() - 1];
        if dt_s <= 0.0 {
            return Err(DataFileError::Dt { file: file.to_string(), line, dt_s });
        }
        points.push(PathPoint {
            position_m: Vector3::new(values[0], values[1], values[2]),
            rpy_rad: (tokens.len() == 7).then(|| Vector3::new(values[3], values[4], values[5])),
            dt_s,
        });
        lines.push(line);
    }
    if points.is_empty() {
        return Err(DataFileError::Empty { file: file.to_string() });
    }
    Ok(NumberedPath { points, lines })
}

/// Reads and parses a data file.
pub fn read(path: impl AsRef<Path>) -> Result<Vec<PathPoint>, DataFileError> {
    read_numbered(path).map(|n| n.points)
}

/// Reads and parses a data file, keeping each point's line number.
pub fn read_numbered(path: impl AsRef<Path>) -> Result<NumberedPath, DataFileError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| DataFileError::Io { file: file.clone(), source })?;
    parse_numbered(&text, &file)
}

/// Formats points as data-file text, with `header` lines written as `#` comments.
pub fn format(points: &[PathPoint], header: &[String]) -> String {
    let mut out = String::new();
    for line in header {
        let _ = writeln!(out, "# {line}");
    }
    for p in points {
        let v = &p.position_m;
        match &p.rpy_rad {
            Some(r) => {
                let _ =
                    writeln!(out, "{:.9} {:.9} {:.9} {:.9} {:.9} {:.9} {:.9}", v.x, v.y, v.z, r.x, r.y, r.z, p.dt_s);
            }
            None => {
                let _ = writeln!(out, "{:.9} {:.9} {:.9} {:.9}", v.x, v.y, v.z, p.dt_s);
            }
        }
    }
    out
}

/// Writes a data file atomically (temporary file, then rename): a reader never sees half a file.
pub fn write(path: impl AsRef<Path>, points: &[PathPoint], header: &[String]) -> std::io::Result<()> {
    let path = path.as_ref();
    let file_name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "path".into());
    let tmp = path.with_file_name(format!(".{file_name}.tmp{}", std::process::id()));
    std::fs::write(&tmp, format(points, header))?;
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_points_comments_and_blank_lines() {
        let text = "# planned\n0.1 0.2 0.3 0.05\n\n0.2 0.2 0.3 0.1 # end\n";
        let points = parse(text, "p.txt").unwrap();
        assert_eq!(points.len(), 2);
        assert_eq!(points[1].position_m, Vector3::new(0.2, 0.2, 0.3));
        assert_eq!(points[1].dt_s, 0.1);
        assert!(points[0].rpy_rad.is_none());
    }

    #[test]
    fn numbered_parse_keeps_each_points_line() {
        let n = parse_numbered("# planned\n0.1 0.2 0.3 0.05\n\n0.2 0.2 0.3 0.1 # end\n", "p.txt").unwrap();
        assert_eq!(n.lines, vec![2, 4]);
        assert_eq!(n.points.len(), 2);
    }

    #[test]
    fn a_leading_byte_order_mark_is_skipped_and_only_there() {
        let text = "0.207 0.1 0.015 0.1\n0.3 0.1 0.015 0.1\n";
        let with_bom = format!("\u{feff}{text}");
        assert_eq!(parse(&with_bom, "bom.txt").unwrap(), parse(text, "plain.txt").unwrap());
        // Anywhere else it is a character of a field, refused as such.
        let inside = "0.207 0.1 0.015 0.1\n\u{feff}0.3 0.1 0.015 0.1\n";
        assert!(parse(inside, "inside.txt").unwrap_err().to_string().contains("is not a number"));
    }

    #[test]
    fn parses_optional_orientation() {
        let points = parse("0 0 0 3.125 0 0 0.5\n", "p.txt").unwrap();
        assert_eq!(points[0].rpy_rad, Some(Vector3::new(3.125, 0.0, 0.0)));
        assert_eq!(points[0].dt_s, 0.5);
    }

    fn error_of(text: &str) -> String {
        parse(text, "path.txt").unwrap_err().to_string()
    }

    #[test]
    fn each_refusal_is_its_variant_with_the_file_line_and_field() {
        let e = parse("0 0 0 1\n0 zero 0 1\n", "path.txt").unwrap_err();
        assert!(matches!(&e, DataFileError::NotANumber { line: 2, field: "y", token, .. } if token == "zero"), "{e:?}");
        assert_eq!((e.file(), e.line(), e.field()), ("path.txt", Some(2), Some("y")));
        let e = parse("0 0 0 inf\n", "path.txt").unwrap_err();
        assert!(matches!(&e, DataFileError::NotFinite { line: 1, field: "dt", token, .. } if token == "inf"), "{e:?}");
        let e = parse("0 0 0 1\n\n0 0 0 -0.5\n", "path.txt").unwrap_err();
        assert!(matches!(e, DataFileError::Dt { line: 3, dt_s: -0.5, .. }), "{e:?}");
        assert_eq!(e.field(), Some("dt"));
        let e = parse("0 0 0 0 0 7 1\n", "path.txt").unwrap_err();
        assert!(
            matches!(&e, DataFileError::AngleRange { line: 1, column: 11, field: "yaw", token, .. } if token == "7")
        );
        let e = parse("0 0 0 1\n0 0 0 0 0 0 1\n", "path.txt").unwrap_err();
        assert!(matches!(e, DataFileError::MixedFields { line: 2, fields: 7, first_line: 1, first_fields: 4, .. }));
        assert_eq!(e.field(), None);
        let e = parse("0 0\n", "path.txt").unwrap_err();
        assert!(matches!(e, DataFileError::FieldCount { line: 1, found: 2, .. }));
        let e = parse("# only a comment\n", "path.txt").unwrap_err();
        assert!(matches!(e, DataFileError::Empty { .. }) && e.line().is_none());
        let e = read("/nonexistent/p.txt").unwrap_err();
        let DataFileError::Io { source, .. } = &e else { panic!("{e:?}") };
        assert_eq!(source.kind(), std::io::ErrorKind::NotFound);
        assert_eq!(e.file(), "/nonexistent/p.txt");
    }

    #[test]
    fn short_line_names_line() {
        assert_eq!(
            error_of("0 0 0 1\n0 0 1\n"),
            "path.txt:2: expected 4 fields (x y z dt) or 7 (x y z roll pitch yaw dt), found 3"
        );
    }

    #[test]
    fn bad_number_names_line_and_field() {
        assert_eq!(error_of("0 0 0 1\n0 zero 0 1\n"), "path.txt:2: field `y`: `zero` is not a number");
    }

    #[test]
    fn nan_and_infinity_are_rejected() {
        assert_eq!(error_of("0 0 NaN 1\n"), "path.txt:1: field `z`: `NaN` is not a finite number");
        assert!(error_of("0 0 0 inf\n").contains("field `dt`"));
    }

    #[test]
    fn zero_and_negative_dt_are_rejected() {
        assert_eq!(error_of("# c\n0 0 0 0\n"), "path.txt:2: field `dt`: 0 s: the time of a move must be > 0");
        assert!(error_of("0 0 0 -0.1\n").starts_with("path.txt:1: field `dt`"));
    }

    #[test]
    fn mixed_widths_are_rejected() {
        assert!(error_of("0 0 0 1\n0 0 0 0 0 0 1\n").starts_with("path.txt:2: 7 fields, but line 1 has 4"));
        // The first line that differs is named, whichever width comes first.
        assert_eq!(
            error_of("# rpy\n0 0 0 3.14159 0 0 1\n0.1 0 0 3.14159 0 0 1\n\n0.2 0 0 1\n"),
            "path.txt:5: 4 fields, but line 2 has 7: every line must have the same fields (roll, pitch, yaw on every line or on none)"
        );
    }

    #[test]
    fn angles_beyond_two_pi_are_refused_by_line_and_column() {
        assert_eq!(
            error_of("0 0 0 0 0 0 1\n0.1 0.2 0.3  0.5 1e9 0 0.05\n"),
            "path.txt:2:18: field `pitch`: `1e9` rad is beyond ±2π (±6.2832 rad): roll, pitch and yaw are radians in [-2π, 2π]"
        );
        assert!(error_of("  0 0 0 -6.3 0 0 1\n").starts_with("path.txt:1:9: field `roll`: `-6.3` rad"));
        assert!(error_of("0 0 0 0 0 7 1 # yaw\n").starts_with("path.txt:1:11: field `yaw`"));
        // Up to one turn either way is accepted; positions are not angles.
        let p = parse("0 0 0 6.2 -6.2 3.2 1\n", "p.txt").unwrap();
        assert_eq!(p[0].rpy_rad, Some(Vector3::new(6.2, -6.2, 3.2)));
        assert!(parse("0 0 100 1\n", "p.txt").is_ok());
    }

    #[test]
    fn empty_file_is_an_error() {
        assert_eq!(error_of("# nothing\n\n"), "path.txt: no path points (only comments or blank lines)");
    }

    #[test]
    fn format_round_trips() {
        let points = vec![
            PathPoint { position_m: Vector3::new(0.207, 0.1, 0.015), rpy_rad: None, dt_s: 0.11 },
            PathPoint { position_m: Vector3::new(0.2, 0.09, 0.01), rpy_rad: None, dt_s: 0.12 },
        ];
        let text = format(&points, &["modified APF".to_string()]);
        assert!(text.starts_with("# modified APF\n"));
        assert_eq!(parse(&text, "t").unwrap(), points);
    }

    #[test]
    fn write_is_atomic_and_readable() {
        let dir = std::env::temp_dir().join(format!("motomini_dik_df_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("p.txt");
        let points = vec![PathPoint { position_m: Vector3::new(1.0, 2.0, 3.0), rpy_rad: None, dt_s: 0.5 }];
        write(&path, &points, &[]).unwrap();
        assert_eq!(read(&path).unwrap(), points);
        let leftovers: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
            .collect();
        assert!(leftovers.is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn missing_file_names_it() {
        let e = read("/nonexistent/p.txt").unwrap_err().to_string();
        assert!(e.starts_with("/nonexistent/p.txt: cannot read"), "{e}");
    }
}
