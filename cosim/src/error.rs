//! The one error type of the loading layer.
//!
//! Every variant carries the file, archive entry, symbol or variable at fault, because a
//! user who feeds the master a broken or hostile FMU must be told *what* is wrong and
//! *where*, not just that "something failed".

use std::fmt;
use std::io;
use std::path::PathBuf;

use crate::fmi2::FmiError;

/// Why an archive entry was refused before anything was extracted.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum EntryProblem {
    /// The entry has an empty name (or one made only of `.` and `/`).
    EmptyName,
    /// The name is absolute (`/x`) or carries a drive letter (`C:x`).
    AbsolutePath,
    /// A `..` component would climb out of the extraction folder.
    ParentDirectory,
    /// Backslashes are not path separators in zip files; an entry that uses them was
    /// written by a broken tool or is trying to confuse a Windows extractor.
    Backslash,
    /// A NUL byte cannot be part of a file name.
    NulByte,
    /// A symbolic link (unix mode `S_IFLNK`) could point anywhere.
    Symlink,
    /// A device, FIFO or socket (the unix file type is given).
    SpecialFile {
        /// The `S_IFMT` bits of the entry's unix mode.
        file_type: u32,
    },
    /// Encrypted entries cannot be read without a password.
    Encrypted,
    /// Two entries extract to the same path.
    Duplicate,
}

impl fmt::Display for EntryProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EntryProblem::EmptyName => f.write_str("the entry name is empty"),
            EntryProblem::AbsolutePath => f.write_str("the entry has an absolute path"),
            EntryProblem::ParentDirectory => {
                f.write_str("the entry has a `..` component that points outside the archive")
            }
            EntryProblem::Backslash => f.write_str("the entry name contains a backslash"),
            EntryProblem::NulByte => f.write_str("the entry name contains a NUL byte"),
            EntryProblem::Symlink => f.write_str("the entry is a symbolic link"),
            EntryProblem::SpecialFile { file_type } => {
                write!(f, "the entry is a special file (unix type {file_type:#o})")
            }
            EntryProblem::Encrypted => f.write_str("the entry is encrypted"),
            EntryProblem::Duplicate => f.write_str("the entry occurs twice"),
        }
    }
}

/// Everything that can go wrong while opening an archive, reading its model description,
/// loading its binary or instantiating it.
#[derive(Debug)]
#[non_exhaustive]
pub enum Error {
    /// An operating-system error on a named path.
    Io {
        /// What we were doing, e.g. "read", "create directory".
        action: &'static str,
        /// The path at fault.
        path: PathBuf,
        /// The underlying error.
        source: io::Error,
    },
    /// The file is not a zip archive at all (or its central directory is unreadable).
    NotAZip {
        /// The archive.
        archive: PathBuf,
        /// What the zip reader said.
        reason: String,
    },
    /// The archive is a zip file but an entry cannot be read (bad CRC, bad deflate data,
    /// unsupported compression method).
    CorruptEntry {
        /// The archive.
        archive: PathBuf,
        /// The entry.
        entry: String,
        /// What the zip reader said.
        reason: String,
    },
    /// An entry was refused by name or type; nothing was extracted.
    UnsafeEntry {
        /// The archive.
        archive: PathBuf,
        /// The entry as written in the archive.
        entry: String,
        /// Why it was refused.
        problem: EntryProblem,
    },
    /// The archive has more entries than the limit allows.
    TooManyEntries {
        /// The archive.
        archive: PathBuf,
        /// How many entries it has.
        count: usize,
        /// The limit.
        limit: usize,
    },
    /// The archive would extract to more bytes than the limit allows (a zip bomb, or just
    /// far too large to be an FMU). `entry` is the one that crossed the limit.
    TooLarge {
        /// The archive.
        archive: PathBuf,
        /// The entry that crossed the limit.
        entry: String,
        /// The limit, in bytes.
        limit: u64,
    },
    /// An entry inflated to more bytes than its header declares: the header lies.
    EntryLargerThanDeclared {
        /// The archive.
        archive: PathBuf,
        /// The entry.
        entry: String,
        /// What the central directory declared.
        declared: u64,
    },
    /// The FMU has no `modelDescription.xml` at its root.
    MissingModelDescription {
        /// The archive or folder.
        location: PathBuf,
    },
    /// `modelDescription.xml` is malformed or invalid.
    ModelDescription {
        /// The file, as `<archive>/modelDescription.xml`.
        file: PathBuf,
        /// The 1-based line, where known.
        line: Option<usize>,
        /// What is wrong.
        message: String,
    },
    /// The model description is for another FMI version than 2.0.
    UnsupportedFmiVersion {
        /// The file.
        file: PathBuf,
        /// The `fmiVersion` attribute found.
        version: String,
    },
    /// A binary or instance of one FMI version was asked of an FMU of the other (e.g.
    /// [`crate::Fmu::library_for`], FMI 2.0's, of an FMI 3.0 FMU).
    OtherFmiVersion {
        /// The model description.
        file: PathBuf,
        /// The FMU's version.
        version: &'static str,
        /// The version asked for.
        asked: &'static str,
    },
    /// The FMU declares neither `<CoSimulation>` nor `<ModelExchange>`.
    NotCoSimulation {
        /// The file.
        file: PathBuf,
    },
    /// The interface asked for (`--interface`) is not one the FMU offers.
    InterfaceNotOffered {
        /// The model description.
        file: PathBuf,
        /// The component it was asked for, when known.
        instance: Option<String>,
        /// The interface asked for.
        interface: crate::component::Interface,
    },
    /// The `modelIdentifier` is not a C identifier, so it cannot name a binary safely.
    InvalidModelIdentifier {
        /// The file.
        file: PathBuf,
        /// The identifier found.
        identifier: String,
    },
    /// The binary for this platform is not in the FMU.
    MissingBinary {
        /// The archive or folder.
        location: PathBuf,
        /// The path expected inside it, e.g. `binaries/linux64/X.so`.
        expected: String,
    },
    /// `dlopen` refused the binary.
    DlOpen {
        /// The shared library.
        library: PathBuf,
        /// `dlerror()`.
        message: String,
    },
    /// The binary lacks an FMI 2.0 function.
    MissingSymbol {
        /// The shared library.
        library: PathBuf,
        /// The first symbol that was not found.
        symbol: &'static str,
    },
    /// An instance name, GUID or path holds a NUL byte and cannot be passed to C.
    InteriorNul {
        /// What the string is.
        what: &'static str,
        /// The string.
        value: String,
    },
    /// `fmi2Instantiate` returned NULL.
    Instantiate {
        /// The shared library.
        library: PathBuf,
        /// The instance name.
        instance: String,
        /// The last error the FMU logged, if any.
        message: Option<String>,
    },
    /// No variable of that name in the model description.
    UnknownVariable {
        /// The model (its `modelName`).
        model: String,
        /// The name asked for.
        name: String,
    },
    /// An FMI call failed.
    Fmi(FmiError),
    /// A system description (`.ssp`, `.ssd` or `.ssv`) is malformed, uses an SSP feature
    /// this master does not run, or is inconsistent with its FMUs.
    System {
        /// The file at fault, as the user knows it (`x.ssp/SystemStructure.ssd`).
        file: PathBuf,
        /// The 1-based line of the element at fault, where known.
        line: Option<usize>,
        /// What is wrong, naming the element, connector or variable.
        message: String,
    },
    /// The connections close a loop of direct feedthrough, so no order of evaluation
    /// gives every input its current value (Gauss–Seidel data flow cannot run it).
    AlgebraicLoop {
        /// The system file.
        file: PathBuf,
        /// The variables around the cycle, `instance.variable`, first one repeated last.
        cycle: Vec<String>,
    },
    /// A parameter setting or a column name cannot be applied.
    Setting {
        /// Where the setting came from, as the caller named it (e.g. `x.ssv:3`, or a
        /// command line's `--set plant.m[1]=2`).
        origin: String,
        /// What is wrong, naming the instance or variable, with suggestions.
        message: String,
    },
    /// The start time, stop time or step size cannot be used.
    Experiment {
        /// What is wrong.
        message: String,
    },
    /// The results could not be written while the run went on (disk full, closed pipe).
    WriteResults {
        /// The system whose results they were.
        system: PathBuf,
        /// The underlying error.
        source: io::Error,
    },
    /// A results CSV file cannot be read.
    Results {
        /// The file.
        file: PathBuf,
        /// The 1-based line at fault, where known.
        line: Option<usize>,
        /// What is wrong.
        message: String,
    },
    /// A sweep spec (or a sweep table) that cannot be used: a TOML error, an unknown key,
    /// variable, distribution or metric, a bad value, or a table written by another spec.
    Sweep {
        /// The spec or table file.
        file: PathBuf,
        /// The line at fault, if known.
        line: Option<usize>,
        /// What is wrong, with suggestions.
        message: String,
    },
    /// The run was stopped at a communication point by its stop flag
    /// ([`crate::master::Master::set_stop_flag`], e.g. on SIGINT): every instance was
    /// terminated, and the rows up to that point have been handed to the results sink.
    Stopped {
        /// The communication point it stopped at.
        time: f64,
    },
    /// An FMI call failed while the system was being initialised or stepped. The results
    /// recorded before the failure have been handed to the results sink.
    Simulation {
        /// The communication point at which the failing call was made; `None` during
        /// set-up and initialisation.
        time: Option<f64>,
        /// The failing call, with the FMU's logged message.
        source: FmiError,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Io {
                action,
                path,
                source,
            } => write!(f, "cannot {action} {}: {source}", path.display()),
            Error::NotAZip { archive, reason } => {
                write!(f, "{} is not a zip archive ({reason})", archive.display())
            }
            Error::CorruptEntry {
                archive,
                entry,
                reason,
            } => write!(
                f,
                "{}: entry `{entry}` cannot be read: {reason}",
                archive.display()
            ),
            Error::UnsafeEntry {
                archive,
                entry,
                problem,
            } => write!(
                f,
                "{}: refusing entry `{entry}`: {problem}",
                archive.display()
            ),
            Error::TooManyEntries {
                archive,
                count,
                limit,
            } => write!(
                f,
                "{}: the archive has {count} entries, more than the limit of {limit}",
                archive.display()
            ),
            Error::TooLarge {
                archive,
                entry,
                limit,
            } => write!(
                f,
                "{}: entry `{entry}` takes the extracted size over the limit of {limit} bytes \
                 (zip bomb?)",
                archive.display()
            ),
            Error::EntryLargerThanDeclared {
                archive,
                entry,
                declared,
            } => write!(
                f,
                "{}: entry `{entry}` inflates to more than the {declared} bytes its header \
                 declares (zip bomb?)",
                archive.display()
            ),
            Error::MissingModelDescription { location } => {
                write!(f, "{} has no modelDescription.xml", location.display())
            }
            Error::ModelDescription {
                file,
                line: Some(line),
                message,
            } => write!(f, "{}:{line}: {message}", file.display()),
            Error::ModelDescription {
                file,
                line: None,
                message,
            } => write!(f, "{}: {message}", file.display()),
            Error::UnsupportedFmiVersion { file, version } => write!(
                f,
                "{}: fmiVersion \"{version}\" is not supported; this master runs FMI 2.0 \
                 and FMI 3.0 FMUs",
                file.display()
            ),
            Error::OtherFmiVersion {
                file,
                version,
                asked,
            } => write!(
                f,
                "{}: the FMU is FMI {version}, and FMI {asked}'s binding was asked for",
                file.display()
            ),
            Error::NotCoSimulation { file } => write!(
                f,
                "{}: the FMU has neither a <CoSimulation> nor a <ModelExchange> element",
                file.display()
            ),
            Error::InterfaceNotOffered {
                file,
                instance,
                interface,
            } => {
                if let Some(instance) = instance {
                    write!(f, "instance `{instance}`: ")?;
                }
                write!(
                    f,
                    "{}: the FMU does not offer {} (it has no <{}> element)",
                    file.display(),
                    interface.long_name(),
                    interface.element()
                )
            }
            Error::InvalidModelIdentifier { file, identifier } => write!(
                f,
                "{}: modelIdentifier \"{identifier}\" is not a valid C identifier",
                file.display()
            ),
            Error::MissingBinary { location, expected } => write!(
                f,
                "{} has no binary for this platform: expected {expected}",
                location.display()
            ),
            Error::DlOpen { library, message } => {
                write!(f, "cannot load {}: {message}", library.display())
            }
            Error::MissingSymbol { library, symbol } => write!(
                f,
                "{} does not export the FMI 2.0 function {symbol}",
                library.display()
            ),
            Error::InteriorNul { what, value } => {
                write!(f, "the {what} {value:?} contains a NUL byte")
            }
            Error::Instantiate {
                library,
                instance,
                message,
            } => {
                write!(
                    f,
                    "fmi2Instantiate of `{instance}` from {} failed",
                    library.display()
                )?;
                match message {
                    Some(m) => write!(f, ": {m}"),
                    None => Ok(()),
                }
            }
            Error::UnknownVariable { model, name } => {
                write!(f, "model {model} has no variable named `{name}`")
            }
            Error::Fmi(e) => e.fmt(f),
            Error::System {
                file,
                line: Some(line),
                message,
            } => write!(f, "{}:{line}: {message}", file.display()),
            Error::System {
                file,
                line: None,
                message,
            } => write!(f, "{}: {message}", file.display()),
            Error::AlgebraicLoop { file, cycle } => write!(
                f,
                "{}: algebraic loop through direct feedthrough: {}; Gauss–Seidel data flow \
                 cannot order it (the Jacobi algorithm breaks it with a one-step delay)",
                file.display(),
                cycle.join(" → ")
            ),
            Error::Setting { origin, message } => write!(f, "{origin}: {message}"),
            Error::Sweep {
                file,
                line: Some(line),
                message,
            } => write!(f, "{}:{line}: {message}", file.display()),
            Error::Sweep {
                file,
                line: None,
                message,
            } => write!(f, "{}: {message}", file.display()),
            Error::Experiment { message } => f.write_str(message),
            Error::WriteResults { system, source } => write!(
                f,
                "cannot write the results of {}: {source}",
                system.display()
            ),
            Error::Results {
                file,
                line: Some(line),
                message,
            } => write!(f, "{}:{line}: {message}", file.display()),
            Error::Results {
                file,
                line: None,
                message,
            } => write!(f, "{}: {message}", file.display()),
            Error::Simulation {
                time: Some(t),
                source,
            } => write!(
                f,
                "simulation failed at t = {}: {source}",
                crate::results::Shortest(*t)
            ),
            Error::Stopped { time } => write!(
                f,
                "the run was stopped at t = {}; every instance was terminated",
                crate::results::Shortest(*time)
            ),
            Error::Simulation { time: None, source } => {
                write!(f, "initialisation failed: {source}")
            }
        }
    }
}

impl std::error::Error for Error {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Error::Io { source, .. } => Some(source),
            Error::WriteResults { source, .. } => Some(source),
            Error::Fmi(e) => Some(e),
            Error::Simulation { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// What kind of failure an [`Error`] is, for a front end to map to its exit codes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// A file, archive, model description, binary or system that cannot be used, or a
    /// setting, column or experiment that does not fit it: nothing was simulated.
    Load,
    /// An FMI call failed during initialisation or a step, or the results could not be
    /// written: the rows recorded before have been kept.
    Simulation,
}

impl Error {
    /// The kind of this error.
    pub fn kind(&self) -> ErrorKind {
        match self {
            Error::Simulation { .. }
            | Error::Fmi(_)
            | Error::WriteResults { .. }
            | Error::Stopped { .. } => ErrorKind::Simulation,
            _ => ErrorKind::Load,
        }
    }
}

impl From<FmiError> for Error {
    fn from(e: FmiError) -> Self {
        Error::Fmi(e)
    }
}
