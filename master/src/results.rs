//! Result files, written incrementally while the run goes:
//!
//! * `results.csv` — time and every scalar signal; header `name [unit]`.
//! * `fields.bin` — every array signal (fields). Little-endian; header
//!   `b"TPFIELD1"`, `u32` field count, then per field `u32` name length, name (UTF-8),
//!   `u32` unit length, unit, `u64` element count; then fixed-size records
//!   `f64 time, f64 values of field 0, field 1, …`. `fields.json` gives the header
//!   length, record length and layout so `numpy.fromfile(..., offset=header_bytes)`
//!   reads it (see validation/master/read_fields.py).
//! * `summary.json` — settings, statistics, wall times, warnings (at the end, also
//!   when the run fails).
//!
//! Files are flushed at most 0.1 s of wall time after a record, and at the end.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::coupling::{Observer, Signal};
use crate::error::{Error, Result};

/// Writes the CSV and field files.
#[derive(Debug)]
pub struct ResultWriter {
    dir: PathBuf,
    csv: BufWriter<File>,
    fields: Option<BufWriter<File>>,
    scalar: Vec<usize>,
    array: Vec<usize>,
    last_flush: Instant,
    /// Number of records written.
    pub records: u64,
    /// Optional progress callback.
    pub on_progress: Option<fn(f64)>,
    line: String,
}

fn csv_escape(s: &str) -> String {
    if s.contains(',') || s.contains('"') {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

impl ResultWriter {
    /// Creates `dir` and the result files for these signals.
    pub fn create(dir: &Path, signals: &[Signal]) -> Result<Self> {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let csv_path = dir.join("results.csv");
        let mut csv = BufWriter::new(File::create(&csv_path).map_err(|e| Error::io(&csv_path, e))?);
        let scalar: Vec<usize> = (0..signals.len())
            .filter(|&i| signals[i].len == 1)
            .collect();
        let array: Vec<usize> = (0..signals.len())
            .filter(|&i| signals[i].len != 1)
            .collect();
        let mut header = String::from("time [s]");
        for &i in &scalar {
            let s = &signals[i];
            header.push(',');
            let u = if s.unit_name.is_empty() {
                "1"
            } else {
                &s.unit_name
            };
            header.push_str(&csv_escape(&format!("{} [{u}]", s.name)));
        }
        header.push('\n');
        csv.write_all(header.as_bytes())
            .map_err(|e| Error::io(&csv_path, e))?;
        let fields = if array.is_empty() {
            None
        } else {
            let p = dir.join("fields.bin");
            let mut w = BufWriter::new(File::create(&p).map_err(|e| Error::io(&p, e))?);
            let mut head: Vec<u8> = Vec::new();
            head.extend_from_slice(b"TPFIELD1");
            head.extend_from_slice(&(array.len() as u32).to_le_bytes());
            let mut layout = Vec::new();
            let mut off = 1usize;
            for &i in &array {
                let s = &signals[i];
                head.extend_from_slice(&(s.name.len() as u32).to_le_bytes());
                head.extend_from_slice(s.name.as_bytes());
                head.extend_from_slice(&(s.unit_name.len() as u32).to_le_bytes());
                head.extend_from_slice(s.unit_name.as_bytes());
                head.extend_from_slice(&(s.len as u64).to_le_bytes());
                layout.push(serde_json::json!({"name": s.name, "unit": s.unit_name, "len": s.len, "offset_values": off}));
                off += s.len;
            }
            w.write_all(&head).map_err(|e| Error::io(&p, e))?;
            w.flush().map_err(|e| Error::io(&p, e))?;
            let meta = serde_json::json!({
                "format": "TPFIELD1",
                "header_bytes": head.len(),
                "record_values": off,
                "record_bytes": off * 8,
                "dtype": "<f8",
                "fields": layout,
            });
            let mp = dir.join("fields.json");
            std::fs::write(&mp, serde_json::to_string_pretty(&meta).unwrap_or_default())
                .map_err(|e| Error::io(&mp, e))?;
            Some(w)
        };
        csv.flush().map_err(|e| Error::io(&csv_path, e))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            csv,
            fields,
            scalar,
            array,
            last_flush: Instant::now(),
            records: 0,
            on_progress: None,
            line: String::new(),
        })
    }

    /// Flushes both files.
    pub fn flush(&mut self) -> Result<()> {
        self.csv
            .flush()
            .map_err(|e| Error::io(self.dir.join("results.csv"), e))?;
        if let Some(f) = &mut self.fields {
            f.flush()
                .map_err(|e| Error::io(self.dir.join("fields.bin"), e))?;
        }
        self.last_flush = Instant::now();
        Ok(())
    }
}

impl Observer for ResultWriter {
    fn record(&mut self, t: f64, values: &[Vec<f64>]) -> Result<()> {
        use std::fmt::Write as _;
        self.line.clear();
        let _ = write!(self.line, "{t:e}");
        for &i in &self.scalar {
            let _ = write!(self.line, ",{:e}", values[i][0]);
        }
        self.line.push('\n');
        self.csv
            .write_all(self.line.as_bytes())
            .map_err(|e| Error::io(self.dir.join("results.csv"), e))?;
        if let Some(f) = &mut self.fields {
            let io = |e| Error::io(self.dir.join("fields.bin"), e);
            f.write_all(&t.to_le_bytes()).map_err(io)?;
            for &i in &self.array {
                for v in &values[i] {
                    f.write_all(&v.to_le_bytes())
                        .map_err(|e| Error::io(self.dir.join("fields.bin"), e))?;
                }
            }
        }
        self.records += 1;
        if self.last_flush.elapsed().as_secs_f64() > 0.1 {
            self.flush()?;
        }
        Ok(())
    }

    fn progress(&mut self, t: f64) {
        if let Some(f) = self.on_progress {
            f(t);
        }
    }
}

impl Drop for ResultWriter {
    fn drop(&mut self) {
        let _ = self.flush();
    }
}

/// Contents of a `fields.bin` file.
#[derive(Debug, Clone, Default)]
pub struct FieldFile {
    /// Field names.
    pub names: Vec<String>,
    /// Element counts.
    pub lens: Vec<usize>,
    /// Record times.
    pub times: Vec<f64>,
    /// Per record, all field values concatenated.
    pub records: Vec<Vec<f64>>,
}

/// Reads a `fields.bin` file back (complete records only).
pub fn read_fields(path: &Path) -> Result<FieldFile> {
    let b = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let bad = || Error::Usage(format!("{}: not a TPFIELD1 file", path.display()));
    if b.len() < 12 || &b[..8] != b"TPFIELD1" {
        return Err(bad());
    }
    let mut p = 8;
    let u32_at = |p: &mut usize| -> Result<u32> {
        let v = b.get(*p..*p + 4).ok_or_else(bad)?;
        *p += 4;
        Ok(u32::from_le_bytes([v[0], v[1], v[2], v[3]]))
    };
    let n = u32_at(&mut p)? as usize;
    let mut names = Vec::new();
    let mut lens = Vec::new();
    for _ in 0..n {
        let l = u32_at(&mut p)? as usize;
        names.push(String::from_utf8_lossy(b.get(p..p + l).ok_or_else(bad)?).into_owned());
        p += l;
        let l = u32_at(&mut p)? as usize;
        p += l;
        let v = b.get(p..p + 8).ok_or_else(bad)?;
        lens.push(u64::from_le_bytes(v.try_into().map_err(|_| bad())?) as usize);
        p += 8;
    }
    let rec = 1 + lens.iter().sum::<usize>();
    let mut times = Vec::new();
    let mut recs = Vec::new();
    while p + rec * 8 <= b.len() {
        let vals: Vec<f64> = (0..rec)
            .map(|k| f64::from_le_bytes(b[p + 8 * k..p + 8 * k + 8].try_into().unwrap_or([0; 8])))
            .collect();
        times.push(vals[0]);
        recs.push(vals[1..].to_vec());
        p += rec * 8;
    }
    Ok(FieldFile {
        names,
        lens,
        times,
        records: recs,
    })
}

/// Writes `summary.json`.
pub fn write_summary(
    dir: &Path,
    scene: &Path,
    settings: &crate::coupling::Settings,
    stats: &crate::coupling::Stats,
    warnings: &[String],
    error: Option<&str>,
) -> Result<()> {
    let mut w: Vec<String> = warnings.to_vec();
    w.extend(stats.warnings.iter().cloned());
    let v = serde_json::json!({
        "scene": scene.display().to_string(),
        "status": if error.is_some() { "failed" } else if stats.interrupted { "interrupted" } else { "completed" },
        "error": error,
        "settings": settings,
        "steps": stats.steps,
        "rejected_steps": stats.rejected,
        "discarded_steps": stats.discarded,
        "iterations": stats.iterations,
        "unconverged_steps": stats.unconverged_steps,
        "diverged_iterations": stats.diverged_iterations,
        "t_end": stats.t_end,
        "h_min_used": stats.h_min_used,
        "h_max_used": stats.h_max_used,
        "wall_time_s": {
            "total": stats.total_wall,
            "master": stats.master_wall,
            "units": stats.unit_wall.iter().map(|(n, t)| (n.clone(), serde_json::json!(t))).collect::<serde_json::Map<_, _>>(),
        },
        "warnings": w,
    });
    let p = dir.join("summary.json");
    std::fs::write(&p, serde_json::to_string_pretty(&v).unwrap_or_default())
        .map_err(|e| Error::io(&p, e))
}
