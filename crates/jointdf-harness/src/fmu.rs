//! Loading an .fmu once and instantiating it many times.
//!
//! [`Fmu::load`] unzips the archive into a private temporary directory that lives as
//! long as the [`Fmu`] (RAM-backed where there is one: [`unzip_roots`]), hands it to
//! the `fmi` crate's importer and reads its modelDescription into a
//! name -> (value reference, type, causality) table and the output dependencies of the
//! ModelStructure. An [`Fmu`] is `Send + Sync`: share one (an `Arc`, or [`super::Fmus`])
//! between threads; each run creates its own [`Slave`]s (an FMI instance is not `Sync`),
//! so the archive is unzipped once per process, not once per run. [`Fmu::load`] also
//! loads the FMU's shared library and holds it until the [`Fmu`] is dropped; every
//! instance loads the same library again, which the dynamic loader answers from the one
//! already mapped (the FMUs keep no global state).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use fmi::fmi2::Fmi2Error;
use fmi::fmi2::binding::Fmi2Binding;
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::schema::{Causality, ScalarVariableElement, Variability};
use fmi::traits::{FmiImport, FmiInstance};

use super::{Error, FmuError, fmulog};

/// The FMI type of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
}

impl VarType {
    pub fn name(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
            VarType::Enumeration => "Enumeration",
        }
    }
}

/// One variable of the modelDescription.
#[derive(Clone, Debug)]
pub struct Var {
    pub name: String,
    pub vr: u32,
    pub ty: VarType,
    pub causality: Causality,
    pub variability: Variability,
}

/// Archives larger than this (unzipped) are not unzipped into RAM-backed directories
/// (`/dev/shm` is 64 MiB in a default Docker container).
pub const RAM_UNZIP_LIMIT: u128 = 32 << 20;

/// The directories [`Fmu::load`] unzips into, in order of preference: `$TMPDIR` alone
/// if it is set (the user's choice); else the RAM-backed `$XDG_RUNTIME_DIR` and
/// `/dev/shm` where they exist, then the system's temporary directory. Unzipping into
/// RAM and deleting from it is ~1 ms faster per run than on a disk file system (ext4
/// with `discard` here); a RAM directory that does not take the archive (full, not
/// writable) or from which the library does not load (mounted `noexec`) is skipped
/// for the next root, the latter for the rest of the process.
pub fn unzip_roots() -> Vec<PathBuf> {
    roots_from(
        std::env::var_os("TMPDIR"),
        std::env::var_os("XDG_RUNTIME_DIR"),
        Path::new(SHM).is_dir(),
    )
}

const SHM: &str = "/dev/shm";

fn roots_from(
    tmpdir: Option<std::ffi::OsString>,
    runtime_dir: Option<std::ffi::OsString>,
    shm: bool,
) -> Vec<PathBuf> {
    let mut roots = Vec::new();
    if tmpdir.as_ref().is_none_or(|t| t.is_empty()) {
        // XDG: an absolute path, owned by the user (a relative one is to be ignored)
        roots.extend(
            runtime_dir
                .map(PathBuf::from)
                .filter(|d| d.is_absolute() && d.is_dir()),
        );
        if shm {
            roots.push(PathBuf::from(SHM));
        }
    }
    roots.push(std::env::temp_dir());
    // each directory once, at its last place (the temporary directory stays the fallback)
    let mut once: Vec<PathBuf> = Vec::new();
    for r in roots.into_iter().rev() {
        if !once.contains(&r) {
            once.insert(0, r);
        }
    }
    once
}

/// Whether `root` is one of the RAM-backed directories [`unzip_roots`] prefers.
fn is_ram_root(root: &Path) -> bool {
    root == Path::new(SHM) || std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| root == d)
}

/// Roots that took an archive from which the library then did not load.
static FAILED_ROOTS: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

fn failed_roots() -> Vec<PathBuf> {
    FAILED_ROOTS
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .clone()
}

/// Unzips `archive` into a new private directory under `root` (deleted when dropped;
/// also if unzipping fails half-way).
fn unzip_into(
    archive: &mut zip::ZipArchive<std::io::Cursor<&[u8]>>,
    root: &Path,
) -> Result<tempfile::TempDir, String> {
    let dir = tempfile::Builder::new()
        .prefix("jointdf-fmu-")
        .tempdir_in(root)
        .map_err(|e| e.to_string())?;
    extract(archive, dir.path()).map_err(|e| e.to_string())?;
    Ok(dir)
}

/// `archive.extract(dir)`, one `write` per file (the zip crate's copies in 8 KiB
/// pieces: ~70 system calls for a library of 0.5 MB). Entry names that would leave
/// `dir` are refused; an archive with symbolic links goes to the zip crate's extract.
fn extract(
    archive: &mut zip::ZipArchive<std::io::Cursor<&[u8]>>,
    dir: &Path,
) -> zip::result::ZipResult<()> {
    use std::io::Read;
    for i in 0..archive.len() {
        if archive.by_index_raw(i)?.is_symlink() {
            return archive.extract(dir);
        }
    }
    let mut data = Vec::new();
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i)?;
        let Some(name) = entry.enclosed_name() else {
            return Err(zip::result::ZipError::InvalidArchive(
                format!(
                    "entry {:?} would be unzipped outside the directory",
                    entry.name()
                )
                .into(),
            ));
        };
        let path = dir.join(name);
        if entry.is_dir() {
            std::fs::create_dir_all(&path)?;
            continue;
        }
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)?;
        }
        data.clear();
        data.reserve(usize::try_from(entry.size()).unwrap_or(0));
        entry.read_to_end(&mut data)?;
        std::fs::write(&path, &data)?;
        #[cfg(unix)]
        if let Some(mode) = entry.unix_mode() {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&path, std::fs::Permissions::from_mode(mode & 0o7777))?;
        }
    }
    Ok(())
}

/// The `fmi` crate's import of an unzipped archive, and its modelDescription's text.
fn read_import(dir: tempfile::TempDir) -> Result<(Fmi2Import, String), String> {
    let xml = std::fs::read_to_string(dir.path().join("modelDescription.xml"))
        .map_err(|e| format!("modelDescription.xml: {e}"))?;
    let import = Fmi2Import::new(dir, &xml).map_err(|e| e.to_string())?;
    Ok((import, xml))
}

/// The Co-Simulation model identifier of an FMI 2.0 modelDescription.
fn model_identifier(import: &Fmi2Import) -> Result<String, String> {
    let md = import.model_description();
    if md.fmi_version != "2.0" {
        return Err(format!(
            "fmiVersion {} (the harness imports FMI 2.0)",
            md.fmi_version
        ));
    }
    Ok(md
        .co_simulation
        .as_ref()
        .ok_or("no CoSimulation interface")?
        .model_identifier
        .clone())
}

/// A loaded .fmu: the unzipped archive and its interface.
pub struct Fmu {
    pub path: PathBuf,
    pub model_identifier: String,
    /// The shared library, loaded with the archive (so that FMUs loaded in parallel load
    /// their libraries in parallel too, and runs that share the `Fmu` do not load and
    /// unload it each): an instance loads it again, which the dynamic loader answers
    /// from the library already mapped. `None` if it does not load (`fmi2Instantiate`
    /// then reports why). Dropped before `import`, whose drop deletes the unzipped files.
    _library: Option<Fmi2Binding>,
    import: Fmi2Import,
    vars: Vec<Var>,
    by_name: HashMap<String, usize>,
    /// Output name -> the inputs it depends on directly (ModelStructure/Outputs; an
    /// Unknown without a `dependencies` attribute depends on every input).
    deps: HashMap<String, Vec<String>>,
}

// The harness shares a loaded FMU between threads; instances are made per run.
const _: () = {
    const fn shared<T: Send + Sync>() {}
    shared::<Fmu>();
};

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Fmu({})", self.path.display())
    }
}

impl Fmu {
    /// Unzips and reads `path`, and loads its shared library (ahead of
    /// [`Fmu::instantiate`], which reports a library that does not load).
    pub fn load(path: &Path) -> Result<Self, Error> {
        Self::load_in(path, &unzip_roots())
    }

    /// [`Fmu::load`], unzipping into the first of `roots` that takes the archive and
    /// from which its library loads (see [`unzip_roots`]); if the library loads from
    /// none, the archive stays unzipped in the last root that took it and
    /// [`Fmu::instantiate`] reports why.
    pub fn load_in(path: &Path, roots: &[PathBuf]) -> Result<Self, Error> {
        if !path.is_file() {
            return Err(Error::MissingFmu {
                path: path.to_owned(),
            });
        }
        let bad = |message: String| Error::Import {
            path: path.to_owned(),
            message,
        };
        let bytes = std::fs::read(path).map_err(|e| bad(e.to_string()))?;
        let mut archive = zip::ZipArchive::new(std::io::Cursor::new(bytes.as_slice()))
            .map_err(|e| bad(e.to_string()))?;
        let size = archive.decompressed_size().unwrap_or(u128::MAX);
        let failed = failed_roots();
        // the last root is the fallback whatever it is
        let usable: Vec<&PathBuf> = roots
            .iter()
            .enumerate()
            .filter(|&(i, r)| {
                i + 1 == roots.len()
                    || ((size <= RAM_UNZIP_LIMIT || !is_ram_root(r)) && !failed.contains(r))
            })
            .map(|(_, r)| r)
            .collect();
        let mut last_error = String::from("no directory to unzip into");
        let mut unzipped = None;
        // roots that took the archive but from which its library did not load
        let mut no_library: Vec<PathBuf> = Vec::new();
        for root in usable {
            let dir = match unzip_into(&mut archive, root) {
                Ok(dir) => dir,
                Err(e) => {
                    last_error = format!("unzipping into {}: {e}", root.display());
                    continue;
                }
            };
            let (import, xml) = read_import(dir).map_err(&bad)?;
            let id = model_identifier(&import).map_err(&bad)?;
            match import.binding(&id) {
                Ok(library) => {
                    // the library loads from here but did not from an earlier root
                    // (a file system mounted noexec): skip those from now on
                    FAILED_ROOTS
                        .lock()
                        .unwrap_or_else(|p| p.into_inner())
                        .append(&mut no_library);
                    unzipped = Some((import, xml, id, Some(library)));
                    break;
                }
                Err(_) => {
                    no_library.push(root.clone());
                    unzipped = Some((import, xml, id, None));
                }
            }
        }
        let Some((import, xml, model_identifier, library)) = unzipped else {
            return Err(bad(last_error));
        };
        let md = import.model_description();
        let vars: Vec<Var> = md
            .model_variables
            .variables
            .iter()
            .map(|v| Var {
                name: v.name.clone(),
                vr: v.value_reference,
                ty: match v.elem {
                    ScalarVariableElement::Real(_) => VarType::Real,
                    ScalarVariableElement::Integer(_) => VarType::Integer,
                    ScalarVariableElement::Boolean(_) => VarType::Boolean,
                    ScalarVariableElement::String => VarType::String,
                    ScalarVariableElement::Enumeration => VarType::Enumeration,
                },
                causality: v.causality.clone(),
                variability: v.variability.unwrap_or(Variability::Continuous),
            })
            .collect();
        let by_name = vars
            .iter()
            .enumerate()
            .map(|(i, v)| (v.name.clone(), i))
            .collect();

        // fmi-schema reads a missing `dependencies` attribute as an empty list, which
        // would hide a dependency: look at the XML itself for which ones are missing.
        let declared = outputs_with_declared_dependencies(&xml);
        let inputs: Vec<String> = vars
            .iter()
            .filter(|v| v.causality == Causality::Input)
            .map(|v| v.name.clone())
            .collect();
        let mut deps = HashMap::new();
        for unknown in &md.model_structure.outputs.unknowns {
            let Some(out) = vars.get(unknown.index as usize - 1) else {
                return Err(bad(format!(
                    "ModelStructure: no variable of index {}",
                    unknown.index
                )));
            };
            let list = if declared
                .as_ref()
                .is_some_and(|d| !d.contains(&unknown.index))
            {
                inputs.clone()
            } else {
                unknown
                    .dependencies
                    .iter()
                    .filter_map(|&i| vars.get(i as usize - 1))
                    .filter(|v| v.causality == Causality::Input)
                    .map(|v| v.name.clone())
                    .collect()
            };
            deps.insert(out.name.clone(), list);
        }
        Ok(Fmu {
            path: path.to_owned(),
            model_identifier,
            _library: library,
            import,
            vars,
            by_name,
            deps,
        })
    }

    /// The directory the archive is unzipped into (deleted when the [`Fmu`] is dropped).
    pub fn unzipped_dir(&self) -> &Path {
        self.import.archive_path()
    }

    /// The variable called `name`.
    pub fn var(&self, name: &str) -> Option<&Var> {
        self.by_name.get(name).map(|&i| &self.vars[i])
    }

    /// All variables, in modelDescription order.
    pub fn vars(&self) -> &[Var] {
        &self.vars
    }

    /// Whether the modelDescription declares a Real input called `name`.
    pub fn has_input(&self, name: &str) -> bool {
        self.var(name)
            .is_some_and(|v| v.causality == Causality::Input && v.ty == VarType::Real)
    }

    /// Whether the modelDescription declares a Real output called `name`.
    pub fn has_output(&self, name: &str) -> bool {
        self.var(name)
            .is_some_and(|v| v.causality == Causality::Output && v.ty == VarType::Real)
    }

    /// Value reference of `name`, which must exist (an interface fact of docs/fmus.md).
    pub fn vr(&self, name: &str) -> Result<u32, Error> {
        self.var(name).map(|v| v.vr).ok_or_else(|| Error::Import {
            path: self.path.clone(),
            message: format!(
                "{} has no variable \"{name}\" (docs/fmus.md names it)",
                self.model_identifier
            ),
        })
    }

    /// Whether output `output` depends directly on input `input` (ModelStructure).
    pub fn depends(&self, output: &str, input: &str) -> bool {
        self.deps
            .get(output)
            .is_some_and(|d| d.iter().any(|i| i == input))
    }

    /// The names of the variables of causality `parameter`.
    pub fn parameter_names(&self) -> Vec<&str> {
        self.vars
            .iter()
            .filter(|v| v.causality == Causality::Parameter)
            .map(|v| v.name.as_str())
            .collect()
    }

    /// A new Co-Simulation instance named `name` (unique per process, for the log).
    pub fn instantiate(&self, name: String) -> Result<Slave<'_>, Error> {
        let inst = self
            .import
            .instantiate_cs(&name, false, false)
            .map_err(|e| {
                Error::Fmu(Box::new(FmuError {
                    model: self.model_identifier.clone(),
                    role: role_of(&name),
                    call: "fmi2Instantiate",
                    time: None,
                    status: "failed",
                    reached: None,
                    message: fmulog::take(&name)
                        .last()
                        .map_or_else(|| e.to_string(), |m| m.text.clone()),
                }))
            })?;
        Ok(Slave {
            fmu: self,
            inst,
            name,
        })
    }
}

fn role_of(instance: &str) -> String {
    instance.split('#').next().unwrap_or(instance).to_owned()
}

/// Indices of the `<Outputs>` Unknowns that carry a `dependencies` attribute, or `None`
/// when the XML cannot be read (then the parsed lists are taken as they are).
fn outputs_with_declared_dependencies(xml: &str) -> Option<Vec<u32>> {
    let start = xml.find("<Outputs")?;
    let end = start + xml[start..].find("</Outputs>")?;
    let mut found = Vec::new();
    for tag in xml[start..end].split("<Unknown").skip(1) {
        let tag = &tag[..tag.find('>').unwrap_or(tag.len())];
        let index = tag
            .split("index=\"")
            .nth(1)
            .and_then(|s| s.split('"').next())
            .and_then(|s| s.parse().ok())?;
        if tag.contains("dependencies=") {
            found.push(index);
        }
    }
    Some(found)
}

/// One instance of an [`Fmu`], with its calls mapped to [`Error`]s that carry the FMU's
/// log message.
pub struct Slave<'f> {
    pub fmu: &'f Fmu,
    pub inst: InstanceCS,
    pub name: String,
}

fn status_name(e: &Fmi2Error) -> &'static str {
    match e {
        Fmi2Error::Discard => "fmi2Discard",
        Fmi2Error::Error => "fmi2Error",
        Fmi2Error::Fatal => "fmi2Fatal",
        Fmi2Error::TypesPlatformMismatch(_) => "a types platform mismatch",
    }
}

impl Slave<'_> {
    /// The error for a failed `call` at simulation time `time`, with the FMU's message.
    #[cold]
    pub fn error(&mut self, call: &'static str, time: Option<f64>, e: Fmi2Error) -> Error {
        let messages = fmulog::take(&self.name);
        let message = messages
            .iter()
            .rev()
            .find(|m| m.level <= log::Level::Warn || matches!(e, Fmi2Error::Discard))
            .or(messages.last())
            .map_or_else(
                || "(the FMU logged no message)".to_owned(),
                |m| m.text.clone(),
            );
        let status = status_name(&e);
        let reached = match (&e, time) {
            (Fmi2Error::Discard, Some(_)) => self.inst.last_successful_time().ok(),
            _ => None,
        };
        Error::Fmu(Box::new(FmuError {
            model: self.fmu.model_identifier.clone(),
            role: role_of(&self.name),
            call,
            time,
            status,
            reached,
            message,
        }))
    }

    #[inline]
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64], t: f64) -> Result<(), Error> {
        match self.inst.set_real(vrs, values) {
            Ok(_) => Ok(()),
            Err(e) => Err(self.error("fmi2SetReal", Some(t), e)),
        }
    }

    #[inline]
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64], t: f64) -> Result<(), Error> {
        match self.inst.get_real(vrs, values) {
            Ok(_) => Ok(()),
            Err(e) => Err(self.error("fmi2GetReal", Some(t), e)),
        }
    }

    #[inline]
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32], t: f64) -> Result<(), Error> {
        match self.inst.get_integer(vrs, values) {
            Ok(_) => Ok(()),
            Err(e) => Err(self.error("fmi2GetInteger", Some(t), e)),
        }
    }

    #[inline]
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), Error> {
        match self.inst.do_step(t, h, true) {
            Ok(_) => Ok(()),
            Err(e) => Err(self.error("fmi2DoStep", Some(t), e)),
        }
    }

    /// Sets a parameter by name, with the value converted to the variable's type.
    pub fn set_parameter(&mut self, var: &Var, value: &super::Value) -> Result<(), Error> {
        use super::Value;
        let vr = [var.vr];
        let result = match (var.ty, value) {
            (VarType::Real, Value::Real(v)) => self.inst.set_real(&vr, &[*v]),
            (VarType::Real, Value::Integer(v)) => self.inst.set_real(&vr, &[*v as f64]),
            (VarType::Integer | VarType::Enumeration, Value::Integer(v)) => {
                let v = i32::try_from(*v).unwrap_or(if *v < 0 { i32::MIN } else { i32::MAX });
                self.inst.set_integer(&vr, &[v])
            }
            (VarType::Boolean, Value::Boolean(v)) => self.inst.set_boolean(&vr, &[i32::from(*v)]),
            (ty, value) => {
                return Err(Error::Import {
                    path: self.fmu.path.clone(),
                    message: format!("{} is {}, not {value}", var.name, ty.name()),
                });
            }
        };
        match result {
            Ok(_) => Ok(()),
            Err(e) => Err(self.error("fmi2Set (parameter)", None, e)),
        }
    }

    pub fn enter_initialization_mode(&mut self, start: f64) -> Result<(), Error> {
        match FmiInstance::enter_initialization_mode(&mut self.inst, None, start, None) {
            Ok(_) => Ok(()),
            Err(e) => Err(self.error("fmi2EnterInitializationMode", Some(start), e)),
        }
    }

    pub fn exit_initialization_mode(&mut self, start: f64) -> Result<(), Error> {
        match FmiInstance::exit_initialization_mode(&mut self.inst) {
            Ok(_) => Ok(()),
            Err(e) => Err(self.error("fmi2ExitInitializationMode", Some(start), e)),
        }
    }

    pub fn terminate(&mut self, t: f64) -> Result<(), Error> {
        match FmiInstance::terminate(&mut self.inst) {
            Ok(_) => Ok(()),
            Err(e) => Err(self.error("fmi2Terminate", Some(t), e)),
        }
    }
}

impl Drop for Slave<'_> {
    fn drop(&mut self) {
        fmulog::forget(&self.name);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_declared_dependencies() {
        let xml = r#"<ModelStructure><Outputs>
            <Unknown index="3" dependencies=""/>
            <Unknown index="7" dependencies="1 2"/>
            <Unknown index="8"/>
        </Outputs><InitialUnknowns><Unknown index="9"/></InitialUnknowns>"#;
        assert_eq!(outputs_with_declared_dependencies(xml), Some(vec![3, 7]));
        assert_eq!(outputs_with_declared_dependencies("<x/>"), None);
    }

    #[test]
    fn unzip_roots_prefer_ram_unless_tmpdir_is_set() {
        let tmp = std::env::temp_dir();
        let here = std::env::current_dir().unwrap();
        let shm = PathBuf::from(SHM);
        // $TMPDIR set: the user's choice alone (std::env::temp_dir() is $TMPDIR then)
        assert_eq!(roots_from(Some("/x".into()), None, true), vec![tmp.clone()]);
        assert_eq!(
            roots_from(Some("/x".into()), Some(here.clone().into()), true),
            vec![tmp.clone()]
        );
        // unset (or empty): the runtime dir if it is an absolute directory, /dev/shm
        assert_eq!(roots_from(None, None, true), vec![shm.clone(), tmp.clone()]);
        assert_eq!(roots_from(Some("".into()), None, false), vec![tmp.clone()]);
        assert_eq!(
            roots_from(None, Some(here.clone().into()), true),
            vec![here.clone(), shm.clone(), tmp.clone()]
        );
        assert_eq!(
            roots_from(None, Some("relative/dir".into()), false),
            vec![tmp.clone()]
        );
        assert_eq!(
            roots_from(None, Some(here.join("no such dir").into()), true),
            vec![shm, tmp.clone()]
        );
        // the same directory twice is tried once, at its last place
        assert_eq!(
            roots_from(None, Some(tmp.clone().into()), false),
            vec![tmp.clone()]
        );
        assert_eq!(
            roots_from(None, Some(tmp.clone().into()), true),
            vec![PathBuf::from(SHM), tmp]
        );
    }
}
