//! The variable table: one Rust description of every variable, from which
//! both modelDescription.xml and the runtime get/set dispatch are derived.

use crate::decl::{Check, StartValue};
use model_description as md;
use std::collections::BTreeSet;

pub use md::{Causality, Initial, Variability};

/// The FMI base type of a variable.
#[derive(Clone, Debug, PartialEq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    /// An Enumeration whose items are declared in [`ModelInfo::enumerations`].
    Enumeration(&'static str),
}

/// One scalar variable. Its value reference is its index in the table.
#[derive(Clone, Debug, PartialEq)]
pub struct VarDef {
    pub name: String,
    pub description: String,
    pub ty: VarType,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub start: Option<f64>,
    pub unit: Option<&'static str>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// For outputs: the inputs this output depends on directly
    /// (ModelStructure/Outputs), as value references.
    pub output_deps: Vec<usize>,
    /// For initial unknowns: the knowns (inputs and exact parameters) the
    /// value depends on in Initialization Mode, as value references.
    pub initial_deps: Vec<usize>,
    /// What the layer checks before the model uses the value (parameters and inputs).
    pub check: Check,
    /// For an element of an array (`q[2]`): the array's base name, the element's index
    /// (from 0) and the array's length. FMI 2.0 names each element; FMI 3.0 declares one
    /// variable per array (`q`, `<Dimension start="3"/>`) with the first element's value
    /// reference.
    pub array: Option<ArrayInfo>,
    /// For the derivative of a continuous state: the state's value reference
    /// (modelDescription's `derivative` attribute; Model Exchange).
    pub derivative_of: Option<usize>,
    /// Dependencies by name, resolved into `output_deps` / `initial_deps` by
    /// [`TableBuilder::finish`] (see [`VarDef::depends`]).
    depends_on: Vec<&'static str>,
    initial_depends_on: Vec<&'static str>,
}

impl VarDef {
    /// A variable of type `ty`; variability and initial follow from causality and type
    /// (parameters fixed and exact, Real inputs and outputs continuous, others discrete).
    pub fn new(name: impl Into<String>, ty: VarType, causality: Causality) -> Self {
        let variability = match (&causality, &ty) {
            (Causality::Parameter, _) => Variability::Fixed,
            (Causality::CalculatedParameter, _) => Variability::Fixed,
            (_, VarType::Real) => Variability::Continuous,
            _ => Variability::Discrete,
        };
        let initial = match causality {
            Causality::Parameter => Some(Initial::Exact),
            Causality::CalculatedParameter => Some(Initial::Calculated),
            _ => None,
        };
        VarDef {
            name: name.into(),
            description: String::new(),
            ty,
            causality,
            variability,
            initial,
            start: None,
            unit: None,
            min: None,
            max: None,
            output_deps: Vec::new(),
            initial_deps: Vec::new(),
            check: Check::None,
            array: None,
            derivative_of: None,
            depends_on: Vec::new(),
            initial_depends_on: Vec::new(),
        }
    }

    /// A Real parameter (fixed, initial exact) with its start value.
    pub fn parameter(name: impl Into<String>, start: f64) -> Self {
        VarDef::new(name, VarType::Real, Causality::Parameter).start(start)
    }

    /// A Real input with its start value.
    pub fn input(name: impl Into<String>, start: f64) -> Self {
        VarDef::new(name, VarType::Real, Causality::Input).start(start)
    }

    /// A Real output, calculated by the model.
    pub fn output(name: impl Into<String>) -> Self {
        VarDef::new(name, VarType::Real, Causality::Output)
    }

    /// An Enumeration parameter; `start` is the item's value (1-based).
    pub fn enumeration(name: impl Into<String>, type_name: &'static str, start: i32) -> Self {
        VarDef::new(name, VarType::Enumeration(type_name), Causality::Parameter).start(start as f64)
    }

    /// A Boolean parameter (fixed, initial exact) with its start value.
    pub fn boolean_parameter(name: impl Into<String>, start: bool) -> Self {
        VarDef::new(name, VarType::Boolean, Causality::Parameter).start(f64::from(u8::from(start)))
    }

    pub fn start(mut self, start: impl StartValue) -> Self {
        self.start = Some(start.to_f64());
        self
    }

    /// What the layer checks of the value ([`Check`]).
    pub fn check(mut self, check: Check) -> Self {
        self.check = check;
        self
    }

    /// Finite (refuses NaN and ±inf).
    pub fn finite(self) -> Self {
        self.check(Check::Finite)
    }

    /// Finite and > 0.
    pub fn positive(self) -> Self {
        self.check(Check::Positive)
    }

    /// Finite and ≥ 0.
    pub fn non_negative(self) -> Self {
        self.check(Check::NonNegative)
    }

    /// An Integer variable whose values are the items of Enumeration `type_name`.
    pub fn enumeration_of(mut self, type_name: &'static str) -> Self {
        self.ty = VarType::Enumeration(type_name);
        self
    }

    /// Output dependencies (ModelStructure/Outputs) by name: for element `[i]` of an array, a
    /// name `a` means `a[i]` when the table has it, else the scalar `a`.
    pub fn depends(mut self, names: &'static [&'static str]) -> Self {
        self.depends_on.extend_from_slice(names);
        self
    }

    /// Initial-unknown dependencies (ModelStructure/InitialUnknowns) by name, as [`VarDef::depends`].
    pub fn initial_depends(mut self, names: &'static [&'static str]) -> Self {
        self.initial_depends_on.extend_from_slice(names);
        self
    }

    pub fn unit(mut self, unit: &'static str) -> Self {
        self.unit = Some(unit);
        self
    }

    pub fn describe(mut self, description: impl Into<String>) -> Self {
        self.description = description.into();
        self
    }

    /// Discrete: changes only at events (Model Exchange) and communication points (a
    /// sampled-data output of a controller).
    pub fn discrete(mut self) -> Self {
        self.variability = Variability::Discrete;
        self
    }

    /// The FMI 3.0 name: an array's base name, else the FMI 2.0 name.
    pub fn base_name(&self) -> &str {
        self.array.as_ref().map_or(&self.name, |a| &a.base)
    }

    /// Tunable: may be changed between communication steps.
    pub fn tunable(mut self) -> Self {
        self.variability = Variability::Tunable;
        self
    }

    pub fn min(mut self, min: f64) -> Self {
        self.min = Some(min);
        self
    }

    pub fn max(mut self, max: f64) -> Self {
        self.max = Some(max);
        self
    }

    /// The value the store holds before anything is set.
    pub(crate) fn start_value(&self) -> f64 {
        self.start.unwrap_or(0.0)
    }

    /// Whether fmi2SetXXX may write this variable in the given phase.
    pub(crate) fn settable(&self, phase: SetPhase) -> bool {
        if self.variability == Variability::Constant {
            return false;
        }
        match phase {
            SetPhase::BeforeInit => {
                self.causality == Causality::Input
                    || matches!(self.initial, Some(Initial::Exact | Initial::Approx))
            }
            SetPhase::Step => {
                self.causality == Causality::Input
                    || (self.causality == Causality::Parameter
                        && self.variability == Variability::Tunable)
            }
        }
    }
}

/// Where an array element sits in its array (see [`VarDef::array`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ArrayInfo {
    pub base: String,
    pub index: usize,
    pub len: usize,
}

/// When a value is being set: before the end of initialisation, or between steps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum SetPhase {
    BeforeInit,
    Step,
}

/// Builds a table, handing out value references as variables are added.
#[derive(Default)]
pub struct TableBuilder {
    vars: Vec<VarDef>,
}

impl TableBuilder {
    pub fn new() -> Self {
        TableBuilder::default()
    }

    /// Add one variable; returns its value reference.
    pub fn add(&mut self, var: VarDef) -> usize {
        self.vars.push(var);
        self.vars.len() - 1
    }

    /// Add `base[1]`..`base[N]`, built by `make(i, name)` for i = 0..N.
    pub fn array<const N: usize>(
        &mut self,
        base: &str,
        mut make: impl FnMut(usize, String) -> VarDef,
    ) -> [usize; N] {
        std::array::from_fn(|i| {
            let mut v = make(i, format!("{base}[{}]", i + 1));
            v.array = Some(ArrayInfo {
                base: base.to_string(),
                index: i,
                len: N,
            });
            self.add(v)
        })
    }

    /// Declare that output `output` depends directly on the inputs `inputs`.
    pub fn output_depends(&mut self, output: usize, inputs: &[usize]) {
        self.vars[output].output_deps = inputs.to_vec();
    }

    /// Declare what initial unknown `unknown` depends on in Initialization Mode.
    pub fn initial_depends(&mut self, unknown: usize, knowns: &[usize]) {
        self.vars[unknown].initial_deps = knowns.to_vec();
    }

    /// The table, with the dependencies declared by name resolved.
    ///
    /// # Panics
    /// On a dependency that names no variable: a typo in a model's declaration, which every
    /// model's tests catch (the table is built by the first call of `info()`).
    pub fn finish(mut self) -> Vec<VarDef> {
        let resolve = |vars: &[VarDef], of: &str, dep: &str| -> usize {
            let element = of
                .rfind('[')
                .map(|k| format!("{dep}{}", &of[k..]))
                .and_then(|n| vars.iter().position(|v| v.name == n));
            element
                .or_else(|| vars.iter().position(|v| v.name == dep))
                .unwrap_or_else(|| {
                    panic!("variable {of} depends on {dep}, which is not in the table")
                })
        };
        for k in 0..self.vars.len() {
            let (of, outs, inits) = {
                let v = &self.vars[k];
                (
                    v.name.clone(),
                    v.depends_on.clone(),
                    v.initial_depends_on.clone(),
                )
            };
            let outs: Vec<usize> = outs.iter().map(|d| resolve(&self.vars, &of, d)).collect();
            let inits: Vec<usize> = inits.iter().map(|d| resolve(&self.vars, &of, d)).collect();
            self.vars[k].output_deps.extend(outs);
            self.vars[k].initial_deps.extend(inits);
        }
        self.vars
    }
}

/// Declare a Model Exchange model's continuous states and their derivatives, once per state
/// variable (or array): `(state, derivative, unit)`. A `derivative` that names variables of the
/// table (the plant's `qdot` is `der(q)`) gets their `derivative` attribute; any other name
/// (`"der(qdot)"`) adds local Real variables of that name at the end of the table, with
/// `unit`, so no existing value reference moves. Element `i` of an array state pairs with
/// element `i` of its derivative (`der(qdot[2])` in FMI 2.0 names, array `der(qdot)` in
/// FMI 3.0).
///
/// The continuous state vector `x` (fmi2GetContinuousStates) is the state variables in the
/// order of their value references; a [`crate::ContinuousModel`]'s `x` must use that order,
/// which the conformance check verifies.
///
/// # Panics
/// On a state that names no variable or a derivative whose size differs from its state's:
/// a typo in a model's declaration, caught when the table is first built (every model's tests).
pub fn continuous_states(
    mut table: Vec<VarDef>,
    states: &[(&str, &str, Option<&'static str>)],
) -> Vec<VarDef> {
    let elements = |table: &[VarDef], base: &str| -> Vec<usize> {
        table
            .iter()
            .enumerate()
            .filter(|(_, v)| v.base_name() == base)
            .map(|(vr, _)| vr)
            .collect()
    };
    for &(state, derivative, unit) in states {
        let xs = elements(&table, state);
        assert!(
            !xs.is_empty(),
            "continuous state {state} is not in the table"
        );
        let mut ds = elements(&table, derivative);
        if ds.is_empty() {
            let len = xs.len();
            for (i, &x) in xs.iter().enumerate() {
                let name = match (
                    &table[x].array,
                    derivative
                        .strip_prefix("der(")
                        .and_then(|r| r.strip_suffix(')')),
                ) {
                    (Some(_), Some(inner)) => format!("der({inner}[{}])", i + 1),
                    (Some(_), None) => format!("{derivative}[{}]", i + 1),
                    (None, _) => derivative.to_string(),
                };
                let mut v = VarDef::new(name, VarType::Real, Causality::Local);
                v.initial = Some(Initial::Calculated);
                v.unit = unit;
                v.description = format!("Time derivative of {}", table[x].name);
                if table[x].array.is_some() {
                    v.array = Some(ArrayInfo {
                        base: derivative.to_string(),
                        index: i,
                        len,
                    });
                }
                table.push(v);
                ds.push(table.len() - 1);
            }
        }
        assert_eq!(
            xs.len(),
            ds.len(),
            "continuous state {state} and its derivative {derivative} differ in size"
        );
        for (&x, &d) in xs.iter().zip(&ds) {
            table[d].derivative_of = Some(x);
        }
    }
    table
}

/// An Enumeration type: item values are 1, 2, ... in order.
#[derive(Clone, Debug, PartialEq)]
pub struct EnumDef {
    pub name: &'static str,
    pub description: &'static str,
    /// (item name, description)
    pub items: Vec<(&'static str, &'static str)>,
}

/// Everything a model says about itself.
#[derive(Clone, Debug)]
pub struct ModelInfo {
    pub model_name: &'static str,
    /// The C identifier: the binaries are `binaries/linux64/<model_identifier>.so`,
    /// `binaries/win64/<model_identifier>.dll`.
    pub model_identifier: &'static str,
    pub description: String,
    pub version: &'static str,
    pub variables: Vec<VarDef>,
    pub enumerations: Vec<EnumDef>,
    /// (start, stop, tolerance, step)
    pub default_experiment: Option<(f64, f64, f64, f64)>,
    /// The FMI 2.0 description, built when first asked for (the describe binaries, tests,
    /// FMI 3.0's description), never when the FMU loads.
    description_xml: std::sync::OnceLock<md::ModelDescription>,
    guid: String,
    /// A hash of the GUID: the tag of this model's instance and FMU-state handles.
    tag: u64,
    /// Per value reference, what get/set need to know in one byte ([`Access`]), so the hot
    /// path never walks the table's rows.
    access: Vec<Access>,
    /// The continuous states (Model Exchange), in value-reference order: (state, derivative).
    states: Vec<(usize, usize)>,
    /// `0, 1, ..., n - 1`: slices of it are the element value references of an FMI 3.0
    /// array (its elements are consecutive), so FMI 3.0 calls need no allocation.
    identity: Vec<u32>,
    /// The FMI 3.0 variables in table order: a scalar's value reference, an array's first
    /// element's.
    heads: Vec<usize>,
}

/// What fmi2Get*/fmi2Set* check of one variable, packed: its base type and when it may be
/// set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Access(u8);

impl Access {
    pub const REAL: u8 = 0;
    pub const INTEGER: u8 = 1;
    pub const BOOLEAN: u8 = 2;
    pub const ENUMERATION: u8 = 3;
    const KIND: u8 = 0b11;
    const SET_BEFORE_INIT: u8 = 1 << 2;
    const SET_IN_STEP: u8 = 1 << 3;
    const INPUT: u8 = 1 << 4;
    const FEEDS_OUTPUT: u8 = 1 << 5;
    const DERIVATIVE: u8 = 1 << 6;

    /// `feeds_output`: some output is declared to depend on this input directly.
    fn of(v: &VarDef, feeds_output: bool) -> Access {
        let kind = match v.ty {
            VarType::Real => Self::REAL,
            VarType::Integer => Self::INTEGER,
            VarType::Boolean => Self::BOOLEAN,
            VarType::Enumeration(_) => Self::ENUMERATION,
        };
        let mut bits = kind;
        if v.settable(SetPhase::BeforeInit) {
            bits |= Self::SET_BEFORE_INIT;
        }
        if v.settable(SetPhase::Step) {
            bits |= Self::SET_IN_STEP;
        }
        if v.causality == Causality::Input {
            bits |= Self::INPUT;
        }
        if feeds_output {
            bits |= Self::FEEDS_OUTPUT;
        }
        if v.derivative_of.is_some() && v.causality == Causality::Local {
            bits |= Self::DERIVATIVE;
        }
        Access(bits)
    }

    /// A state derivative that only the right-hand side computes (`der(qdot[1])`): a get
    /// evaluates the derivatives first.
    #[inline]
    pub fn is_derivative(self) -> bool {
        self.0 & Self::DERIVATIVE != 0
    }

    /// An input some output depends on directly (ModelStructure/Outputs): setting it
    /// between steps makes the outputs stale; setting any other input does not.
    #[inline]
    pub fn feeds_output(self) -> bool {
        self.0 & Self::FEEDS_OUTPUT != 0
    }

    /// The base type: [`Access::REAL`], `INTEGER`, `BOOLEAN` or `ENUMERATION`.
    #[inline]
    pub fn kind(self) -> u8 {
        self.0 & Self::KIND
    }

    /// As [`VarDef::settable`].
    #[inline]
    pub fn settable(self, phase: SetPhase) -> bool {
        let bit = match phase {
            SetPhase::BeforeInit => Self::SET_BEFORE_INIT,
            SetPhase::Step => Self::SET_IN_STEP,
        };
        self.0 & bit != 0
    }

    /// Causality input.
    #[inline]
    pub fn is_input(self) -> bool {
        self.0 & Self::INPUT != 0
    }
}

/// The log categories every FMU of this layer offers.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    ("logEvents", "Initialisation, steps and state changes"),
    (
        "logStatusWarning",
        "Warnings, e.g. gains outside the stability certificate",
    ),
    ("logStatusDiscard", "Calls that were discarded"),
    (
        "logStatusError",
        "Errors: illegal calls, bad arguments, refused parameters",
    ),
    ("logStatusFatal", "Fatal errors: internal faults"),
    ("logFmiCall", "Every FMI function call with its arguments"),
];

impl ModelInfo {
    /// Assemble the description and derive the GUID from its content.
    pub fn new(
        model_name: &'static str,
        model_identifier: &'static str,
        description: impl Into<String>,
        version: &'static str,
        variables: Vec<VarDef>,
        enumerations: Vec<EnumDef>,
        default_experiment: Option<(f64, f64, f64, f64)>,
    ) -> Self {
        let mut info = ModelInfo {
            model_name,
            model_identifier,
            description: description.into(),
            version,
            variables,
            enumerations,
            default_experiment,
            description_xml: std::sync::OnceLock::new(),
            guid: String::new(),
            tag: 0,
            access: Vec::new(),
            states: Vec::new(),
            identity: Vec::new(),
            heads: Vec::new(),
        };
        info.heads = (0..info.variables.len())
            .filter(|&vr| {
                info.variables[vr]
                    .array
                    .as_ref()
                    .is_none_or(|a| a.index == 0)
            })
            .collect();
        let mut states: Vec<(usize, usize)> = info
            .variables
            .iter()
            .enumerate()
            .filter_map(|(d, v)| v.derivative_of.map(|x| (x, d)))
            .collect();
        states.sort_unstable();
        info.states = states;
        info.identity = (0..info.variables.len() as u32).collect();
        let guid = info.content_token();
        info.tag = guid.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
            (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
        });
        info.guid = guid;
        let mut feeds = vec![false; info.variables.len()];
        for v in &info.variables {
            for &d in &v.output_deps {
                if let Some(f) = feeds.get_mut(d) {
                    *f = true;
                }
            }
        }
        info.access = info
            .variables
            .iter()
            .zip(feeds)
            .map(|(v, f)| Access::of(v, f))
            .collect();
        info
    }

    /// The tag of this model's handles (an FNV-1a hash of the GUID, computed once).
    pub fn tag(&self) -> u64 {
        self.tag
    }

    /// What get/set check of variable `vr`, if there is one.
    #[inline]
    pub(crate) fn access(&self, vr: u32) -> Option<Access> {
        self.access.get(vr as usize).copied()
    }

    /// The GUID (FMI 3.0: the instantiation token): a hash of everything the table and the
    /// model's identity say, so the same source always builds the same FMU and any change of
    /// the interface gives a new GUID. It is a 128-bit FNV-1a of the table's canonical text,
    /// not a digest of modelDescription.xml, so that loading the FMU writes no XML and
    /// computes no SHA-256 (issue 20); both descriptions carry it.
    pub fn guid(&self) -> &str {
        &self.guid
    }

    /// The GUID of this content (see [`ModelInfo::guid`]).
    fn content_token(&self) -> String {
        use std::fmt::Write as _;
        let mut text = String::with_capacity(64 * self.variables.len());
        let _ = write!(
            text,
            "{}|{}|{}|{}|{:?}|{:?}|{:?}|fmi-export {}|",
            self.model_name,
            self.model_identifier,
            self.description,
            self.version,
            self.enumerations,
            self.default_experiment,
            LOG_CATEGORIES,
            env!("CARGO_PKG_VERSION")
        );
        for v in &self.variables {
            let _ = writeln!(text, "{v:?}");
        }
        // Two FNV-1a 64-bit hashes with different offsets make 128 bits.
        let fnv = |offset: u64| {
            text.bytes().fold(offset, |h, b| {
                (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
            })
        };
        let (a, b) = (fnv(0xcbf2_9ce4_8422_2325), fnv(0x6c62_272e_07bb_0142));
        format!(
            "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
            a >> 32,
            (a >> 16) & 0xffff,
            a & 0xffff,
            b >> 48,
            b & 0xffff_ffff_ffff
        )
    }

    pub fn model_description(&self) -> &md::ModelDescription {
        self.description_xml.get_or_init(|| {
            let mut md = self.build_description();
            md.guid = self.guid.clone();
            md
        })
    }

    /// modelDescription.xml as written into the archive.
    pub fn model_description_xml(&self) -> String {
        self.model_description().to_xml()
    }

    /// The continuous states (Model Exchange) as (state, derivative) value references, in the
    /// order of the continuous state vector.
    pub fn states(&self) -> &[(usize, usize)] {
        &self.states
    }

    /// The number of continuous states.
    pub fn n_states(&self) -> usize {
        self.states.len()
    }

    /// The value references `first..first + len` as a slice (FMI 3.0 array elements).
    #[inline]
    pub(crate) fn elements(&self, first: usize, len: usize) -> &[u32] {
        &self.identity[first..first + len]
    }

    /// The FMI 3.0 variables in table order: a scalar's value reference, an array's first
    /// element's.
    pub fn heads(&self) -> &[usize] {
        &self.heads
    }

    /// The position of FMI 3.0 variable `vr` (a head) among [`ModelInfo::heads`].
    #[inline]
    pub(crate) fn head_index(&self, vr: usize) -> Option<usize> {
        self.heads.binary_search(&vr).ok()
    }

    /// The same variables under another identity (model name, modelIdentifier, description),
    /// with the GUID of that content: the identity of an FMU with structural parameters,
    /// whose FMI 3.0 layout is that of its default size.
    pub fn renamed(
        &self,
        model_name: &'static str,
        model_identifier: &'static str,
        description: impl Into<String>,
    ) -> ModelInfo {
        ModelInfo::new(
            model_name,
            model_identifier,
            description,
            self.version,
            self.variables.clone(),
            self.enumerations.clone(),
            self.default_experiment,
        )
    }

    /// The value reference of a variable by name.
    pub fn vr(&self, name: &str) -> Option<usize> {
        self.variables.iter().position(|v| v.name == name)
    }

    pub(crate) fn enumeration(&self, name: &str) -> Option<&EnumDef> {
        self.enumerations.iter().find(|e| e.name == name)
    }

    fn build_description(&self) -> md::ModelDescription {
        let used_units: BTreeSet<&str> = self.variables.iter().filter_map(|v| v.unit).collect();
        let unit_definitions = used_units
            .iter()
            .map(|u| md::Unit {
                name: (*u).to_string(),
                base_unit: base_unit(u),
                display_units: Vec::new(),
            })
            .collect();
        let type_definitions = self
            .enumerations
            .iter()
            .map(|e| md::SimpleType {
                name: e.name.to_string(),
                description: non_empty(e.description),
                kind: md::TypeKind::Enumeration(md::EnumerationType {
                    quantity: None,
                    items: e
                        .items
                        .iter()
                        .enumerate()
                        .map(|(i, (name, description))| md::Item {
                            name: (*name).to_string(),
                            value: i as i32 + 1,
                            description: non_empty(description),
                        })
                        .collect(),
                }),
            })
            .collect();
        let model_variables = self
            .variables
            .iter()
            .enumerate()
            .map(|(vr, v)| md::ScalarVariable {
                name: v.name.clone(),
                value_reference: vr as u32,
                description: non_empty(&v.description),
                causality: v.causality,
                variability: v.variability,
                initial: v.initial,
                can_handle_multiple_set_per_time_instant: None,
                kind: match &v.ty {
                    VarType::Real => md::VariableKind::Real(md::RealVariable {
                        unit: v.unit.map(str::to_string),
                        min: v.min,
                        max: v.max,
                        start: v.start,
                        derivative: v.derivative_of.map(|x| x as u32 + 1),
                        ..Default::default()
                    }),
                    VarType::Integer => md::VariableKind::Integer(md::IntegerVariable {
                        min: v.min.map(|x| x as i32),
                        max: v.max.map(|x| x as i32),
                        start: v.start.map(|x| x as i32),
                        ..Default::default()
                    }),
                    VarType::Boolean => md::VariableKind::Boolean(md::BooleanVariable {
                        declared_type: None,
                        start: v.start.map(|x| x != 0.0),
                    }),
                    VarType::Enumeration(t) => {
                        md::VariableKind::Enumeration(md::EnumerationVariable {
                            declared_type: (*t).to_string(),
                            quantity: None,
                            min: None,
                            max: None,
                            start: v.start.map(|x| x as i32),
                        })
                    }
                },
            })
            .collect();
        let index = |vr: &usize| *vr as u32 + 1;
        let outputs = self
            .variables
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality == Causality::Output)
            .map(|(vr, v)| md::Unknown {
                index: index(&vr),
                dependencies: Some(v.output_deps.iter().map(index).collect()),
                dependencies_kind: None,
            })
            .collect();
        let initial_unknowns = self
            .variables
            .iter()
            .enumerate()
            .filter(|(_, v)| {
                (v.causality == Causality::Output && !matches!(v.initial, Some(Initial::Exact)))
                    || v.causality == Causality::CalculatedParameter
                    || (v.derivative_of.is_some() && v.causality == Causality::Local)
            })
            .map(|(vr, v)| md::Unknown {
                index: index(&vr),
                // A derivative of the right-hand side depends on everything known.
                dependencies: (v.causality != Causality::Local)
                    .then(|| v.initial_deps.iter().map(index).collect()),
                dependencies_kind: None,
            })
            .collect();
        // ModelStructure/Derivatives: the right-hand side reads every state and input.
        let derivatives = self
            .states
            .iter()
            .map(|&(_, d)| md::Unknown {
                index: index(&d),
                dependencies: None,
                dependencies_kind: None,
            })
            .collect();
        md::ModelDescription {
            fmi_version: "2.0".into(),
            model_name: self.model_name.into(),
            guid: String::new(),
            description: non_empty(&self.description),
            author: Some("rise-fmu developers".into()),
            version: Some(self.version.into()),
            copyright: None,
            license: Some("MIT OR Apache-2.0".into()),
            generation_tool: Some(format!("rise-fmu fmi-export {}", env!("CARGO_PKG_VERSION"))),
            generation_date_and_time: None,
            variable_naming_convention: Some(md::VariableNamingConvention::Structured),
            number_of_event_indicators: Some(0),
            model_exchange: Some(md::ModelExchange {
                model_identifier: self.model_identifier.into(),
                needs_execution_tool: false,
                completed_integrator_step_not_needed: true,
                can_be_instantiated_only_once_per_process: false,
                can_not_use_memory_management_functions: true,
                can_get_and_set_fmu_state: true,
                can_serialize_fmu_state: true,
                provides_directional_derivative: false,
            }),
            co_simulation: Some(md::CoSimulation {
                model_identifier: self.model_identifier.into(),
                needs_execution_tool: false,
                can_handle_variable_communication_step_size: true,
                can_interpolate_inputs: false,
                max_output_derivative_order: 0,
                can_run_asynchronuously: false,
                can_be_instantiated_only_once_per_process: false,
                can_not_use_memory_management_functions: true,
                can_get_and_set_fmu_state: true,
                can_serialize_fmu_state: true,
                provides_directional_derivative: false,
            }),
            unit_definitions,
            type_definitions,
            log_categories: LOG_CATEGORIES
                .iter()
                .map(|(name, description)| md::Category {
                    name: (*name).into(),
                    description: Some((*description).into()),
                })
                .collect(),
            default_experiment: self.default_experiment.map(|(start, stop, tol, step)| {
                md::DefaultExperiment {
                    start_time: Some(start),
                    stop_time: Some(stop),
                    tolerance: Some(tol),
                    step_size: Some(step),
                }
            }),
            model_variables,
            model_structure: md::ModelStructure {
                outputs,
                derivatives,
                initial_unknowns,
            },
        }
    }
}

fn non_empty(s: &str) -> Option<String> {
    (!s.is_empty()).then(|| s.to_string())
}

/// SI base-unit exponents of the units our models use. An unknown unit gets
/// no BaseUnit (allowed by the standard), never a wrong one.
pub(crate) fn base_unit(unit: &str) -> Option<md::BaseUnit> {
    let b = md::BaseUnit::default();
    Some(match unit {
        "s" => md::BaseUnit { s: 1, ..b },
        "1/s" => md::BaseUnit { s: -1, ..b },
        "rad" => md::BaseUnit { rad: 1, ..b },
        "rad/s" => md::BaseUnit { rad: 1, s: -1, ..b },
        "rad/s2" => md::BaseUnit { rad: 1, s: -2, ..b },
        "kg" => md::BaseUnit { kg: 1, ..b },
        "m" => md::BaseUnit { m: 1, ..b },
        "m/s2" => md::BaseUnit { m: 1, s: -2, ..b },
        "N/m" => md::BaseUnit { kg: 1, s: -2, ..b },
        "N.m" => md::BaseUnit {
            kg: 1,
            m: 2,
            s: -2,
            ..b
        },
        "N.m/rad" => md::BaseUnit {
            kg: 1,
            m: 2,
            s: -2,
            rad: -1,
            ..b
        },
        "N.m.s/rad" => md::BaseUnit {
            kg: 1,
            m: 2,
            s: -1,
            rad: -1,
            ..b
        },
        "N.m/(rad.s)" => md::BaseUnit {
            kg: 1,
            m: 2,
            s: -3,
            rad: -1,
            ..b
        },
        "N.m/s" => md::BaseUnit {
            kg: 1,
            m: 2,
            s: -3,
            ..b
        },
        "N.m/s2" => md::BaseUnit {
            kg: 1,
            m: 2,
            s: -4,
            ..b
        },
        "N.m/rad2" => md::BaseUnit {
            kg: 1,
            m: 2,
            s: -2,
            rad: -2,
            ..b
        },
        "kg.m2" => md::BaseUnit { kg: 1, m: 2, ..b },
        "J" => md::BaseUnit {
            kg: 1,
            m: 2,
            s: -2,
            ..b
        },
        _ => return None,
    })
}

#[cfg(test)]
mod guid_tests {
    use super::*;

    fn info(start: f64) -> ModelInfo {
        let mut t = TableBuilder::new();
        t.add(VarDef::parameter("k", start));
        t.add(VarDef::output("y"));
        ModelInfo::new("G", "G", "", "1", t.finish(), Vec::new(), None)
    }

    #[test]
    fn the_guid_is_a_content_hash_of_the_table() {
        let (a, b, c) = (info(1.0), info(1.0), info(2.0));
        assert_eq!(a.guid(), b.guid(), "the same content, the same GUID");
        assert_ne!(a.guid(), c.guid(), "a changed start value changes the GUID");
        let g = a.guid();
        let parts: Vec<usize> = g
            .trim_start_matches('{')
            .trim_end_matches('}')
            .split('-')
            .map(str::len)
            .collect();
        assert_eq!(parts, [8, 4, 4, 4, 12], "{g}");
        assert_eq!(a.model_description().guid, g, "the description carries it");
    }
}
