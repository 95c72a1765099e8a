//! Writing the `.fmu` archive (feature `package`): a zip with `modelDescription.xml`,
//! `binaries/linux64/<modelIdentifier>.so`, optionally `binaries/win64/<modelIdentifier>.dll`
//! (the same crate cross-built for `x86_64-pc-windows-gnu`), and `documentation/index.html`.
//!
//! Each binary's first bytes are checked against its platform (ELF for linux64, PE's `MZ` for
//! win64): the archive is what an importer on that platform loads, so a swapped or truncated file
//! must fail here, not in the user's tool.

use std::io::Write;
use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum PackageError {
    #[error("modelDescription.xml is unusable: {0}")]
    Description(String),
    #[error("cannot read the binary {path}: {err}")]
    Binary { path: String, err: std::io::Error },
    #[error("cannot write {path}: {err}")]
    Io { path: String, err: std::io::Error },
    #[error("zip: {0}")]
    Zip(#[from] zip::result::ZipError),
}

/// What goes into one archive.
pub struct FmuContents<'a> {
    pub model_description_xml: &'a str,
    pub documentation_html: &'a str,
    /// The built shared library; stored as `binaries/linux64/<modelIdentifier>.so`.
    pub binary: &'a Path,
    /// The same library built for Windows x64, if any; stored as
    /// `binaries/win64/<modelIdentifier>.dll`.
    pub win64_binary: Option<&'a Path>,
}

/// Read a binary and check that it starts with its platform's magic bytes.
fn read_binary(path: &Path, magic: &[u8], kind: &str) -> Result<Vec<u8>, PackageError> {
    let bytes = std::fs::read(path).map_err(|err| PackageError::Binary {
        path: path.display().to_string(),
        err,
    })?;
    if !bytes.starts_with(magic) {
        return Err(PackageError::Binary {
            path: path.display().to_string(),
            err: std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!("not a {kind} binary"),
            ),
        });
    }
    Ok(bytes)
}

/// Write `out` (parent directories are created). The model identifier is taken from the XML,
/// which is parsed and checked to be FMI 2.0 Co-Simulation first.
pub fn write_fmu(out: &Path, contents: &FmuContents<'_>) -> Result<(), PackageError> {
    let md = fmi2_md::ModelDescription::from_xml(contents.model_description_xml)
        .map_err(|e| PackageError::Description(e.to_string()))?;
    if md.fmi_version != "2.0" {
        return Err(PackageError::Description(format!(
            "fmiVersion {} is not 2.0",
            md.fmi_version
        )));
    }
    let id = md
        .cs_identifier()
        .ok_or_else(|| PackageError::Description("no CoSimulation element".into()))?
        .to_string();
    let so = read_binary(contents.binary, b"\x7fELF", "linux64 (ELF)")?;
    let dll = contents
        .win64_binary
        .map(|p| read_binary(p, b"MZ", "win64 (PE)"))
        .transpose()?;
    let io = |err| PackageError::Io {
        path: out.display().to_string(),
        err,
    };
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    // Write to a temporary name first so a half-written archive never carries the final name;
    // the process id keeps concurrent packagers (several engineers, CI jobs) apart.
    let tmp = out.with_extension(format!("fmu.{}.partial", std::process::id()));
    // On any failure after the temporary file exists (zip, write or rename), remove it so no
    // `.partial` file is left behind.
    let written = (|| -> Result<(), PackageError> {
        let file = std::fs::File::create(&tmp).map_err(io)?;
        let mut zip = zip::ZipWriter::new(file);
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated)
            .unix_permissions(0o644);
        zip.start_file("modelDescription.xml", opts)?;
        zip.write_all(contents.model_description_xml.as_bytes())
            .map_err(io)?;
        // The linux64 binary is stored, not deflated: an importer on Linux (dipc, fmpy,
        // libcosim) unpacks it at every load, and inflating ~1 MB cost ~4 ms of a 10 ms load
        // here; the archives grow by 0.24 (plant) and 0.45 MB (controller). Store (0) and
        // deflate (8) are the two methods every zip reader supports. The DLL stays deflated: it
        // is the larger file, and dipc's importer unpacks only its own platform's binary.
        zip.start_file(
            format!("binaries/linux64/{id}.so"),
            opts.compression_method(zip::CompressionMethod::Stored)
                .unix_permissions(0o755),
        )?;
        zip.write_all(&so).map_err(io)?;
        if let Some(dll) = &dll {
            zip.start_file(
                format!("binaries/win64/{id}.dll"),
                opts.unix_permissions(0o755),
            )?;
            zip.write_all(dll).map_err(io)?;
        }
        zip.start_file("documentation/index.html", opts)?;
        zip.write_all(contents.documentation_html.as_bytes())
            .map_err(io)?;
        zip.finish()?;
        std::fs::rename(&tmp, out).map_err(io)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}
