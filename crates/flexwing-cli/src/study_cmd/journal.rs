//! The journal of a study run: `journal.csv`, one line per finished point in the order they
//! finished, each appended and synced to disk at once, so that a killed run loses nothing
//! finished; and the line codec shared with `results.csv`.
//!
//! A kill can leave only a partial last line (no newline): [`Journal::open`] drops it. Every
//! complete line is checked (field count, index, status), so a journal that is not this
//! study's is refused rather than mixed in.

use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use flexwing::param_study::{PointStatus, StudyRow};

use crate::table::{csv_field, format_f64};

/// The file name of the journal in a run's folder.
pub const JOURNAL: &str = "journal.csv";

/// The header of a study's CSV files: `index`, the varied paths, `status`, the outputs,
/// `message`.
pub fn header(paths: &[String], outputs: &[String]) -> Vec<String> {
    let mut h = vec!["index".to_owned()];
    h.extend(paths.iter().cloned());
    h.push("status".into());
    h.extend(outputs.iter().cloned());
    h.push("message".into());
    h
}

/// One CSV record, `\n`-terminated.
pub fn record<S: AsRef<str>>(fields: &[S]) -> String {
    let mut line = fields
        .iter()
        .map(|f| csv_field(f.as_ref()).into_owned())
        .collect::<Vec<_>>()
        .join(",");
    line.push('\n');
    line
}

/// A row as a CSV line: numbers in their shortest exact form, an absent output empty.
pub fn format_row(row: &StudyRow) -> String {
    let mut fields = vec![row.index.to_string()];
    fields.extend(row.params.iter().map(|&v| format_f64(v)));
    fields.push(row.status.as_str().to_owned());
    fields.extend(
        row.outputs
            .iter()
            .map(|v| v.map(format_f64).unwrap_or_default()),
    );
    fields.push(row.message.clone());
    record(&fields)
}

/// Split one CSV line (without its newline) into fields (RFC 4180 quoting).
pub fn split_record(line: &str) -> Result<Vec<String>, String> {
    let mut fields = Vec::new();
    let mut field = String::new();
    let mut chars = line.chars().peekable();
    let mut quoted = false;
    let mut at_start = true;
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (false, '"') if at_start => {
                quoted = true;
                at_start = false;
            }
            (true, '"') if chars.peek() == Some(&'"') => {
                chars.next();
                field.push('"');
            }
            (true, '"') => {
                quoted = false;
                if !matches!(chars.peek(), None | Some(',')) {
                    return Err("text after a closing quote".into());
                }
            }
            (false, ',') => {
                fields.push(std::mem::take(&mut field));
                at_start = true;
            }
            (_, c) => {
                field.push(c);
                at_start = false;
            }
        }
    }
    if quoted {
        return Err("an unterminated quote".into());
    }
    fields.push(field);
    Ok(fields)
}

/// Parse a row line of a study with `params` varied paths and `outputs` output columns.
pub fn parse_row(line: &str, params: usize, outputs: usize) -> Result<StudyRow, String> {
    let f = split_record(line)?;
    let want = params + outputs + 3;
    if f.len() != want {
        return Err(format!("{} fields, expected {want}", f.len()));
    }
    let number = |s: &str| {
        s.parse::<f64>()
            .map_err(|_| format!("`{s}` is not a number"))
    };
    let index = f[0]
        .parse::<usize>()
        .map_err(|_| format!("`{}` is not a point index", f[0]))?;
    let params_v = f[1..=params]
        .iter()
        .map(|s| number(s))
        .collect::<Result<Vec<_>, _>>()?;
    let status = PointStatus::parse(&f[params + 1])
        .ok_or_else(|| format!("`{}` is not a status", f[params + 1]))?;
    let outputs_v = f[params + 2..params + 2 + outputs]
        .iter()
        .map(|s| {
            if s.is_empty() {
                Ok(None)
            } else {
                number(s).map(Some)
            }
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(StudyRow {
        index,
        params: params_v,
        status,
        outputs: outputs_v,
        message: f[want - 1].clone(),
    })
}

/// What a journal holds: its header line and its complete row lines.
pub struct JournalContent {
    /// The first line, if complete.
    pub header: Option<String>,
    /// The complete lines after it, with their line numbers (1-based).
    pub lines: Vec<(usize, String)>,
    /// Bytes of complete lines (where a partial last line starts).
    pub complete_len: u64,
}

/// Read a journal's complete lines (a partial last line is left out).
pub fn read(path: &Path) -> Result<JournalContent> {
    let mut bytes = Vec::new();
    File::open(path)
        .and_then(|mut f| f.read_to_end(&mut bytes))
        .with_context(|| format!("cannot read {}", path.display()))?;
    let complete_len = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |p| p + 1);
    let text = std::str::from_utf8(&bytes[..complete_len])
        .with_context(|| format!("{} is not UTF-8 text", path.display()))?;
    let mut lines = text.lines().enumerate().map(|(k, l)| (k + 1, l.to_owned()));
    let header = lines.next().map(|(_, l)| l);
    Ok(JournalContent {
        header,
        lines: lines.collect(),
        complete_len: complete_len as u64,
    })
}

/// An open journal, appending.
pub struct Journal {
    path: PathBuf,
    file: File,
}

impl Journal {
    /// Open the journal of a run in `dir` with this header: create it, or check the header of
    /// the one there and drop a partial last line. Returns the journal and its complete row
    /// lines (with their line numbers).
    pub fn open(dir: &Path, header: &[String]) -> Result<(Self, Vec<(usize, String)>)> {
        let path = dir.join(JOURNAL);
        let head = record(header);
        let existing = path.exists().then(|| read(&path)).transpose()?;
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .with_context(|| format!("cannot open {}", path.display()))?;
        let lines = match existing {
            Some(JournalContent {
                header: Some(h),
                lines,
                complete_len,
            }) => {
                if h != head.trim_end_matches('\n') {
                    bail!(
                        "{}: its columns ({h}) are not this study's ({}); it belongs to another \
                         study: choose another --out folder or remove it",
                        path.display(),
                        head.trim_end()
                    );
                }
                // A line cut short by a kill is not a result.
                file.set_len(complete_len)
                    .and_then(|()| file.sync_all())
                    .with_context(|| format!("cannot truncate {}", path.display()))?;
                lines
            }
            // Empty, or killed while writing the header.
            _ => {
                file.set_len(0)
                    .and_then(|()| file.write_all(head.as_bytes()))
                    .and_then(|()| file.sync_all())
                    .with_context(|| format!("cannot write {}", path.display()))?;
                Vec::new()
            }
        };
        file.seek(SeekFrom::End(0))
            .with_context(|| format!("cannot open {}", path.display()))?;
        Ok((Self { path, file }, lines))
    }

    /// Append one line and sync it to disk before returning.
    pub fn append(&mut self, line: &str) -> Result<()> {
        self.file
            .write_all(line.as_bytes())
            .and_then(|()| self.file.sync_data())
            .with_context(|| format!("cannot append to {}", self.path.display()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_survive_the_round_trip_through_a_line() {
        let row = StudyRow {
            index: 17,
            params: vec![1.0e4, 0.1 + 0.2],
            status: PointStatus::Failed,
            outputs: vec![None, Some(-3.25e-7)],
            message: "Newton: \"no\", really".into(),
        };
        let line = format_row(&row);
        assert_eq!(
            line,
            "17,10000,0.30000000000000004,failed,,-3.25e-7,\"Newton: \"\"no\"\", really\"\n"
        );
        assert_eq!(parse_row(line.trim_end(), 2, 2).unwrap(), row);
        assert!(parse_row("17,1,ok,", 2, 2).is_err());
        assert!(parse_row("x,1,2,ok,,,", 2, 2).is_err());
        assert!(split_record("\"open").is_err());
    }

    #[test]
    fn a_partial_last_line_is_dropped_on_open() {
        let dir = crate::test_support::TempDir::new("journal");
        let header = vec![
            "index".to_owned(),
            "a".into(),
            "status".into(),
            "message".into(),
        ];
        {
            let (mut j, lines) = Journal::open(&dir.path(""), &header).unwrap();
            assert!(lines.is_empty());
            j.append("0,1,ok,\n").unwrap();
            j.append("1,2,o").unwrap(); // killed mid-line
        }
        let (mut j, lines) = Journal::open(&dir.path(""), &header).unwrap();
        assert_eq!(lines, vec![(2, "0,1,ok,".to_owned())]);
        j.append("1,2,ok,\n").unwrap();
        let text = std::fs::read_to_string(dir.path(JOURNAL)).unwrap();
        assert_eq!(text, "index,a,status,message\n0,1,ok,\n1,2,ok,\n");
        // Another study's columns are refused.
        let other = vec![
            "index".to_owned(),
            "b".into(),
            "status".into(),
            "message".into(),
        ];
        assert!(Journal::open(&dir.path(""), &other).is_err());
    }
}
