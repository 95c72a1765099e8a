//! Safe unpacking of an `.fmu` (a zip archive) into a private temporary directory.
//!
//! Every entry is checked before a byte is written: no absolute paths, no `..`, no symlinks (unix
//! mode bits), and the sum of the declared sizes must stay under the limit; while copying, the
//! *actual* number of bytes is counted too, since a zip's declared sizes can lie.

use std::io::{Read, Write};
use std::path::{Component, Path, PathBuf};

use sha2::Digest;

use crate::error::ImportError;

/// Limits of an unpacked archive.
#[derive(Debug, Clone, Copy)]
pub struct ExtractLimits {
    /// Sum of all unpacked file sizes, in bytes.
    pub max_total_bytes: u64,
    /// Number of entries.
    pub max_entries: usize,
}

impl Default for ExtractLimits {
    fn default() -> Self {
        ExtractLimits {
            max_total_bytes: 512 * 1024 * 1024,
            max_entries: 10_000,
        }
    }
}

/// An unpacked FMU: its directory (deleted on drop), its description, and the archive's hash.
#[derive(Debug)]
pub struct UnpackedFmu {
    pub archive_path: PathBuf,
    /// SHA-256 of the `.fmu` file, lowercase hex.
    pub sha256: String,
    pub description: fmi2_md::ModelDescription,
    pub description_xml: String,
    dir: tempfile::TempDir,
}

impl UnpackedFmu {
    /// The root of the unpacked archive.
    pub fn dir(&self) -> &Path {
        self.dir.path()
    }

    /// `file://` URI of the `resources` directory, as `fmi2Instantiate` expects it.
    pub fn resource_uri(&self) -> String {
        let p = self.dir().join("resources");
        let mut uri = String::from("file://");
        for b in p.to_string_lossy().bytes() {
            // Percent-encode everything outside the RFC 3986 unreserved set and '/'.
            if b.is_ascii_alphanumeric() || b"-._~/".contains(&b) {
                uri.push(b as char);
            } else {
                uri.push_str(&format!("%{b:02X}"));
            }
        }
        uri
    }
}

fn sha256_hex(bytes: &[u8]) -> String {
    let digest = sha2::Sha256::digest(bytes);
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// The platform directory of the binaries this importer loads (`instance.rs` loads from it).
pub(crate) const PLATFORM: &str = "linux64";

/// An entry nothing in a run reads: `binaries/<platform>/…` for a platform other than
/// [`PLATFORM`], and the archive's `documentation/` and `sources/` (for people and for source
/// builds; an FMU reaches its files through `resources/`, and this importer reads
/// `modelDescription.xml` from the archive). Such entries are checked like every other but not
/// written: they are often most of an archive (a win64 DLL beside the .so), and on a disk
/// filesystem every directory and file costs a metadata write when unpacked and again when
/// removed (~0.3–0.5 ms each on this project's ext4 VM, `strace -T`).
fn is_not_needed_to_run(rel: &Path) -> bool {
    let mut c = rel.components();
    match c.next() {
        Some(Component::Normal(top)) if top == "binaries" => {
            c.next()
                .is_some_and(|p| p != Component::Normal(PLATFORM.as_ref()))
                && c.next().is_some()
        }
        Some(Component::Normal(top)) => top == "documentation" || top == "sources",
        _ => false,
    }
}

/// Check an entry name and turn it into a relative path that stays inside the target dir.
fn safe_relative_path(name: &str) -> Result<PathBuf, String> {
    if name.contains('\\') {
        return Err("contains a backslash".into());
    }
    if name.contains('\0') {
        return Err("contains a NUL byte".into());
    }
    let p = Path::new(name);
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::Normal(s) => out.push(s),
            Component::CurDir => {}
            Component::ParentDir => return Err("contains a `..` component".into()),
            Component::RootDir | Component::Prefix(_) => {
                return Err("is an absolute path".into());
            }
        }
    }
    Ok(out)
}

const S_IFMT: u32 = 0o170000;
const S_IFLNK: u32 = 0o120000;
const S_IFREG: u32 = 0o100000;
const S_IFDIR: u32 = 0o040000;

type MemZip = zip::ZipArchive<std::io::Cursor<Vec<u8>>>;

fn read_archive(path: &Path) -> Result<Vec<u8>, ImportError> {
    std::fs::read(path).map_err(|e| ImportError::Io {
        path: path.to_path_buf(),
        source: e,
    })
}

/// The zip reader over an archive's bytes (moved in, not copied).
fn zip_of(path: &Path, bytes: Vec<u8>) -> Result<MemZip, ImportError> {
    zip::ZipArchive::new(std::io::Cursor::new(bytes)).map_err(|e| ImportError::NotAZip {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

/// Read only `modelDescription.xml` from the archive (no unpacking, no binary loaded).
pub fn read_model_description(path: &Path) -> Result<fmi2_md::ModelDescription, ImportError> {
    let mut archive = zip_of(path, read_archive(path)?)?;
    let xml = read_description_text(path, &mut archive, ExtractLimits::default())?;
    parse_description(path, &xml)
}

fn read_description_text(
    path: &Path,
    archive: &mut MemZip,
    limits: ExtractLimits,
) -> Result<String, ImportError> {
    let mut file =
        archive
            .by_name("modelDescription.xml")
            .map_err(|_| ImportError::NoDescription {
                path: path.to_path_buf(),
            })?;
    let mut text = String::new();
    let limit = limits.max_total_bytes;
    (&mut file)
        .take(limit + 1)
        .read_to_string(&mut text)
        .map_err(|e| ImportError::BadArchive {
            path: path.to_path_buf(),
            message: format!("modelDescription.xml cannot be read as UTF-8 text: {e}"),
        })?;
    if text.len() as u64 > limit {
        return Err(ImportError::TooLarge {
            path: path.to_path_buf(),
            limit,
        });
    }
    Ok(text)
}

fn parse_description(path: &Path, xml: &str) -> Result<fmi2_md::ModelDescription, ImportError> {
    fmi2_md::ModelDescription::from_xml(xml).map_err(|e| ImportError::BadDescription {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

/// Unpack the archive into a new private temporary directory and parse its description.
pub fn unpack(path: &Path, limits: ExtractLimits) -> Result<UnpackedFmu, ImportError> {
    unpack_in(path, limits, &std::env::temp_dir())
}

/// [`unpack`] with the private directory created inside `parent` (tests check nothing escapes).
pub fn unpack_in(
    path: &Path,
    limits: ExtractLimits,
    parent: &Path,
) -> Result<UnpackedFmu, ImportError> {
    let bad = |message: String| ImportError::BadArchive {
        path: path.to_path_buf(),
        message,
    };
    let bytes = read_archive(path)?;
    let sha256 = sha256_hex(&bytes);
    let mut archive = zip_of(path, bytes)?;
    if archive.len() > limits.max_entries {
        return Err(bad(format!(
            "has {} entries, more than the limit of {}",
            archive.len(),
            limits.max_entries
        )));
    }
    // Pass 1: validate every entry's name, type and declared size before writing anything.
    let mut declared: u64 = 0;
    let mut plan = Vec::with_capacity(archive.len());
    for i in 0..archive.len() {
        let entry = archive
            .by_index_raw(i)
            .map_err(|e| bad(format!("entry {i} is unreadable: {e}")))?;
        let name = entry.name().map_err(|e| bad(e.to_string()))?.to_string();
        let rel = safe_relative_path(&name).map_err(|why| ImportError::UnsafeEntry {
            path: path.to_path_buf(),
            entry: name.clone(),
            why,
        })?;
        let mode = entry.unix_mode().unwrap_or(0);
        let kind = mode & S_IFMT;
        if kind == S_IFLNK || entry.is_symlink() {
            return Err(ImportError::UnsafeEntry {
                path: path.to_path_buf(),
                entry: name,
                why: "is a symbolic link".into(),
            });
        }
        if kind != 0 && kind != S_IFREG && kind != S_IFDIR {
            return Err(ImportError::UnsafeEntry {
                path: path.to_path_buf(),
                entry: name,
                why: format!("is a special file (mode {mode:o})"),
            });
        }
        declared = declared.saturating_add(entry.size());
        if declared > limits.max_total_bytes {
            return Err(ImportError::TooLarge {
                path: path.to_path_buf(),
                limit: limits.max_total_bytes,
            });
        }
        plan.push((rel, entry.is_dir()));
    }
    let dir = tempfile::Builder::new()
        .prefix("dipc-fmu-")
        .tempdir_in(parent)
        .map_err(|e| ImportError::Io {
            path: parent.to_path_buf(),
            source: e,
        })?;
    // Pass 2: write, counting actual bytes against the same limit; what no run reads is
    // checked above but not written (`is_not_needed_to_run`).
    let mut written: u64 = 0;
    let mut buf = vec![0u8; 64 * 1024];
    for (i, (rel, is_dir)) in plan.iter().enumerate() {
        if is_not_needed_to_run(rel) {
            continue;
        }
        let target = dir.path().join(rel);
        let io = |e: std::io::Error| ImportError::Io {
            path: target.clone(),
            source: e,
        };
        if *is_dir || rel.as_os_str().is_empty() {
            std::fs::create_dir_all(&target).map_err(io)?;
            continue;
        }
        if let Some(parent) = target.parent() {
            std::fs::create_dir_all(parent).map_err(io)?;
        }
        let mut entry = archive.by_index(i).map_err(|e| {
            bad(format!(
                "entry `{}` cannot be decompressed: {e}",
                rel.display()
            ))
        })?;
        let mut out = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&target)
            .map_err(io)?;
        loop {
            let n = entry
                .read(&mut buf)
                .map_err(|e| bad(format!("entry `{}` is corrupt: {e}", rel.display())))?;
            if n == 0 {
                break;
            }
            written += n as u64;
            if written > limits.max_total_bytes {
                drop(out);
                // `dir` is removed on return, with everything written so far.
                return Err(ImportError::TooLarge {
                    path: path.to_path_buf(),
                    limit: limits.max_total_bytes,
                });
            }
            out.write_all(&buf[..n]).map_err(io)?;
        }
    }
    let xml = read_description_text(path, &mut archive, limits)?;
    let description = parse_description(path, &xml)?;
    Ok(UnpackedFmu {
        archive_path: path.to_path_buf(),
        sha256,
        description,
        description_xml: xml,
        dir,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_no_run_reads_is_checked_but_not_written() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("M.fmu");
        let xml = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{m}">
  <CoSimulation modelIdentifier="M"/>
  <ModelVariables/>
  <ModelStructure/>
</fmiModelDescription>
"#;
        let mut z = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
        let opts = zip::write::SimpleFileOptions::default();
        for (name, data) in [
            ("modelDescription.xml", xml.as_bytes()),
            ("binaries/linux64/M.so", b"so".as_slice()),
            ("binaries/win64/M.dll", b"dll".as_slice()),
            ("resources/data.txt", b"data".as_slice()),
            ("documentation/index.html", b"doc".as_slice()),
            ("sources/M.c", b"c".as_slice()),
        ] {
            z.start_file(name, opts).unwrap();
            z.write_all(data).unwrap();
        }
        z.finish().unwrap();
        let u = unpack_in(&path, ExtractLimits::default(), dir.path()).unwrap();
        assert_eq!(
            std::fs::read(u.dir().join("binaries/linux64/M.so")).unwrap(),
            b"so"
        );
        assert_eq!(
            std::fs::read(u.dir().join("resources/data.txt")).unwrap(),
            b"data"
        );
        assert!(u.dir().join("modelDescription.xml").exists());
        assert!(!u.dir().join("binaries/win64").exists());
        assert!(!u.dir().join("documentation").exists());
        assert!(!u.dir().join("sources").exists());
        // Still counted against the limits: 2 + 3 + 4 + 3 + 1 bytes plus the XML.
        let tight = ExtractLimits {
            max_total_bytes: xml.len() as u64 + 8,
            ..Default::default()
        };
        assert!(matches!(
            unpack_in(&path, tight, dir.path()),
            Err(ImportError::TooLarge { .. })
        ));
    }

    #[test]
    fn other_platforms_binaries_documentation_and_sources_are_not_unpacked() {
        for p in [
            "binaries/win64/M.dll",
            "binaries/darwin64/M.dylib",
            "binaries/win64/sub/x",
            "documentation/index.html",
            "documentation",
            "sources/model.c",
        ] {
            assert!(is_not_needed_to_run(Path::new(p)), "{p}");
        }
        for p in [
            "binaries/linux64/M.so",
            "binaries/linux64/libdep.so",
            "binaries/win64",
            "resources/binaries/win64/x",
            "resources/documentation/table.csv",
            "resources/sources",
            "modelDescription.xml",
            "documentationX/a",
        ] {
            assert!(!is_not_needed_to_run(Path::new(p)), "{p}");
        }
    }

    #[test]
    fn entry_names_escaping_the_directory_are_refused() {
        assert!(safe_relative_path("../evil.so").is_err());
        assert!(safe_relative_path("binaries/../../evil").is_err());
        assert!(safe_relative_path("/etc/passwd").is_err());
        assert!(safe_relative_path("a\\..\\b").is_err());
        assert_eq!(
            safe_relative_path("./binaries/linux64/M.so").unwrap(),
            PathBuf::from("binaries/linux64/M.so")
        );
    }
}
