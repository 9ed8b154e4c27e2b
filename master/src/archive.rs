//! Safe extraction of `.fmu` / `.ssp` archives into a private temporary folder.
//!
//! Entries with absolute paths, `..` components or symbolic links are rejected
//! (zip-slip); nothing is written before every entry name has been checked.

use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::{Error, Result};

/// A folder removed (recursively) when dropped.
#[derive(Debug)]
pub struct TempDir {
    path: PathBuf,
}

impl TempDir {
    /// Creates a fresh folder `master-<pid>-<n>-<nanos>` in the system temp dir, mode 0700.
    pub fn new(tag: &str) -> Result<Self> {
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let base = std::env::temp_dir();
        for _ in 0..100 {
            let n = COUNTER.fetch_add(1, Ordering::Relaxed);
            let nanos = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.subsec_nanos())
                .unwrap_or(0);
            let safe_tag: String = tag
                .chars()
                .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
                .take(40)
                .collect();
            let path = base.join(format!(
                "master-{}-{n}-{nanos}-{safe_tag}",
                std::process::id()
            ));
            let mut b = std::fs::DirBuilder::new();
            #[cfg(unix)]
            {
                use std::os::unix::fs::DirBuilderExt;
                b.mode(0o700);
            }
            match b.create(&path) {
                Ok(()) => return Ok(Self { path }),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(Error::io(path, e)),
            }
        }
        Err(Error::Usage("cannot create a temporary folder".into()))
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

/// Checks one stored entry name; returns the relative path to write it to.
pub fn check_entry_name(name: &str) -> std::result::Result<PathBuf, &'static str> {
    if name.contains('\0') {
        return Err("name contains a NUL byte");
    }
    let norm = name.replace('\\', "/");
    if norm.starts_with('/') || (norm.len() > 1 && norm.as_bytes()[1] == b':') {
        return Err("absolute path");
    }
    let p = Path::new(&norm);
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::Normal(s) => out.push(s),
            Component::CurDir => {}
            Component::ParentDir => return Err("'..' path component"),
            Component::RootDir | Component::Prefix(_) => return Err("absolute path"),
        }
    }
    Ok(out)
}

/// Extracts `archive` into a new private temporary folder.
pub fn extract(archive: &Path) -> Result<TempDir> {
    let file = std::fs::File::open(archive).map_err(|e| Error::io(archive, e))?;
    let mut zip =
        zip::ZipArchive::new(std::io::BufReader::new(file)).map_err(|e| Error::Archive {
            path: archive.to_path_buf(),
            message: e.to_string(),
        })?;
    let zerr = |e: zip::result::ZipError| Error::Archive {
        path: archive.to_path_buf(),
        message: e.to_string(),
    };
    // Pass 1: check every name before writing anything.
    let mut plan = Vec::with_capacity(zip.len());
    for i in 0..zip.len() {
        let entry = zip.by_index(i).map_err(zerr)?;
        let name = entry.name().map_err(zerr)?.into_owned();
        let rel = check_entry_name(&name).map_err(|reason| Error::UnsafeEntry {
            path: archive.to_path_buf(),
            entry: name.clone(),
            reason,
        })?;
        if entry.is_symlink() {
            return Err(Error::UnsafeEntry {
                path: archive.to_path_buf(),
                entry: name,
                reason: "symbolic link",
            });
        }
        plan.push((i, rel, entry.is_dir()));
    }
    let stem = archive
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("archive");
    let dir = TempDir::new(stem)?;
    for (i, rel, is_dir) in plan {
        let dest = dir.path().join(&rel);
        if is_dir {
            std::fs::create_dir_all(&dest).map_err(|e| Error::io(&dest, e))?;
            continue;
        }
        if let Some(parent) = dest.parent() {
            std::fs::create_dir_all(parent).map_err(|e| Error::io(parent, e))?;
        }
        let mut entry = zip.by_index(i).map_err(zerr)?;
        let mut out = std::fs::File::create(&dest).map_err(|e| Error::io(&dest, e))?;
        std::io::copy(&mut entry, &mut out).map_err(|e| Error::Archive {
            path: archive.to_path_buf(),
            message: format!("entry '{}': {e}", rel.display()),
        })?;
    }
    Ok(dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entry_names() {
        assert!(check_entry_name("modelDescription.xml").is_ok());
        assert_eq!(
            check_entry_name("./a/b.so").unwrap(),
            PathBuf::from("a/b.so")
        );
        assert_eq!(check_entry_name("../evil"), Err("'..' path component"));
        assert_eq!(check_entry_name("a/../../evil"), Err("'..' path component"));
        assert_eq!(check_entry_name("/etc/passwd"), Err("absolute path"));
        assert_eq!(check_entry_name("C:\\x"), Err("absolute path"));
        assert_eq!(check_entry_name("a\\..\\b"), Err("'..' path component"));
    }

    #[test]
    fn tempdir_removed_on_drop() {
        let d = TempDir::new("t").unwrap();
        let p = d.path().to_path_buf();
        assert!(p.is_dir());
        drop(d);
        assert!(!p.exists());
    }
}
