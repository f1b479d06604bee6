//! Opening an FMI 2.0 or FMI 3.0 FMU (Co-Simulation, Model Exchange or both): extract, read
//! the model description, load the binary, instantiate.
//!
//! The archive's `fmiVersion` is sniffed first ([`model_description::fmi_version`]). An FMI
//! 3.0 description is read with [`model_description::fmi3`] and presented to the rest of
//! `cosim` as FMI 2.0-shaped scalars ([`crate::flat`]): [`Fmu::model_description`] is that
//! shape for both versions. Its binary comes from `binaries/<FMI 3.0 platform>/`
//! ([`platform_folder`]) and is driven by [`crate::fmi3`].
//!
//! Checks run in the order a user would fix them — archive, `modelDescription.xml`, FMI
//! version, `<CoSimulation>` or `<ModelExchange>`, binary, symbols — so the first error
//! reported is the most fundamental one. The binary loaded at open is that of the default
//! interface ([`Fmu::default_interface`]: Co-Simulation where offered); the functions
//! resolved are those its model description declares ([`Capabilities`]).

use std::os::unix::ffi::OsStrExt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use std::sync::OnceLock;

use model_description::{
    CoSimulation, ModelDescription, ModelExchange, ScalarVariable, fmi3 as md3,
};

use crate::archive::{self, ExtractOptions};
use crate::component::Interface;
use crate::error::Error;
use crate::flat::{self, Flat};
use crate::fmi2::{
    Capabilities, FMI2_CO_SIMULATION, FMI2_MODEL_EXCHANGE, Instance, InstantiateArgs, Library,
    LogSink,
};
use crate::fmi3;

/// The FMI 2.0 platform folder under `binaries/` for this build of the master.
#[cfg(all(target_os = "linux", target_pointer_width = "64"))]
pub const PLATFORM: &str = "linux64";
/// The FMI 2.0 platform folder under `binaries/` for this build of the master.
#[cfg(all(target_os = "linux", target_pointer_width = "32"))]
pub const PLATFORM: &str = "linux32";
/// The FMI 2.0 platform folder under `binaries/` for this build of the master.
#[cfg(target_os = "macos")]
pub const PLATFORM: &str = "darwin64";

/// The FMI 3.0 platform folder under `binaries/` for this build of the master
/// (`<arch>-<os>`, FMI 3.0 §2.5.1.1).
#[cfg(all(target_os = "linux", target_arch = "x86_64"))]
pub const PLATFORM3: &str = "x86_64-linux";
/// The FMI 3.0 platform folder under `binaries/` for this build of the master.
#[cfg(all(target_os = "linux", target_arch = "aarch64"))]
pub const PLATFORM3: &str = "aarch64-linux";
/// The FMI 3.0 platform folder under `binaries/` for this build of the master.
#[cfg(all(target_os = "linux", target_arch = "x86"))]
pub const PLATFORM3: &str = "x86-linux";
/// The FMI 3.0 platform folder under `binaries/` for this build of the master.
#[cfg(all(target_os = "macos", target_arch = "x86_64"))]
pub const PLATFORM3: &str = "x86_64-darwin";
/// The FMI 3.0 platform folder under `binaries/` for this build of the master.
#[cfg(all(target_os = "macos", target_arch = "aarch64"))]
pub const PLATFORM3: &str = "aarch64-darwin";
/// The FMI 3.0 platform folder under `binaries/` for this build of the master (none is
/// defined for this architecture).
#[cfg(not(any(
    all(
        target_os = "linux",
        any(target_arch = "x86_64", target_arch = "aarch64", target_arch = "x86")
    ),
    all(
        target_os = "macos",
        any(target_arch = "x86_64", target_arch = "aarch64")
    )
)))]
pub const PLATFORM3: &str = "unknown";

/// The FMI version of an FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FmiVersion {
    /// FMI 2.0.
    Fmi2,
    /// FMI 3.0.
    Fmi3,
}

impl FmiVersion {
    /// `2.0` or `3.0`.
    pub fn as_str(self) -> &'static str {
        match self {
            FmiVersion::Fmi2 => "2.0",
            FmiVersion::Fmi3 => "3.0",
        }
    }
}

/// The folder under `binaries/` that holds this platform's binary of an FMU of `version`:
/// the one place that decides it.
pub fn platform_folder(version: FmiVersion) -> &'static str {
    match version {
        FmiVersion::Fmi2 => PLATFORM,
        FmiVersion::Fmi3 => PLATFORM3,
    }
}

/// Every folder under `binaries/` this master may load from (FMI 2.0's, then FMI 3.0's).
pub fn platform_folders() -> &'static [&'static str] {
    &[PLATFORM, PLATFORM3]
}

/// The shared-library suffix on this platform.
#[cfg(target_os = "macos")]
pub const LIBRARY_SUFFIX: &str = ".dylib";
/// The shared-library suffix on this platform.
#[cfg(not(target_os = "macos"))]
pub const LIBRARY_SUFFIX: &str = ".so";

/// A loaded FMU: its model description and its binary, ready to instantiate.
///
/// The extraction folder and the library stay alive as long as this value or any
/// [`Instance`] made from it; the folder is removed when the last of them drops.
pub struct Fmu {
    model_description: ModelDescription,
    co_simulation: Option<CoSimulation>,
    model_exchange: Option<ModelExchange>,
    /// The binaries and, for FMI 3.0, the scalars.
    binding: Binding,
    guard: Option<Arc<dyn std::any::Any + Send + Sync>>,
    source: PathBuf,
    root: PathBuf,
    resource_uri: String,
}

/// The binary of the default interface, and that of the other interface when its
/// modelIdentifier differs, loaded when first asked for ([`Fmu::library_for`]).
enum Binding {
    Fmi2 {
        library: Arc<Library>,
        other_library: OnceLock<Arc<Library>>,
    },
    Fmi3 {
        flat: Arc<Flat>,
        library: Arc<fmi3::Library>,
        other_library: OnceLock<Arc<fmi3::Library>>,
    },
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("model_name", &self.model_description.model_name)
            .field("source", &self.source)
            .field("root", &self.root)
            .finish_non_exhaustive()
    }
}

/// Reads an `.fmu` archive's modelDescription.xml without loading its binary, so that FMUs
/// built for other platforms can be described too: FMI 2.0 as it is, FMI 3.0 as its FMI
/// 2.0-shaped scalars ([`crate::flat`]). Errors as [`Fmu::open`]'s.
pub fn read_model_description(path: impl AsRef<Path>) -> Result<ModelDescription, Error> {
    let path = path.as_ref();
    let extracted = archive::extract(path)?;
    Ok(read_any(path, extracted.path())?.0)
}

/// The model description below `root` of the FMU `source`, FMI 2.0 or 3.0 (sniffed), with
/// the scalars of an FMI 3.0 one; errors name the file inside the archive.
fn read_any(source: &Path, root: &Path) -> Result<(ModelDescription, Option<Flat>), Error> {
    let xml_path = root.join("modelDescription.xml");
    let label = source.join("modelDescription.xml");
    let bytes = match std::fs::read(&xml_path) {
        Ok(b) => b,
        Err(_) if !xml_path.is_file() => {
            return Err(Error::MissingModelDescription {
                location: source.to_path_buf(),
            });
        }
        Err(e) => {
            return Err(Error::Io {
                action: "read",
                path: label,
                source: e,
            });
        }
    };
    match model_description::fmi_version(&bytes) {
        Ok(version) if version.trim().starts_with("3.") => {
            let md =
                md3::ModelDescription::from_bytes(bytes).map_err(|e| Error::ModelDescription {
                    file: label.clone(),
                    line: e.line,
                    message: e.message,
                })?;
            let flat = flat::flatten(&md).map_err(|message| Error::ModelDescription {
                file: label.clone(),
                line: None,
                message,
            })?;
            Ok((flat.description.clone(), Some(flat)))
        }
        // The bytes in hand are the file's: parsed once, not read again.
        Ok(version) if version.starts_with("2.") => Ok((parse_description(source, bytes)?, None)),
        _ => Ok((read_description(source, root)?, None)),
    }
}

/// The modelDescription.xml below `root` of the FMU `source`, checked to be FMI 2.0; errors
/// name the file inside the archive, not the temporary copy.
fn read_description(source: &Path, root: &Path) -> Result<ModelDescription, Error> {
    let xml_path = root.join("modelDescription.xml");
    let label = source.join("modelDescription.xml");
    if !xml_path.is_file() {
        return Err(Error::MissingModelDescription {
            location: source.to_path_buf(),
        });
    }
    // A 1.0 or 3.0 file would fail the typed 2.0 parse with some unrelated complaint;
    // look at the root element first so the user hears about the version.
    match peek_fmi_version(&xml_path) {
        Some(version) if !version.trim().starts_with("2.") => {
            return Err(Error::UnsupportedFmiVersion {
                file: label,
                version,
            });
        }
        _ => {}
    }
    let bytes = std::fs::read(&xml_path).map_err(|e| Error::Io {
        action: "read",
        path: label.clone(),
        source: e,
    })?;
    parse_description(source, bytes)
}

/// [`read_description`] of the file's `bytes`, once read.
fn parse_description(source: &Path, bytes: Vec<u8>) -> Result<ModelDescription, Error> {
    let label = source.join("modelDescription.xml");
    let model_description =
        ModelDescription::from_bytes(bytes).map_err(|e| Error::ModelDescription {
            file: label.clone(),
            line: e.line,
            message: e.message,
        })?;
    if !model_description.fmi_version.trim().starts_with("2.") {
        return Err(Error::UnsupportedFmiVersion {
            file: label,
            version: model_description.fmi_version,
        });
    }
    Ok(model_description)
}

impl Fmu {
    /// Opens an `.fmu` archive with the default extraction limits.
    pub fn open(path: impl AsRef<Path>) -> Result<Fmu, Error> {
        Self::open_with(path, &ExtractOptions::default())
    }

    /// Opens an `.fmu` archive with explicit extraction limits and placement.
    pub fn open_with(path: impl AsRef<Path>, options: &ExtractOptions) -> Result<Fmu, Error> {
        let path = path.as_ref();
        let selection = archive::Selection::Platforms(platform_folders());
        let extracted = archive::extract_selected(path, options, selection)?;
        let root = extracted.path().to_path_buf();
        let guard: Arc<dyn std::any::Any + Send + Sync> = Arc::new(extracted);
        Self::load(path, root, Some(guard))
    }

    /// Opens the `.fmu` archive stored (not compressed) as entry `entry` of the archive
    /// `outer` (a component of an SSP: [`archive::Selection::LeavingStoredFmus`]), read in
    /// place, with the default extraction limits; messages name it `outer/entry`.
    pub fn open_entry(outer: &Path, entry: &Path) -> Result<Fmu, Error> {
        let selection = archive::Selection::Platforms(platform_folders());
        let extracted =
            archive::extract_entry(outer, entry, &ExtractOptions::default(), selection)?;
        let root = extracted.path().to_path_buf();
        let guard: Arc<dyn std::any::Any + Send + Sync> = Arc::new(extracted);
        Self::load(&outer.join(entry), root, Some(guard))
    }

    /// Opens an FMU that is already unpacked in `dir` (nothing is copied or removed).
    pub fn from_unpacked_dir(dir: impl AsRef<Path>) -> Result<Fmu, Error> {
        let dir = dir.as_ref();
        let root = dir.canonicalize().map_err(|source| Error::Io {
            action: "open",
            path: dir.to_path_buf(),
            source,
        })?;
        Self::load(dir, root, None)
    }

    fn load(
        source: &Path,
        root: PathBuf,
        guard: Option<Arc<dyn std::any::Any + Send + Sync>>,
    ) -> Result<Fmu, Error> {
        let (model_description, flat) = read_any(source, &root)?;
        let label = source.join("modelDescription.xml");
        let co_simulation = model_description.co_simulation.clone();
        let model_exchange = model_description.model_exchange.clone();
        let identifier = match (&co_simulation, &model_exchange) {
            (Some(cs), _) => cs.model_identifier.clone(),
            (None, Some(me)) => me.model_identifier.clone(),
            (None, None) => return Err(Error::NotCoSimulation { file: label }),
        };
        let default = if co_simulation.is_some() {
            Interface::CoSimulation
        } else {
            Interface::ModelExchange
        };
        let binding = match flat {
            None => Binding::Fmi2 {
                library: load_binary(
                    source,
                    &root,
                    &model_description,
                    &identifier,
                    default,
                    &guard,
                )?,
                other_library: OnceLock::new(),
            },
            Some(flat) => Binding::Fmi3 {
                library: load_binary3(source, &root, &flat.fmi3, &identifier, default, &guard)?,
                flat: Arc::new(flat),
                other_library: OnceLock::new(),
            },
        };
        let resource_uri = file_uri(&root.join("resources"));
        Ok(Fmu {
            model_description,
            co_simulation,
            model_exchange,
            binding,
            guard,
            source: source.to_path_buf(),
            root,
            resource_uri,
        })
    }

    /// The interfaces the FMU offers, Co-Simulation first.
    pub fn interfaces(&self) -> Vec<Interface> {
        let mut v = Vec::with_capacity(2);
        if self.co_simulation.is_some() {
            v.push(Interface::CoSimulation);
        }
        if self.model_exchange.is_some() {
            v.push(Interface::ModelExchange);
        }
        v
    }

    /// Whether the FMU offers `interface`.
    pub fn offers(&self, interface: Interface) -> bool {
        match interface {
            Interface::CoSimulation => self.co_simulation.is_some(),
            Interface::ModelExchange => self.model_exchange.is_some(),
        }
    }

    /// Co-Simulation where offered, else Model Exchange (so that an FMU that offers both
    /// runs as it always did).
    pub fn default_interface(&self) -> Interface {
        if self.co_simulation.is_some() {
            Interface::CoSimulation
        } else {
            Interface::ModelExchange
        }
    }

    /// The `modelIdentifier` of `interface`, if the FMU offers it.
    pub fn identifier_of(&self, interface: Interface) -> Option<&str> {
        match interface {
            Interface::CoSimulation => self.co_simulation.as_ref().map(|c| &*c.model_identifier),
            Interface::ModelExchange => self.model_exchange.as_ref().map(|m| &*m.model_identifier),
        }
    }

    /// The binary that serves `interface`: the one loaded at open when the identifiers
    /// agree, else the other one, loaded now (once). An interface the FMU does not offer
    /// is [`Error::InterfaceNotOffered`].
    /// An FMI 3.0 FMU has no FMI 2.0 binary: [`Error::OtherFmiVersion`] (see
    /// [`Fmu::library3_for`]).
    pub fn library_for(&self, interface: Interface) -> Result<&Arc<Library>, Error> {
        let Some(identifier) = self.identifier_of(interface) else {
            return Err(Error::InterfaceNotOffered {
                file: self.source.join("modelDescription.xml"),
                instance: None,
                interface,
            });
        };
        let Binding::Fmi2 {
            library,
            other_library,
        } = &self.binding
        else {
            return Err(self.other_version(FmiVersion::Fmi2));
        };
        if identifier == self.model_identifier() {
            // The binary of the default interface serves this one too: its functions were
            // resolved where present; refuse it now if it lacks one.
            library.require(&only(interface))?;
            return Ok(library);
        }
        if let Some(l) = other_library.get() {
            return Ok(l);
        }
        let library = load_binary(
            &self.source,
            &self.root,
            &self.model_description,
            identifier,
            interface,
            &self.guard,
        )?;
        Ok(other_library.get_or_init(|| library))
    }

    /// [`Fmu::library_for`] for an FMI 3.0 FMU; an FMI 2.0 one is
    /// [`Error::OtherFmiVersion`].
    pub fn library3_for(&self, interface: Interface) -> Result<&Arc<fmi3::Library>, Error> {
        let Some(identifier) = self.identifier_of(interface) else {
            return Err(Error::InterfaceNotOffered {
                file: self.source.join("modelDescription.xml"),
                instance: None,
                interface,
            });
        };
        let Binding::Fmi3 {
            library,
            other_library,
            flat,
        } = &self.binding
        else {
            return Err(self.other_version(FmiVersion::Fmi3));
        };
        if identifier == self.model_identifier() {
            library.require(&only3(interface))?;
            return Ok(library);
        }
        if let Some(l) = other_library.get() {
            return Ok(l);
        }
        let library = load_binary3(
            &self.source,
            &self.root,
            &flat.fmi3,
            identifier,
            interface,
            &self.guard,
        )?;
        Ok(other_library.get_or_init(|| library))
    }

    fn other_version(&self, asked: FmiVersion) -> Error {
        Error::OtherFmiVersion {
            file: self.source.join("modelDescription.xml"),
            version: self.fmi_version().as_str(),
            asked: asked.as_str(),
        }
    }

    /// The FMI version of the archive.
    pub fn fmi_version(&self) -> FmiVersion {
        match self.binding {
            Binding::Fmi2 { .. } => FmiVersion::Fmi2,
            Binding::Fmi3 { .. } => FmiVersion::Fmi3,
        }
    }

    /// The scalars of an FMI 3.0 FMU (`None` for FMI 2.0).
    pub fn flat(&self) -> Option<&Arc<Flat>> {
        match &self.binding {
            Binding::Fmi2 { .. } => None,
            Binding::Fmi3 { flat, .. } => Some(flat),
        }
    }

    /// Whether `name` is a structural parameter that can size arrays (FMI 3.0: causality
    /// `structuralParameter`, an integer type); always `false` for FMI 2.0.
    pub fn is_structural_parameter(&self, name: &str) -> bool {
        self.fmi3_model_description()
            .and_then(|md| md.variable(name))
            .is_some_and(flat::is_structural)
    }

    /// The structural parameters given values ([`Fmu::set_structural`]), as (name, value),
    /// in the order they are set on each new instance; empty when the arrays have the sizes
    /// of the start values.
    pub fn structural_values(&self) -> Vec<(String, u64)> {
        let Some(flat) = self.flat() else {
            return Vec::new();
        };
        flat.structural
            .iter()
            .map(|&(vr, value)| {
                let name = flat.description.model_variables[vr as usize].name.clone();
                (name, value as u64)
            })
            .collect()
    }

    /// Gives the FMI 3.0 structural parameters `values` (name, value) in place of their
    /// start values, before any instance is made: FMI 3.0 sets structural parameters before
    /// initialisation, and an array whose dimension names one has its value as its size. The
    /// FMU's scalars ([`Fmu::model_description`], [`Fmu::flat`]) are sized again, and every
    /// instance made afterwards gets these values first ([`crate::flat::Flat::structural`]).
    /// A second call replaces the values of the first.
    ///
    /// The FMU decides which values it accepts and what other structural parameters follow
    /// from them (the FMI 3.0 PendulumChain's `n_s` = n − 1): an instance is made, the values
    /// set, every structural parameter read back, and the instance freed. Errors are
    /// messages naming the variable: not a structural parameter, an FMI 2.0 FMU, the FMU's
    /// refusal with its logged reason.
    pub fn set_structural(&mut self, values: &[(String, u64)]) -> Result<(), String> {
        let interface = self.default_interface();
        let Binding::Fmi3 { flat, library, .. } = &mut self.binding else {
            let names: Vec<&str> = values.iter().map(|(n, _)| n.as_str()).collect();
            return Err(format!(
                "{}: an FMI 2.0 FMU has no structural parameters",
                names.join(", ")
            ));
        };
        let mut given: Vec<(String, u64)> = values.to_vec();
        let candidate = flat::flatten_sized(&flat.fmi3, &given)?;
        let mut resource_path = self.root.join("resources").display().to_string();
        resource_path.push('/');
        let collector = crate::fmi2::LogCollector::new();
        let mut probe = fmi3::Instance::instantiate(
            library,
            fmi3::InstantiateArgs {
                instance_name: "structural-parameters",
                interface,
                instantiation_token: &candidate.fmi3.instantiation_token,
                resource_path: &resource_path,
                logging_on: false,
                log_sink: collector.sink(),
                flat: Arc::new(candidate.clone()),
            },
        )
        .map_err(|e| match e {
            Error::Fmi(f) => match f.kind {
                crate::fmi2::FmiErrorKind::Status {
                    message: Some(m), ..
                } if m.starts_with(f.function) => format!("the FMU refused it: {m}"),
                crate::fmi2::FmiErrorKind::Status {
                    message: Some(m), ..
                } => format!("the FMU refused it: {}: {m}", f.function),
                _ => f.to_string(),
            },
            e => e.to_string(),
        })?;
        // The structural parameters that follow the given ones, read back from the FMU.
        let mut follow = Vec::new();
        for v in &candidate.fmi3.model_variables {
            if !flat::is_structural(v) || given.iter().any(|(n, _)| *n == v.name) {
                continue;
            }
            let Some(s) = candidate
                .description
                .model_variables
                .iter()
                .find(|s| s.name == v.name)
            else {
                continue;
            };
            let mut value = [0i32];
            probe
                .get_integer(&[s.value_reference], &mut value)
                .map_err(|e| format!("reading the structural parameter `{}`: {e}", v.name))?;
            let start = v.kind.integer_start().and_then(|s| s.first().copied());
            if start != Some(i128::from(value[0])) {
                let value = u64::try_from(value[0]).map_err(|_| {
                    format!(
                        "the FMU gives the structural parameter `{}` = {}",
                        v.name, value[0]
                    )
                })?;
                follow.push((v.name.clone(), value));
            }
        }
        drop(probe);
        let sized = if follow.is_empty() {
            candidate
        } else {
            given.extend(follow);
            flat::flatten_sized(&flat.fmi3, &given)?
        };
        // The description's start values of a resized array are those of the start size;
        // the FMU's, at this size, are read in Initialization Mode (FMI 3.0 sets whole arrays,
        // so the binding needs every element's value to set one of them before
        // initialisation). An FMU that cannot be initialised with its defaults keeps the
        // description's (its elements are then fetched when needed, where allowed).
        let sized = match fmi3::Instance::instantiate(
            library,
            fmi3::InstantiateArgs {
                instance_name: "structural-parameters",
                interface,
                instantiation_token: &sized.fmi3.instantiation_token,
                resource_path: &resource_path,
                logging_on: false,
                log_sink: collector.sink(),
                flat: Arc::new(sized.clone()),
            },
        ) {
            Ok(mut probe) => {
                let mut md = sized.fmi3.clone();
                if flat::read_resized_starts(&mut probe, &sized, &mut md) {
                    flat::flatten_sized(&md, &given)?
                } else {
                    sized
                }
            }
            Err(_) => sized,
        };
        self.model_description = sized.description.clone();
        *flat = Arc::new(sized);
        Ok(())
    }

    /// The FMI 3.0 model description as read (`None` for FMI 2.0; the FMI 2.0-shaped one is
    /// [`Fmu::model_description`]).
    pub fn fmi3_model_description(&self) -> Option<&md3::ModelDescription> {
        self.flat().map(|f| &f.fmi3)
    }

    /// The parsed `modelDescription.xml`; for FMI 3.0, its FMI 2.0-shaped scalars
    /// ([`crate::flat`]).
    pub fn model_description(&self) -> &ModelDescription {
        &self.model_description
    }

    /// The `<CoSimulation>` element, if the FMU offers Co-Simulation.
    pub fn co_simulation(&self) -> Option<&CoSimulation> {
        self.co_simulation.as_ref()
    }

    /// The `<ModelExchange>` element, if the FMU offers Model Exchange.
    pub fn model_exchange(&self) -> Option<&ModelExchange> {
        self.model_exchange.as_ref()
    }

    /// The `modelIdentifier` of the default interface, the base name of the binary loaded at
    /// open.
    pub fn model_identifier(&self) -> &str {
        self.identifier_of(self.default_interface())
            .unwrap_or_default()
    }

    /// The archive or folder this FMU was opened from.
    pub fn source(&self) -> &Path {
        &self.source
    }

    /// The folder the FMU is unpacked in (the temporary folder for an archive).
    pub fn unpacked_dir(&self) -> &Path {
        &self.root
    }

    /// The `file://` URI of the `resources` folder passed to `fmi2Instantiate`.
    pub fn resource_uri(&self) -> &str {
        &self.resource_uri
    }

    /// The FMI 2.0 binary of the default interface (`None` for an FMI 3.0 FMU: see
    /// [`Fmu::library3`]).
    pub fn library(&self) -> Option<&Arc<Library>> {
        match &self.binding {
            Binding::Fmi2 { library, .. } => Some(library),
            Binding::Fmi3 { .. } => None,
        }
    }

    /// The FMI 3.0 binary of the default interface (`None` for an FMI 2.0 FMU).
    pub fn library3(&self) -> Option<&Arc<fmi3::Library>> {
        match &self.binding {
            Binding::Fmi2 { .. } => None,
            Binding::Fmi3 { library, .. } => Some(library),
        }
    }

    /// The binary's path (of the default interface), either version.
    pub fn library_path(&self) -> &Path {
        match &self.binding {
            Binding::Fmi2 { library, .. } => library.path(),
            Binding::Fmi3 { library, .. } => library.path(),
        }
    }

    /// The variable with this name, or an error naming it and the model.
    pub fn variable(&self, name: &str) -> Result<&ScalarVariable, Error> {
        self.model_description
            .variable(name)
            .ok_or_else(|| Error::UnknownVariable {
                model: self.model_description.model_name.clone(),
                name: name.to_owned(),
            })
    }

    /// The value reference of the variable with this name.
    pub fn value_reference(&self, name: &str) -> Result<u32, Error> {
        self.variable(name).map(|v| v.value_reference)
    }

    /// Calls `fmi2Instantiate` for the default interface (Co-Simulation where offered),
    /// not visible, with the model's GUID and resource URI; the FMU's messages go to
    /// `log_sink`.
    pub fn instantiate(
        &self,
        instance_name: &str,
        logging_on: bool,
        log_sink: LogSink,
    ) -> Result<Instance, Error> {
        self.instantiate_as(
            self.default_interface(),
            instance_name,
            logging_on,
            log_sink,
        )
    }

    /// [`Fmu::instantiate`] for `interface` (`fmi2CoSimulation` or `fmi2ModelExchange`).
    pub fn instantiate_as(
        &self,
        interface: Interface,
        instance_name: &str,
        logging_on: bool,
        log_sink: LogSink,
    ) -> Result<Instance, Error> {
        let library = self.library_for(interface)?;
        Instance::instantiate(
            library,
            InstantiateArgs {
                instance_name,
                fmu_type: match interface {
                    Interface::CoSimulation => FMI2_CO_SIMULATION,
                    Interface::ModelExchange => FMI2_MODEL_EXCHANGE,
                },
                guid: &self.model_description.guid,
                resource_location: &self.resource_uri,
                visible: false,
                logging_on,
                log_sink,
            },
        )
    }

    /// `fmi3InstantiateCoSimulation` or `fmi3InstantiateModelExchange` of an FMI 3.0 FMU
    /// for `interface`, with the instantiation token and `<unpacked>/resources/` as the
    /// resource path (as fmpy passes it); an FMI 2.0 FMU is [`Error::OtherFmiVersion`].
    pub fn instantiate3(
        &self,
        interface: Interface,
        instance_name: &str,
        logging_on: bool,
        log_sink: LogSink,
    ) -> Result<fmi3::Instance, Error> {
        let library = self.library3_for(interface)?;
        let Some(flat) = self.flat() else {
            return Err(self.other_version(FmiVersion::Fmi3));
        };
        let mut resource_path = self.root.join("resources").display().to_string();
        resource_path.push('/');
        fmi3::Instance::instantiate(
            library,
            fmi3::InstantiateArgs {
                instance_name,
                interface,
                instantiation_token: &flat.fmi3.instantiation_token,
                resource_path: &resource_path,
                logging_on,
                log_sink,
                flat: Arc::clone(flat),
            },
        )
    }
}

/// [`only`] for FMI 3.0.
fn only3(interface: Interface) -> fmi3::Capabilities {
    fmi3::Capabilities {
        co_simulation: interface == Interface::CoSimulation,
        model_exchange: interface == Interface::ModelExchange,
        ..fmi3::Capabilities::default()
    }
}

/// The capabilities that name only `interface`'s functions.
fn only(interface: Interface) -> Capabilities {
    Capabilities {
        co_simulation: interface == Interface::CoSimulation,
        model_exchange: interface == Interface::ModelExchange,
        ..Capabilities::default()
    }
}

/// Loads `binaries/<platform>/<identifier>` of the FMU unpacked in `root` for `interface`:
/// the functions the description declares for that binary are required, except those of
/// the other interface when the binary serves both, which are resolved where present and
/// refused only when that interface is asked for ([`Fmu::library_for`]).
fn load_binary(
    source: &Path,
    root: &Path,
    model_description: &ModelDescription,
    identifier: &str,
    interface: Interface,
    guard: &Option<Arc<dyn std::any::Any + Send + Sync>>,
) -> Result<Arc<Library>, Error> {
    let label = source.join("modelDescription.xml");
    // The identifier becomes a file name: anything but a C identifier (the standard's
    // requirement) could point outside the FMU, e.g. "../../x".
    if !model_description::is_c_identifier(identifier) {
        return Err(Error::InvalidModelIdentifier {
            file: label,
            identifier: identifier.to_owned(),
        });
    }
    let relative = format!(
        "binaries/{}/{identifier}{LIBRARY_SUFFIX}",
        platform_folder(FmiVersion::Fmi2)
    );
    let binary = root.join(&relative);
    if !binary.is_file() {
        return Err(Error::MissingBinary {
            location: source.to_path_buf(),
            expected: relative,
        });
    }
    let declared = Capabilities::of(model_description, identifier);
    let mut required = declared;
    match interface {
        Interface::CoSimulation => required.model_exchange = false,
        Interface::ModelExchange => {
            required.co_simulation = false;
            required.interpolate_inputs = false;
            required.output_derivatives = false;
        }
    }
    Library::load_lenient(&binary, &required, &declared, guard.clone())
}

/// [`load_binary`] for FMI 3.0: `binaries/<FMI 3.0 platform>/<identifier>`.
fn load_binary3(
    source: &Path,
    root: &Path,
    model_description: &md3::ModelDescription,
    identifier: &str,
    interface: Interface,
    guard: &Option<Arc<dyn std::any::Any + Send + Sync>>,
) -> Result<Arc<fmi3::Library>, Error> {
    let label = source.join("modelDescription.xml");
    if !model_description::is_c_identifier(identifier) {
        return Err(Error::InvalidModelIdentifier {
            file: label,
            identifier: identifier.to_owned(),
        });
    }
    let relative = format!(
        "binaries/{}/{identifier}{LIBRARY_SUFFIX}",
        platform_folder(FmiVersion::Fmi3)
    );
    let binary = root.join(&relative);
    if !binary.is_file() {
        return Err(Error::MissingBinary {
            location: source.to_path_buf(),
            expected: relative,
        });
    }
    let declared = fmi3::Capabilities::of(model_description, identifier);
    let mut required = declared;
    match interface {
        Interface::CoSimulation => required.model_exchange = false,
        Interface::ModelExchange => required.co_simulation = false,
    }
    fmi3::Library::load(&binary, &required, &declared, guard.clone())
}

/// Reads the `fmiVersion` attribute of the root element, if the file gets that far as
/// XML; `None` leaves the diagnosis to the full parser.
fn peek_fmi_version(path: &Path) -> Option<String> {
    let file = std::fs::File::open(path).ok()?;
    let mut reader = quick_xml::Reader::from_reader(std::io::BufReader::new(file));
    let mut buffer = Vec::new();
    loop {
        match reader.read_event_into(&mut buffer).ok()? {
            quick_xml::events::Event::Start(e) | quick_xml::events::Event::Empty(e) => {
                if e.local_name().as_ref() != b"fmiModelDescription" {
                    return None;
                }
                let attribute = e.try_get_attribute("fmiVersion").ok()??;
                return attribute.unescape_value().ok().map(|v| v.into_owned());
            }
            quick_xml::events::Event::Eof => return None,
            _ => buffer.clear(),
        }
    }
}

/// A `file://` URI (RFC 3986, empty authority) for an absolute path, with every byte
/// outside the unreserved set and `/` percent-encoded, so spaces, `%`, `#` or non-ASCII
/// names reach the FMU intact.
pub fn file_uri(path: &Path) -> String {
    let mut uri = String::from("file://");
    for &byte in path.as_os_str().as_bytes() {
        if byte.is_ascii_alphanumeric() || matches!(byte, b'-' | b'.' | b'_' | b'~' | b'/') {
            uri.push(char::from(byte));
        } else {
            uri.push_str(&format!("%{byte:02X}"));
        }
    }
    uri
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uris_are_percent_encoded() {
        assert_eq!(
            file_uri(Path::new("/tmp/a b/%x/ü/resources")),
            "file:///tmp/a%20b/%25x/%C3%BC/resources"
        );
        assert_eq!(file_uri(Path::new("/x-y_z.~")), "file:///x-y_z.~");
    }
}
