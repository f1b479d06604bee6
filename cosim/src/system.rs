//! The system model: components (loaded FMUs), connections between their variables, and
//! parameter values, checked against the FMUs' model descriptions.
//!
//! A system comes from one of three files ([`System::load`]):
//!
//! - an SSP 1.0 or 2.0 archive `.ssp` (`SystemStructure.ssd` at its root, component sources
//!   relative to the archive root, e.g. `resources/PendulumPlant.fmu`);
//! - a bare `.ssd` file (component sources relative to the `.ssd`'s folder, or absolute,
//!   or `file:` URIs);
//! - a single `.fmu`: a system of one component whose instance name is the FMU's
//!   `modelName`, with no connections.
//!
//! Everything that can be checked before the FMUs run is checked here, so that a mistake in
//! a hand-written `.ssd` is reported with its file, line and the connector at fault rather
//! than as an FMI error half-way through a run: both ends of every connection exist, go
//! from an `output` to an `input`, have the same base type, and no input is driven twice;
//! declared connectors match the FMU's variables; parameter values have the variable's type
//! (and unit, if one is given); enumeration items exist.

use std::collections::HashMap;
use std::path::{Component as PathComponent, Path, PathBuf};

use model_description::{
    BaseType, Causality, Initial, ModelDescription, ScalarVariable, TypeKind, Variability,
    VariableKind,
};

use crate::archive::{self, ExtractedArchive};
use crate::component::{Interface, InterfaceChoice};
use crate::error::Error;
use crate::fmu::Fmu;
use crate::ssp::{self, ParameterBinding, ParameterValue, SystemDescription};

/// A variable of a component: indices into [`System::components`] and into that
/// component's `model_variables`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct VarRef {
    /// The component's index.
    pub component: usize,
    /// The 0-based index into the component's `model_variables`.
    pub variable: usize,
}

/// One component: an instance name and its loaded FMU.
#[derive(Debug)]
pub struct Component {
    /// The instance name (`plant`), the prefix of its CSV columns.
    pub name: String,
    /// Where the FMU came from, as the user would name it (`x.ssp/resources/P.fmu`).
    pub source: PathBuf,
    /// The loaded FMU.
    pub fmu: Fmu,
    /// The SSD's `implementation` of it (`ModelExchange`, `CoSimulation`), which
    /// [`System::interfaces`] follows unless an `--interface INSTANCE=...` names it; `None`:
    /// any.
    pub implementation: Option<Interface>,
}

impl Component {
    /// The model description.
    pub fn model(&self) -> &ModelDescription {
        self.fmu.model_description()
    }
}

/// A connection from an output to an input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Connection {
    /// The output.
    pub start: VarRef,
    /// The input.
    pub end: VarRef,
    /// The line of the `ssd:Connection`, if it came from a file.
    pub line: Option<usize>,
}

/// A typed value to set on a variable. Enumerations are integers (`fmi2SetInteger`).
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// `fmi2SetReal`.
    Real(f64),
    /// `fmi2SetInteger` (also enumerations).
    Integer(i32),
    /// `fmi2SetBoolean`.
    Boolean(bool),
    /// `fmi2SetString`.
    String(String),
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Real(x) => write!(f, "{x}"),
            Value::Integer(i) => write!(f, "{i}"),
            Value::Boolean(b) => write!(f, "{b}"),
            Value::String(s) => write!(f, "{s:?}"),
        }
    }
}

/// A value bound to a variable, with where it came from (for error messages).
#[derive(Debug, Clone, PartialEq)]
pub struct Binding {
    /// The variable.
    pub target: VarRef,
    /// The value.
    pub value: Value,
    /// Where the value came from: `x.ssd:12`, `--set plant.m[1]=2`, `scenario fig2-rise`.
    pub origin: String,
}

/// A value for an FMI 3.0 structural parameter, given when the system is loaded
/// ([`System::load_with`]): it sizes the arrays of the component's scalars before anything
/// is resolved against them (FMI 3.0 sets structural parameters before initialisation).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StructuralValue {
    /// The instance (`plant`).
    pub instance: String,
    /// The structural parameter (`n`).
    pub variable: String,
    /// Its value.
    pub value: u64,
    /// Where the value came from, for messages (`--set plant.n=6`, `x.ssd:12`).
    pub origin: String,
}

/// A loaded, checked system.
#[derive(Debug)]
pub struct System {
    name: String,
    file: PathBuf,
    components: Vec<Component>,
    connections: Vec<Connection>,
    bindings: Vec<Binding>,
    start_time: Option<f64>,
    stop_time: Option<f64>,
    // The extracted .ssp (its FMUs are extracted again, each into its own folder, so this
    // only has to live while loading; kept for the .ssv files and for simplicity).
    _extracted: Option<ExtractedArchive>,
}

/// `file:line` of a parameter value, as bindings name their origin.
fn origin_of(p: &ssp::Parameter) -> String {
    format!("{}:{}", p.file.display(), p.line)
}

/// The value of a parameter bound to a structural parameter: a non-negative integer.
fn structural_value(p: &ssp::Parameter) -> Result<u64, Error> {
    match &p.value {
        ParameterValue::Integer(i) if *i >= 0 => Ok(*i as u64),
        other => Err(system_error(
            &p.file,
            Some(p.line),
            format!(
                "parameter `{}` is a structural parameter and needs a non-negative integer, not {other:?}",
                p.name
            ),
        )),
    }
}

/// The components of an SSP left in it by its extraction, to be read there
/// ([`archive::Selection::LeavingStoredFmus`]).
#[derive(Debug, Clone, Copy)]
struct InPlace<'a> {
    archive: &'a Path,
    /// Relative paths inside `archive`.
    entries: &'a [PathBuf],
}

/// How a component's FMU is opened: an archive file ([`Fmu::open`]), or an archive stored
/// in the SSP, read in place ([`Fmu::open_entry`]).
#[derive(Debug, Clone)]
enum Open {
    File(PathBuf),
    Entry { outer: PathBuf, entry: PathBuf },
}

impl Open {
    fn open(&self) -> Result<Fmu, Error> {
        match self {
            Open::File(path) => Fmu::open(path),
            Open::Entry { outer, entry } => Fmu::open_entry(outer, entry),
        }
    }
}

/// [`Open::open`] of every archive, several at a time (up to the CPUs available, one
/// thread each, started beside this one: [`crate::os::spawn_beside`]): a system's archives
/// are extracted and loaded side by side. The outcomes are in the order of `opens`.
fn open_all(opens: Vec<Open>) -> Vec<Result<Fmu, Error>> {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let threads = std::thread::available_parallelism()
        .map_or(1, usize::from)
        .min(opens.len());
    if threads <= 1 {
        return opens.iter().map(Open::open).collect();
    }
    let n = opens.len();
    let opens = Arc::new(opens);
    let next = Arc::new(AtomicUsize::new(0));
    let work = {
        let (opens, next) = (Arc::clone(&opens), Arc::clone(&next));
        move || {
            let mut done = Vec::new();
            loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(open) = opens.get(i) else {
                    return done;
                };
                done.push((i, open.open()));
            }
        }
    };
    let helpers: Vec<_> = (1..threads)
        .filter_map(|_| {
            crate::os::spawn_beside(
                std::thread::Builder::new().name("cosim-open".to_owned()),
                work.clone(),
            )
            .ok()
        })
        .collect();
    let mut outcomes: Vec<Option<Result<Fmu, Error>>> = (0..n).map(|_| None).collect();
    let mut take = |done: Vec<(usize, Result<Fmu, Error>)>| {
        for (i, outcome) in done {
            outcomes[i] = Some(outcome);
        }
    };
    take(work());
    for helper in helpers {
        match helper.join() {
            Ok(done) => take(done),
            Err(panic) => std::panic::resume_unwind(panic),
        }
    }
    outcomes
        .into_iter()
        .map(|o| o.expect("every archive opened"))
        .collect()
}

fn system_error(file: &Path, line: Option<usize>, message: String) -> Error {
    Error::System {
        file: file.to_path_buf(),
        line,
        message,
    }
}

impl System {
    /// Loads a `.ssp`, `.ssd` or `.fmu` file (chosen by its extension).
    pub fn load(path: impl AsRef<Path>) -> Result<System, Error> {
        Self::load_with(path, &[])
    }

    /// [`System::load`] with values for FMI 3.0 structural parameters (`n`), which take
    /// precedence over the system's own bindings of them: each component's arrays are sized
    /// by them before connectors, connections and parameter values are checked, so the
    /// scalars (`plant.q[1]` .. `plant.q[6]`), the connections of array connectors, the
    /// columns and a Model Exchange component's states follow. Every instance gets the
    /// values before anything else ([`Fmu::set_structural`]); the system's bindings of
    /// structural parameters are applied that way and are not among [`System::bindings`].
    /// A value the FMU refuses is an error naming the instance, the variable and the FMU's
    /// reason. Empty `structural`: [`System::load`].
    pub fn load_with(
        path: impl AsRef<Path>,
        structural: &[StructuralValue],
    ) -> Result<System, Error> {
        let path = path.as_ref();
        if let Err(source) = std::fs::metadata(path) {
            return Err(Error::Io {
                action: "open",
                path: path.to_path_buf(),
                source,
            });
        }
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("fmu") => Self::fmu_with(path, structural),
            Some("ssp") => Self::ssp_with(path, structural),
            Some("ssd") => Self::ssd_with(path, structural),
            _ => Err(system_error(
                path,
                None,
                "expected an FMU (.fmu), an SSP archive (.ssp) or a system structure \
                 description (.ssd)"
                    .to_owned(),
            )),
        }
    }

    /// A system of one FMU, named after its `modelName`.
    pub fn from_fmu(path: impl AsRef<Path>) -> Result<System, Error> {
        Self::fmu_with(path.as_ref(), &[])
    }

    fn fmu_with(path: &Path, structural: &[StructuralValue]) -> Result<System, Error> {
        let mut fmu = Fmu::open(path)?;
        let name = fmu.model_description().model_name.clone();
        Self::size_component(&mut fmu, &name, structural, &[])?;
        let de = fmu.model_description().default_experiment.clone();
        Ok(System {
            name: name.clone(),
            file: path.to_path_buf(),
            components: vec![Component {
                name,
                source: path.to_path_buf(),
                fmu,
                implementation: None,
            }],
            connections: Vec::new(),
            bindings: Vec::new(),
            start_time: de.as_ref().and_then(|d| d.start_time),
            stop_time: de.as_ref().and_then(|d| d.stop_time),
            _extracted: None,
        })
    }

    /// An SSP 1.0 or 2.0 archive: extracted safely, then `SystemStructure.ssd` is read.
    pub fn from_ssp(path: impl AsRef<Path>) -> Result<System, Error> {
        Self::ssp_with(path.as_ref(), &[])
    }

    fn ssp_with(path: &Path, structural: &[StructuralValue]) -> Result<System, Error> {
        // The components' archives, stored in the SSP as fmu-pack writes them, are read
        // there: not copied out before their own extraction.
        let extracted = archive::extract_selected(
            path,
            &archive::ExtractOptions::default(),
            archive::Selection::LeavingStoredFmus,
        )?;
        let root = extracted.path().to_path_buf();
        let ssd = root.join("SystemStructure.ssd");
        let label = path.join("SystemStructure.ssd");
        if !ssd.is_file() {
            return Err(system_error(
                path,
                None,
                "the archive has no SystemStructure.ssd at its root".to_owned(),
            ));
        }
        let description = ssp::read_ssd(&ssd, &label)?;
        let in_place = InPlace {
            archive: path,
            entries: extracted.left_in_archive(),
        };
        let mut system = Self::build(description, &root, Some(in_place), structural)?;
        system.file = path.to_path_buf();
        system._extracted = Some(extracted);
        Ok(system)
    }

    /// A bare `.ssd` file; component sources are relative to its folder.
    pub fn from_ssd(path: impl AsRef<Path>) -> Result<System, Error> {
        Self::ssd_with(path.as_ref(), &[])
    }

    fn ssd_with(path: &Path, structural: &[StructuralValue]) -> Result<System, Error> {
        let description = ssp::read_ssd(path, path)?;
        let base = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        Self::build(description, &base, None, structural)
    }

    /// Sizes the FMU of instance `name` by its structural parameters: the system's bindings
    /// of them (`bound`: name, value, origin), then the values of `structural` for this
    /// instance, a later value for the same parameter replacing an earlier one.
    fn size_component(
        fmu: &mut Fmu,
        name: &str,
        structural: &[StructuralValue],
        bound: &[(String, u64, String)],
    ) -> Result<(), Error> {
        let mut values: Vec<(String, u64, String)> = bound.to_vec();
        for v in structural.iter().filter(|v| v.instance == name) {
            values.retain(|(n, _, _)| *n != v.variable);
            values.push((v.variable.clone(), v.value, v.origin.clone()));
        }
        if values.is_empty() {
            return Ok(());
        }
        let plain: Vec<(String, u64)> = values.iter().map(|(n, v, _)| (n.clone(), *v)).collect();
        fmu.set_structural(&plain).map_err(|message| {
            let given: Vec<String> = values
                .iter()
                .map(|(n, v, origin)| format!("`{n}` = {v} ({origin})"))
                .collect();
            Error::Setting {
                origin: values
                    .iter()
                    .map(|(_, _, o)| o.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
                message: format!(
                    "instance `{name}`, structural parameter {}: {message}",
                    given.join(", ")
                ),
            }
        })
    }

    /// The structural parameters among `assignments` (origin, `instance.variable=value`,
    /// as [`System::setting`] takes them), for [`System::load_with`]; assignments of other
    /// variables are left out (and those that name no variable, for [`System::setting`] to
    /// report). A structural parameter's value must be a non-negative integer.
    pub fn structural_settings<'a>(
        &self,
        assignments: impl IntoIterator<Item = (String, &'a str)>,
    ) -> Result<Vec<StructuralValue>, Error> {
        let mut out = Vec::new();
        for (origin, assignment) in assignments {
            let Some((name, text)) = assignment.split_once('=') else {
                continue;
            };
            let Ok(v) = self.resolve(name.trim()) else {
                continue;
            };
            let component = &self.components[v.component];
            let variable = self.variable(v).name.clone();
            if !component.fmu.is_structural_parameter(&variable) {
                continue;
            }
            let value = text.trim().parse::<u64>().map_err(|_| Error::Setting {
                origin: origin.clone(),
                message: format!(
                    "instance `{}`: the structural parameter `{variable}` needs a non-negative \
                     integer, not `{}`",
                    component.name,
                    text.trim()
                ),
            })?;
            out.push(StructuralValue {
                instance: component.name.clone(),
                variable,
                value,
                origin,
            });
        }
        Ok(out)
    }

    /// Resolves a `source` URI against `base`. Inside an archive the path must stay inside
    /// the extraction folder (the archive layer checked its entries, but an SSD could still
    /// name `/etc/x` or `../../x`).
    fn resolve_source(
        uri: &str,
        base: &Path,
        archive: Option<&Path>,
        file: &Path,
        line: usize,
        what: &str,
    ) -> Result<(PathBuf, PathBuf), Error> {
        let relative = ssp::uri_to_path(uri)
            .map_err(|m| system_error(file, Some(line), format!("{what}: {m}")))?;
        match archive {
            Some(archive_path) => {
                let escapes = relative.components().any(|c| {
                    matches!(
                        c,
                        PathComponent::ParentDir
                            | PathComponent::RootDir
                            | PathComponent::Prefix(_)
                    )
                });
                if escapes {
                    return Err(system_error(
                        file,
                        Some(line),
                        format!(
                            "{what}: source \"{uri}\" points outside the archive; sources in \
                             an .ssp must be relative paths inside it"
                        ),
                    ));
                }
                Ok((base.join(&relative), archive_path.join(&relative)))
            }
            None => {
                let full = base.join(&relative);
                Ok((full.clone(), full))
            }
        }
    }

    fn build(
        d: SystemDescription,
        base: &Path,
        in_place: Option<InPlace<'_>>,
        structural: &[StructuralValue],
    ) -> Result<System, Error> {
        let archive = in_place.map(|p| p.archive);
        let file = d.file.clone();
        // Each component's checks, in order; the archives of those that pass are then
        // opened at the same time (extraction, the modelDescription, the binary), and the
        // outcomes taken in order again: the first error is the one a sequential open
        // would have met.
        let mut names: std::collections::HashSet<&str> = std::collections::HashSet::new();
        let mut checked: Vec<Result<(Open, PathBuf), Error>> = Vec::new();
        for c in &d.components {
            let what = format!("component `{}`", c.name);
            let check = if c.name.is_empty() {
                Err(system_error(
                    &file,
                    Some(c.line),
                    "a component has an empty name".to_owned(),
                ))
            } else if !names.insert(&c.name) {
                Err(system_error(
                    &file,
                    Some(c.line),
                    format!("a second component is named `{}`", c.name),
                ))
            } else {
                Self::resolve_source(&c.source, base, archive, &file, c.line, &what).and_then(
                    |(path, label)| {
                        let left = in_place.and_then(|p| {
                            let relative = path.strip_prefix(base).ok()?;
                            p.entries
                                .iter()
                                .any(|e| e == relative)
                                .then(|| Open::Entry {
                                    outer: p.archive.to_path_buf(),
                                    entry: relative.to_path_buf(),
                                })
                        });
                        if let Some(open) = left {
                            Ok((open, label))
                        } else if path.is_file() {
                            Ok((Open::File(path), label))
                        } else {
                            Err(system_error(
                                &file,
                                Some(c.line),
                                format!("{what}: its source {} does not exist", label.display()),
                            ))
                        }
                    },
                )
            };
            let failed = check.is_err();
            checked.push(check);
            if failed {
                // Nothing after the first failure is opened.
                break;
            }
        }
        let opens: Vec<Open> = checked
            .iter()
            .filter_map(|c| c.as_ref().ok().map(|(open, _)| open.clone()))
            .collect();
        let mut opened = open_all(opens).into_iter();
        let mut components: Vec<Component> = Vec::new();
        for (c, check) in d.components.iter().zip(checked) {
            let (_, label) = check?;
            let what = format!("component `{}`", c.name);
            let fmu = opened
                .next()
                .expect("one outcome per archive opened")
                .map_err(|e| {
                    system_error(
                        &file,
                        Some(c.line),
                        format!("{what} ({}): {e}", label.display()),
                    )
                })?;
            if let Some(interface) = c.implementation
                && !fmu.offers(interface)
            {
                return Err(system_error(
                    &file,
                    Some(c.line),
                    format!(
                        "{what} has implementation=\"{}\" but {} does not offer it",
                        match interface {
                            Interface::CoSimulation => "CoSimulation",
                            Interface::ModelExchange => "ModelExchange",
                        },
                        label.display()
                    ),
                ));
            }
            components.push(Component {
                name: c.name.clone(),
                source: label,
                fmu,
                implementation: c.implementation,
            });
        }
        let mut system = System {
            name: d.name.clone(),
            file: file.clone(),
            components,
            connections: Vec::new(),
            bindings: Vec::new(),
            start_time: d.start_time,
            stop_time: d.stop_time,
            _extracted: None,
        };
        // Structural parameters first (FMI 3.0: set before initialisation; they size the
        // arrays every later check resolves against): the system's bindings of them, then
        // the caller's values.
        let mut bound: Vec<Vec<(String, u64, String)>> = vec![Vec::new(); system.components.len()];
        for (ci, c) in d.components.iter().enumerate() {
            for b in &c.bindings {
                for (full, p) in system.binding_parameters(b, base, archive, Some(ci))? {
                    if system.components[ci].fmu.is_structural_parameter(&full) {
                        bound[ci].push((full, structural_value(&p)?, origin_of(&p)));
                    }
                }
            }
        }
        for b in &d.bindings {
            for (full, p) in system.binding_parameters(b, base, archive, None)? {
                if let Some((ci, var)) = system.structural_target(&full) {
                    bound[ci].push((var, structural_value(&p)?, origin_of(&p)));
                }
            }
        }
        for (ci, bound) in bound.iter().enumerate() {
            let c = &mut system.components[ci];
            Self::size_component(&mut c.fmu, &c.name, structural, bound)?;
        }
        // Declared connectors must be the FMU's variables, of the same kind and type; an
        // array connector (SSP 2.0) an FMI 3.0 array of that shape, each element so.
        for (ci, c) in d.components.iter().enumerate() {
            for k in &c.connectors {
                let at = |m: String| system_error(&file, Some(k.line), m);
                let elements = system
                    .connector_variables(ci, &k.name)
                    .map_err(|m| at(format!("connector `{}`: {m}", k.name)))?;
                system
                    .check_connector_shape(ci, k)
                    .map_err(|m| at(format!("connector `{}.{}`: {m}", c.name, k.name)))?;
                for v in elements {
                    let var = system.variable(v);
                    let kind_ok = match k.kind.as_str() {
                        "input" => var.causality == Causality::Input,
                        "output" => var.causality == Causality::Output,
                        "parameter" => var.causality == Causality::Parameter,
                        "calculatedParameter" => var.causality == Causality::CalculatedParameter,
                        _ => true,
                    };
                    if !kind_ok {
                        return Err(at(format!(
                            "connector `{}.{}` has kind=\"{}\" but the FMU declares causality \
                             \"{}\"",
                            c.name, var.name, k.kind, var.causality
                        )));
                    }
                    if let Some(t) = &k.type_name
                        && !system.connector_type_matches(v, t)
                    {
                        return Err(at(format!(
                            "connector `{}.{}` is declared {t} but the FMU variable is {}",
                            c.name,
                            k.name,
                            system.fmu_type_name(v)
                        )));
                    }
                }
            }
        }
        system.connections = Self::check_connections(&system, &d)?;
        // Parameter values: component bindings in component order, then system bindings.
        for (ci, c) in d.components.iter().enumerate() {
            for b in &c.bindings {
                let params = system.binding_parameters(b, base, archive, Some(ci))?;
                for (full, p) in params {
                    if system.components[ci].fmu.is_structural_parameter(&full) {
                        continue; // applied when the FMU was sized, above
                    }
                    let target = system.variable_named(ci, &full).map_err(|m| {
                        system_error(&p.file, Some(p.line), format!("parameter `{full}`: {m}"))
                    })?;
                    let origin = format!("{}:{}", p.file.display(), p.line);
                    let value = system.convert(target, &p.value, &origin)?;
                    system.bindings.push(Binding {
                        target,
                        value,
                        origin,
                    });
                }
            }
        }
        for b in &d.bindings {
            for (full, p) in system.binding_parameters(b, base, archive, None)? {
                if system.structural_target(&full).is_some() {
                    continue; // applied when the FMU was sized, above
                }
                let origin = format!("{}:{}", p.file.display(), p.line);
                let target = system.resolve(&full).map_err(|m| {
                    system_error(
                        &p.file,
                        Some(p.line),
                        format!(
                            "parameter `{full}` of a system-level binding (names there are \
                             instance.variable): {m}"
                        ),
                    )
                })?;
                let value = system.convert(target, &p.value, &origin)?;
                system.bindings.push(Binding {
                    target,
                    value,
                    origin,
                });
            }
        }
        Ok(system)
    }

    /// The component and variable of `instance.variable` when it is a structural parameter.
    fn structural_target(&self, qualified: &str) -> Option<(usize, String)> {
        let v = self.resolve(qualified).ok()?;
        let name = self.variable(v).name.clone();
        self.components[v.component]
            .fmu
            .is_structural_parameter(&name)
            .then_some((v.component, name))
    }

    fn binding_parameters(
        &self,
        b: &ParameterBinding,
        base: &Path,
        archive: Option<&Path>,
        component: Option<usize>,
    ) -> Result<Vec<(String, ssp::Parameter)>, Error> {
        let mut params = b.parameters.clone();
        if let Some(source) = &b.source {
            let (path, label) = match (b.source_base_component, component) {
                (true, Some(ci)) => {
                    let c = &self.components[ci];
                    Self::resolve_source(
                        source,
                        c.fmu.unpacked_dir(),
                        Some(&c.source),
                        &self.file,
                        b.line,
                        "parameter binding",
                    )?
                }
                (true, None) => {
                    return Err(system_error(
                        &self.file,
                        Some(b.line),
                        "sourceBase=\"component\" on a system-level binding".to_owned(),
                    ));
                }
                (false, _) => Self::resolve_source(
                    source,
                    base,
                    archive,
                    &self.file,
                    b.line,
                    "parameter binding",
                )?,
            };
            if !path.is_file() {
                return Err(system_error(
                    &self.file,
                    Some(b.line),
                    format!("parameter binding: {} does not exist", label.display()),
                ));
            }
            params.extend(ssp::read_ssv(&path, &label)?);
        }
        let prefix = b.prefix.as_deref().unwrap_or("");
        Ok(params
            .into_iter()
            .map(|p| (format!("{prefix}{}", p.name), p))
            .collect())
    }

    fn check_connections(system: &System, d: &SystemDescription) -> Result<Vec<Connection>, Error> {
        let file = &d.file;
        let mut out: Vec<Connection> = Vec::new();
        let mut driven: HashMap<VarRef, usize> = HashMap::new();
        for c in &d.connections {
            let text = format!(
                "connection {}.{} → {}.{}",
                c.start_element.as_deref().unwrap_or("<system>"),
                c.start_connector,
                c.end_element.as_deref().unwrap_or("<system>"),
                c.end_connector
            );
            let err = |m: String| system_error(file, Some(c.line), format!("{text}: {m}"));
            let (Some(se), Some(ee)) = (&c.start_element, &c.end_element) else {
                return Err(err(
                    "a connection without startElement or endElement ends at a connector of \
                     the system itself, which this master does not support (there is no \
                     enclosing system to feed it): connect component to component"
                        .to_owned(),
                ));
            };
            let sc = system.component_index(se).map_err(&err)?;
            let ec = system.component_index(ee).map_err(&err)?;
            // Scalars, or (SSP 2.0) two FMI 3.0 arrays of as many elements, connected
            // element by element in row-major order.
            let starts = system
                .connector_variables(sc, &c.start_connector)
                .map_err(&err)?;
            let ends = system
                .connector_variables(ec, &c.end_connector)
                .map_err(&err)?;
            if starts.len() != ends.len() {
                return Err(err(format!(
                    "`{se}.{}` has {} element(s) but `{ee}.{}` has {}; connected connectors \
                     must have as many",
                    c.start_connector,
                    starts.len(),
                    c.end_connector,
                    ends.len()
                )));
            }
            for (start, end) in starts.into_iter().zip(ends) {
                let (sv, ev) = (system.variable(start), system.variable(end));
                if sv.causality != Causality::Output {
                    return Err(err(format!(
                        "the start `{se}.{}` has causality \"{}\"; a connection must start at an \
                     output",
                        sv.name, sv.causality
                    )));
                }
                if ev.causality != Causality::Input {
                    return Err(err(format!(
                        "the end `{ee}.{}` has causality \"{}\"; a connection must end at an input",
                        ev.name, ev.causality
                    )));
                }
                if sv.base_type() != ev.base_type() {
                    return Err(err(format!(
                        "`{se}.{}` is {} but `{ee}.{}` is {}; connected variables must have the \
                     same base type",
                        sv.name,
                        sv.kind.type_name(),
                        ev.name,
                        ev.kind.type_name()
                    )));
                }
                if sv.base_type() == BaseType::String {
                    return Err(err(
                        "String connections are not supported (only Real, Integer, Enumeration \
                     and Boolean)"
                            .to_owned(),
                    ));
                }
                if let Some(first) = driven.insert(end, c.line) {
                    return Err(err(format!(
                        "the input `{ee}.{}` is already driven by the connection on line {first}",
                        ev.name
                    )));
                }
                out.push(Connection {
                    start,
                    end,
                    line: Some(c.line),
                });
            }
        }
        Ok(out)
    }

    /// The variables a connector of component `ci` named `name` stands for: the variable
    /// of that name, or, for an FMI 3.0 FMU, the elements of the array of that name
    /// (`q[1]`, `q[2]`, ... in row-major order, as the flat view names them).
    fn connector_variables(&self, ci: usize, name: &str) -> Result<Vec<VarRef>, String> {
        let scalar = self.variable_named(ci, name);
        if scalar.is_ok() {
            return scalar.map(|v| vec![v]);
        }
        let fmu = &self.components[ci].fmu;
        let Some(md3) = fmu.fmi3_model_description() else {
            return scalar.map(|v| vec![v]);
        };
        let Some(array) = md3.variable(name).filter(|v| !v.dimensions.is_empty()) else {
            return scalar.map(|v| vec![v]);
        };
        let names = md3.element_names(array).map_err(|e| e.to_string())?;
        names
            .iter()
            .map(|element| self.variable_named(ci, element))
            .collect()
    }

    /// An SSP 2.0 array connector must name an FMI 3.0 array of its shape (where its sizes
    /// are given), and a scalar connector must not name an array.
    fn check_connector_shape(&self, ci: usize, k: &ssp::Connector) -> Result<(), String> {
        let fmu = &self.components[ci].fmu;
        let array = fmu
            .fmi3_model_description()
            .and_then(|md3| md3.variable(&k.name).map(|v| (md3, v)))
            .filter(|(_, v)| !v.dimensions.is_empty());
        match (array, k.dimensions.is_empty()) {
            (None, true) => Ok(()),
            (None, false) => Err(format!(
                "it has {} <ssc:Dimension>(s), but `{}` is not an FMI 3.0 array variable",
                k.dimensions.len(),
                k.name
            )),
            (Some(_), true) => Err(format!(
                "`{}` is an FMI 3.0 array: an SSP 2.0 array connector with its \
                 <ssc:Dimension>s names it",
                k.name
            )),
            (Some((md3, v)), false) => {
                let shape = md3.resolved_shape(v).map_err(|e| e.to_string())?;
                let agree = shape.len() == k.dimensions.len()
                    && shape
                        .iter()
                        .zip(&k.dimensions)
                        .all(|(&n, d)| d.is_none_or(|d| u64::try_from(n) == Ok(d)));
                if agree {
                    Ok(())
                } else {
                    Err(format!(
                        "its dimensions {:?} are not those of the FMU's array `{}`, {shape:?}",
                        k.dimensions
                            .iter()
                            .map(|d| d.map_or_else(|| "?".to_owned(), |n| n.to_string()))
                            .collect::<Vec<_>>(),
                        k.name
                    ))
                }
            }
        }
    }

    /// The FMU's type of `v`: FMI 3.0's own (`Float32`, `Int16`, ...) for an FMI 3.0 FMU,
    /// else FMI 2.0's (`Real`, `Integer`, ...).
    fn fmu_type_name(&self, v: VarRef) -> String {
        let c = &self.components[v.component];
        let var = self.variable(v);
        match c.fmu.flat().and_then(|f| f.element(var.value_reference)) {
            Some(e) => e.ty.as_str().to_owned(),
            None => var.kind.type_name().to_owned(),
        }
    }

    /// Whether an SSP connector type (`ssc:Real`, ..., SSP 2.0's `ssc:Float64`, ...) is that
    /// of `v`: SSP 1.0's `Real` and `Integer` are any floating-point and integer type; SSP
    /// 2.0's types are FMI 3.0's, and for an FMI 2.0 FMU `Float64` is its Real and `Int32`
    /// its Integer.
    fn connector_type_matches(&self, v: VarRef, ssp_type: &str) -> bool {
        let c = &self.components[v.component];
        let var = self.variable(v);
        match c.fmu.flat().and_then(|f| f.element(var.value_reference)) {
            Some(e) => {
                let ty = e.ty.as_str();
                match ssp_type {
                    "Real" => ty.starts_with("Float"),
                    "Integer" => ty.starts_with("Int") || ty.starts_with("UInt"),
                    other => other == ty,
                }
            }
            None => {
                let base = var.kind.type_name();
                match ssp_type {
                    "Float64" => base == "Real",
                    "Int32" => base == "Integer",
                    other => other == base,
                }
            }
        }
    }

    /// Each component's interface under `choice` (`--interface`), in component order: a
    /// per-instance choice (`plant=me`) first, then the SSD's `implementation`, then
    /// `choice`'s interface for all, then the FMU's default. A per-instance choice naming no
    /// component is [`Error::Setting`] with the closest name, one the FMU does not offer
    /// [`Error::InterfaceNotOffered`]. What
    /// [`Master::new`](crate::master::Master::new) runs, for a front end to check a
    /// choice before any run (a sweep).
    pub fn interfaces(&self, choice: &InterfaceChoice) -> Result<Vec<Interface>, Error> {
        let names: Vec<&str> = self.components.iter().map(|c| &*c.name).collect();
        if let Some((name, closest)) = choice.unknown_instances(&names).first() {
            return Err(Error::Setting {
                origin: format!("interface of `{name}`"),
                message: format!(
                    "the system {} has no component `{name}`{}",
                    self.file().display(),
                    closest.map_or_else(String::new, |c| format!("; did you mean `{c}`?"))
                ),
            });
        }
        self.components
            .iter()
            .map(|c| match c.implementation {
                Some(interface) if !choice.instances.iter().any(|(n, _)| *n == c.name) => {
                    Ok(interface)
                }
                _ => choice.resolve(&c.name, &c.fmu),
            })
            .collect()
    }

    /// The system's name (the SSD's `System name`, or the FMU's `modelName`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The file it was loaded from.
    pub fn file(&self) -> &Path {
        &self.file
    }

    /// The components, in file order (the order they are stepped in).
    pub fn components(&self) -> &[Component] {
        &self.components
    }

    /// The connections.
    pub fn connections(&self) -> &[Connection] {
        &self.connections
    }

    /// The parameter values of the SSD's bindings, in the order they are applied.
    pub fn bindings(&self) -> &[Binding] {
        &self.bindings
    }

    /// `DefaultExperiment startTime` of the SSD (or, for a single FMU, of its model
    /// description).
    pub fn default_start_time(&self) -> Option<f64> {
        self.start_time.or_else(|| {
            self.components.iter().find_map(|c| {
                c.model()
                    .default_experiment
                    .as_ref()
                    .and_then(|d| d.start_time)
            })
        })
    }

    /// `DefaultExperiment stopTime` of the SSD, else of the first component that gives one.
    pub fn default_stop_time(&self) -> Option<f64> {
        self.stop_time.or_else(|| {
            self.components.iter().find_map(|c| {
                c.model()
                    .default_experiment
                    .as_ref()
                    .and_then(|d| d.stop_time)
            })
        })
    }

    /// `DefaultExperiment stepSize` of the first component that gives one (SSP 1.0's
    /// DefaultExperiment has no step size).
    pub fn default_step_size(&self) -> Option<f64> {
        self.components.iter().find_map(|c| {
            c.model()
                .default_experiment
                .as_ref()
                .and_then(|d| d.step_size)
        })
    }

    /// The model variable a reference points at.
    pub fn variable(&self, v: VarRef) -> &ScalarVariable {
        &self.components[v.component].model().model_variables[v.variable]
    }

    /// `instance.variable`.
    pub fn variable_name(&self, v: VarRef) -> String {
        format!(
            "{}.{}",
            self.components[v.component].name,
            self.variable(v).name
        )
    }

    /// The index of the component with this instance name, or a message naming it and
    /// suggesting close names.
    pub fn component_index(&self, name: &str) -> Result<usize, String> {
        self.components
            .iter()
            .position(|c| c.name == name)
            .ok_or_else(|| {
                let names: Vec<&str> = self.components.iter().map(|c| c.name.as_str()).collect();
                format!(
                    "the system has no instance `{name}`{}; its instances are: {}",
                    did_you_mean(name, names.iter().copied()),
                    names.join(", ")
                )
            })
    }

    /// The variable of component `ci` with this name, or a message with suggestions.
    pub fn variable_named(&self, ci: usize, name: &str) -> Result<VarRef, String> {
        let c = &self.components[ci];
        let vars = &c.model().model_variables;
        match vars.iter().position(|v| v.name == name) {
            Some(variable) => Ok(VarRef {
                component: ci,
                variable,
            }),
            None => Err(format!(
                "instance `{}` ({}) has no variable `{name}`{}",
                c.name,
                c.model().model_name,
                did_you_mean(name, vars.iter().map(|v| v.name.as_str()))
            )),
        }
    }

    /// Resolves `instance.variable`. Instance names may themselves contain dots (a model
    /// name like `Modelica.Blocks.X`), so the longest instance name that prefixes the text
    /// followed by a dot wins.
    pub fn resolve(&self, qualified: &str) -> Result<VarRef, String> {
        let best = self
            .components
            .iter()
            .enumerate()
            .filter(|(_, c)| {
                qualified.len() > c.name.len() + 1
                    && qualified.starts_with(c.name.as_str())
                    && qualified.as_bytes()[c.name.len()] == b'.'
            })
            .max_by_key(|(_, c)| c.name.len());
        match best {
            Some((ci, c)) => self.variable_named(ci, &qualified[c.name.len() + 1..]),
            None => match qualified.split_once('.') {
                // No instance prefixed the text: either the instance is unknown, or the
                // variable part is empty (`plant.`).
                Some((instance, rest)) => match self.component_index(instance) {
                    Ok(ci) => self.variable_named(ci, rest),
                    Err(m) => Err(m),
                },
                None => Err(format!(
                    "`{qualified}` is not of the form instance.variable (instances: {})",
                    self.components
                        .iter()
                        .map(|c| c.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
            },
        }
    }

    /// Checks that a variable may be given a value before initialisation: FMI 2.0 allows
    /// `fmi2Set*` then for non-constant variables with `initial` exact or approx, and for
    /// inputs.
    pub fn check_settable(&self, v: VarRef) -> Result<(), String> {
        let var = self.variable(v);
        let ok = var.variability != Variability::Constant
            && (var.causality == Causality::Input
                || matches!(
                    var.effective_initial(),
                    Some(Initial::Exact | Initial::Approx)
                ));
        if ok {
            Ok(())
        } else {
            Err(format!(
                "`{}` ({} {}, initial={}) cannot be set: FMI 2.0 lets a master set only \
                 inputs and variables with initial exact or approx that are not constant",
                self.variable_name(v),
                var.variability,
                var.causality,
                var.effective_initial().map_or("none", |i| i.as_str())
            ))
        }
    }

    fn enumeration_items(&self, v: VarRef) -> Option<Vec<(String, i32)>> {
        let model = self.components[v.component].model();
        let declared = self.variable(v).kind.declared_type()?;
        match &model.simple_type(declared)?.kind {
            TypeKind::Enumeration(e) => {
                Some(e.items.iter().map(|i| (i.name.clone(), i.value)).collect())
            }
            _ => None,
        }
    }

    /// Parses a value given as text (a setting, a parameter file) for this variable: a number for
    /// Real and Integer, `true`/`false`/`1`/`0` for Boolean, an item name (or its integer
    /// value) for Enumeration, the text itself for String.
    pub fn parse_value(&self, v: VarRef, text: &str) -> Result<Value, String> {
        let var = self.variable(v);
        let name = self.variable_name(v);
        let t = text.trim();
        match &var.kind {
            VariableKind::Real(_) => t
                .parse::<f64>()
                .map(Value::Real)
                .map_err(|_| format!("`{name}` is a Real; `{text}` is not a number")),
            VariableKind::Integer(_) => t
                .parse::<i32>()
                .map(Value::Integer)
                .map_err(|_| format!("`{name}` is an Integer; `{text}` is not an integer")),
            VariableKind::Boolean(_) => match t {
                "true" | "1" => Ok(Value::Boolean(true)),
                "false" | "0" => Ok(Value::Boolean(false)),
                _ => Err(format!(
                    "`{name}` is a Boolean; `{text}` is not true, false, 1 or 0"
                )),
            },
            VariableKind::String(_) => Ok(Value::String(text.to_owned())),
            VariableKind::Enumeration(e) => self.enumeration_value(v, &e.declared_type, t),
        }
    }

    fn enumeration_value(&self, v: VarRef, declared: &str, t: &str) -> Result<Value, String> {
        let name = self.variable_name(v);
        let items = self.enumeration_items(v).ok_or_else(|| {
            format!("`{name}` has declared type `{declared}`, which is not an enumeration type")
        })?;
        if let Some((_, value)) = items.iter().find(|(n, _)| n == t) {
            return Ok(Value::Integer(*value));
        }
        if let Ok(i) = t.parse::<i32>()
            && items.iter().any(|(_, value)| *value == i)
        {
            return Ok(Value::Integer(i));
        }
        Err(format!(
            "`{name}` is an enumeration of type {declared} with the items {}; `{t}` is none \
             of them",
            items
                .iter()
                .map(|(n, value)| format!("{n} ({value})"))
                .collect::<Vec<_>>()
                .join(", ")
        ))
    }

    fn convert(&self, v: VarRef, p: &ParameterValue, origin: &str) -> Result<Value, Error> {
        let fail = |message: String| Error::Setting {
            origin: origin.to_owned(),
            message,
        };
        self.check_settable(v).map_err(fail)?;
        let var = self.variable(v);
        let name = self.variable_name(v);
        let mismatch = |given: &str| {
            fail(format!(
                "`{name}` is {}; the parameter set gives an {given} value",
                var.kind.type_name()
            ))
        };
        match (p, &var.kind) {
            (ParameterValue::Real { value, unit }, VariableKind::Real(r)) => {
                let own = r.unit.clone().or_else(|| {
                    let t = self.components[v.component]
                        .model()
                        .simple_type(r.declared_type.as_deref()?)?;
                    match &t.kind {
                        TypeKind::Real(rt) => rt.unit.clone(),
                        _ => None,
                    }
                });
                if let (Some(given), Some(own)) = (unit, own)
                    && *given != own
                {
                    return Err(fail(format!(
                        "`{name}` is in {own} but the value is given in {given}; unit \
                         conversion is not supported"
                    )));
                }
                Ok(Value::Real(*value))
            }
            (ParameterValue::Real { .. }, _) => Err(mismatch("ssv:Real")),
            (ParameterValue::Integer(i), VariableKind::Integer(_)) => Ok(Value::Integer(*i)),
            (ParameterValue::Integer(i), VariableKind::Enumeration(e)) => self
                .enumeration_value(v, &e.declared_type, &i.to_string())
                .map_err(fail),
            (ParameterValue::Integer(_), _) => Err(mismatch("ssv:Integer")),
            (ParameterValue::Boolean(b), VariableKind::Boolean(_)) => Ok(Value::Boolean(*b)),
            (ParameterValue::Boolean(_), _) => Err(mismatch("ssv:Boolean")),
            (ParameterValue::String(s), VariableKind::String(_)) => Ok(Value::String(s.clone())),
            (ParameterValue::String(_), _) => Err(mismatch("ssv:String")),
            (ParameterValue::Enumeration(item), VariableKind::Enumeration(e)) => self
                .enumeration_value(v, &e.declared_type, item)
                .map_err(fail),
            (ParameterValue::Enumeration(_), _) => Err(mismatch("ssv:Enumeration")),
        }
    }

    /// Reads an SSP parameter set for one instance, `instance=FILE.ssv`: every
    /// `ssv:Parameter` names a variable of that instance, with the same type, unit and
    /// settability checks as an SSD binding. `origin` names the request in errors (e.g. a
    /// command line's `--parameters controller=tuned.ssv`).
    pub fn parameter_file(&self, origin: &str, spec: &str) -> Result<Vec<Binding>, Error> {
        let fail = |message: String| Error::Setting {
            origin: origin.to_owned(),
            message,
        };
        let (instance, file) = spec
            .split_once('=')
            .ok_or_else(|| fail(format!("`{spec}` is not of the form instance=FILE.ssv")))?;
        let ci = self.component_index(instance.trim()).map_err(fail)?;
        let path = Path::new(file.trim());
        if !path.is_file() {
            return Err(fail(format!("{} does not exist", path.display())));
        }
        let mut out = Vec::new();
        for p in ssp::read_ssv(path, path)? {
            let at = format!("{}:{}", p.file.display(), p.line);
            let target = self
                .variable_named(ci, &p.name)
                .map_err(|m| fail(format!("{at}: {m}")))?;
            let value = self.convert(target, &p.value, &at)?;
            out.push(Binding {
                target,
                value,
                origin: at,
            });
        }
        Ok(out)
    }

    /// Resolves a setting `instance.variable=value` given as text. `origin` names where it
    /// came from in errors (`--set ...`, `scenario fig2-rise`).
    pub fn setting(&self, origin: &str, assignment: &str) -> Result<Binding, Error> {
        let fail = |message: String| Error::Setting {
            origin: origin.to_owned(),
            message,
        };
        let (target, text) = assignment.split_once('=').ok_or_else(|| {
            fail(format!(
                "`{assignment}` is not of the form instance.variable=value"
            ))
        })?;
        let target = self.resolve(target.trim()).map_err(fail)?;
        self.check_settable(target).map_err(fail)?;
        let value = self.parse_value(target, text).map_err(fail)?;
        Ok(Binding {
            target,
            value,
            origin: origin.to_owned(),
        })
    }

    /// The default result columns: every input and output of every component (Real,
    /// Integer, Enumeration, Boolean and String), components in system
    /// order, variables in model-description order. Inputs are included because users plot
    /// them (`plant.u[1]` is what the plant actually received over each step).
    pub fn default_columns(&self) -> Vec<VarRef> {
        let mut out = Vec::new();
        for (ci, c) in self.components.iter().enumerate() {
            for (vi, v) in c.model().model_variables.iter().enumerate() {
                if matches!(v.causality, Causality::Input | Causality::Output) {
                    out.push(VarRef {
                        component: ci,
                        variable: vi,
                    });
                }
            }
        }
        out
    }

    /// Resolves a list of `instance.variable` column names (`--columns`).
    pub fn columns(&self, names: &[String]) -> Result<Vec<VarRef>, Error> {
        names
            .iter()
            .map(|n| {
                self.resolve(n.trim()).map_err(|message| Error::Setting {
                    origin: n.clone(),
                    message,
                })
            })
            .collect()
    }
}

/// Levenshtein distance over chars.
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for (i, ca) in a.chars().enumerate() {
        cur[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let cost = usize::from(ca != cb);
            cur[j + 1] = (prev[j] + cost).min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

/// `"; did you mean `a`, `b`?"` for the closest candidates (edit distance within about a
/// third of the name, or names that extend it, like `K_rho` → `K_rho[1]`), or `""`.
pub fn did_you_mean<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> String {
    let limit = (name.chars().count() / 3).max(2);
    let lower = name.to_lowercase();
    let mut scored: Vec<(usize, &str)> = candidates
        .filter_map(|c| {
            let d = distance(&lower, &c.to_lowercase());
            if c.starts_with(name) && c.len() > name.len() {
                Some((0, c))
            } else if d <= limit {
                Some((d, c))
            } else {
                None
            }
        })
        .collect();
    scored.sort();
    scored.dedup_by(|a, b| a.1 == b.1);
    if scored.is_empty() {
        return String::new();
    }
    let list: Vec<String> = scored
        .iter()
        .take(5)
        .map(|(_, c)| format!("`{c}`"))
        .collect();
    format!("; did you mean {}?", list.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggestions() {
        let names = ["K_rho[1]", "K_rho[2]", "K1[1]", "alpha", "law"];
        let s = did_you_mean("K_rho", names.iter().copied());
        assert!(s.contains("`K_rho[1]`") && s.contains("`K_rho[2]`"), "{s}");
        let s = did_you_mean("alpah", names.iter().copied());
        assert!(s.contains("`alpha`"), "{s}");
        assert_eq!(did_you_mean("zzzzzzzz", names.iter().copied()), "");
        assert_eq!(distance("kitten", "sitting"), 3);
    }
}
