//! An FMI 3.0 model description seen as FMI 2.0 scalars: how FMI 3.0 FMUs sit behind the
//! version-neutral component interface.
//!
//! The rest of `cosim` (systems, connections, parameter bindings, the master's plan, the
//! CSV columns, sweeps) works with [`model_description::ModelDescription`], FMI 2.0's shape:
//! scalar variables of four base types. [`flatten`] turns an FMI 3.0 description into that
//! shape: one scalar per array element, named as FMI 2.0 names array elements
//! (`q[1]`, `q[2]`, ..., `A[1,2]`: [`fmi3::ModelDescription::element_names`]), with
//! synthetic value references (the element's position in the flat list), and the types
//! mapped: `Float64` and `Float32` are Real, `Int8` .. `UInt64` Integer, `Boolean`, `String`
//! and `Enumeration` themselves. `<ModelStructure>`'s outputs, derivatives and initial
//! unknowns are lifted to elements (an element depends on every element of each variable
//! its array depends on), and each element of a state derivative array is the derivative of
//! the same element of the state array. [`Element`] maps every synthetic value reference
//! back to the FMI 3.0 variable, the element and the type, so that the binding
//! ([`crate::fmi3::Instance`]) gathers and scatters whole arrays in its get and set calls.
//! CSV columns are then `instance.q[1]` for both versions, and everything above the binding
//! is unchanged.
//!
//! Not mapped: `Binary` and `Clock` variables (FMI 2.0 has no such type; the binding reads
//! and writes Binary values by their FMI 3.0 value reference), and values of 64-bit or
//! unsigned 32-bit integers outside the range of FMI 2.0's Integer (`i32`): a start value
//! outside it is left out of the scalar, and a get or set of such a value is an error naming
//! the variable.

use model_description::{self as md2, fmi3};

use crate::fmi3::Instance;

/// The most scalars one FMU may have here (a hostile `<Dimension start>` cannot exhaust
/// memory).
pub const MAX_ELEMENTS: usize = 1 << 22;

/// Where one synthetic scalar lives in the FMI 3.0 FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Element {
    /// The FMI 3.0 value reference of the variable.
    pub value_reference: u32,
    /// The element's position in the variable's row-major order (0 for a scalar).
    pub index: usize,
    /// The number of elements of the variable (1 for a scalar).
    pub count: usize,
    /// The variable's FMI 3.0 type.
    pub ty: fmi3::VariableType,
}

/// The scalars of an FMI 3.0 FMU: the FMI 2.0-shaped description and, indexed by synthetic
/// value reference, where each scalar lives.
#[derive(Debug, Clone)]
pub struct Flat {
    /// The FMI 2.0-shaped description (`fmi_version` stays `3.0`, `guid` is the
    /// instantiation token).
    pub description: md2::ModelDescription,
    /// Synthetic value reference `i` is `elements[i]`.
    pub elements: Vec<Element>,
    /// The FMI 3.0 description it was made from (with the start values of the structural
    /// parameters that were given values: [`flatten_sized`]).
    pub fmi3: fmi3::ModelDescription,
    /// The structural parameters given values ([`flatten_sized`]), as (synthetic value
    /// reference, value), in the order given: the binding sets them right after
    /// instantiation (and after a reset), before anything else, so the FMU's arrays have
    /// the sizes of this view. Empty: every structural parameter at its start value.
    pub structural: Vec<(u32, i32)>,
}

impl Flat {
    /// The element behind synthetic value reference `vr`.
    pub fn element(&self, vr: u32) -> Option<&Element> {
        self.elements.get(vr as usize)
    }

    /// The name of the FMI 3.0 variable with value reference `vr`, for messages.
    pub fn variable_name(&self, vr: u32) -> &str {
        self.fmi3
            .variable_by_vr(vr)
            .map_or("(unknown variable)", |v| v.name.as_str())
    }
}

fn narrow<T: TryInto<i32> + Copy>(v: Option<T>) -> Option<i32> {
    v.and_then(|x| x.try_into().ok())
}

fn integer_kind<T: TryInto<i32> + Copy>(
    v: &fmi3::IntegerVariable<T>,
    declared_type: Option<String>,
    start: Option<T>,
) -> md2::VariableKind {
    md2::VariableKind::Integer(md2::IntegerVariable {
        declared_type,
        quantity: v.quantity.clone(),
        min: narrow(v.min),
        max: narrow(v.max),
        start: narrow(start),
    })
}

fn real_kind<T: Into<f64> + Copy>(
    v: &fmi3::FloatVariable<T>,
    declared_type: Option<String>,
    start: Option<T>,
) -> md2::VariableKind {
    md2::VariableKind::Real(md2::RealVariable {
        declared_type,
        quantity: v.quantity.clone(),
        unit: v.unit.clone(),
        display_unit: v.display_unit.clone(),
        relative_quantity: v.relative_quantity,
        min: v.min.map(Into::into),
        max: v.max.map(Into::into),
        nominal: v.nominal.map(Into::into),
        unbounded: v.unbounded,
        start: start.map(Into::into),
        derivative: None,
        reinit: v.reinit,
    })
}

/// The start value of element `i` of `count`, where the list gives one (all or a single
/// value for every element).
fn start_of<T: Clone>(start: &[T], count: usize, i: usize) -> Option<T> {
    match start {
        [one] => Some(one.clone()),
        all if all.len() == count => all.get(i).cloned(),
        _ => None,
    }
}

/// The FMI 2.0-shaped kind of element `i` of `v` (`None`: Binary and Clock, not mapped).
fn kind_of(v: &fmi3::Variable, count: usize, i: usize) -> Option<md2::VariableKind> {
    use fmi3::VariableKind as K;
    let dt = v.declared_type.clone();
    Some(match &v.kind {
        K::Float64(f) => real_kind(f, dt, start_of(&f.start, count, i)),
        K::Float32(f) => real_kind(f, dt, start_of(&f.start, count, i)),
        K::Int8(x) => integer_kind(x, dt, start_of(&x.start, count, i)),
        K::UInt8(x) => integer_kind(x, dt, start_of(&x.start, count, i)),
        K::Int16(x) => integer_kind(x, dt, start_of(&x.start, count, i)),
        K::UInt16(x) => integer_kind(x, dt, start_of(&x.start, count, i)),
        K::Int32(x) => integer_kind(x, dt, start_of(&x.start, count, i)),
        K::UInt32(x) => integer_kind(x, dt, start_of(&x.start, count, i)),
        K::Int64(x) => integer_kind(x, dt, start_of(&x.start, count, i)),
        K::UInt64(x) => integer_kind(x, dt, start_of(&x.start, count, i)),
        K::Boolean(b) => md2::VariableKind::Boolean(md2::BooleanVariable {
            declared_type: dt,
            start: start_of(&b.start, count, i),
        }),
        K::String(s) => md2::VariableKind::String(md2::StringVariable {
            declared_type: dt,
            start: start_of(&s.start, count, i),
        }),
        K::Enumeration(e) => md2::VariableKind::Enumeration(md2::EnumerationVariable {
            declared_type: dt.unwrap_or_default(),
            quantity: e.quantity.clone(),
            min: narrow(e.min),
            max: narrow(e.max),
            start: narrow(start_of(&e.start, count, i)),
        }),
        K::Binary(_) | K::Clock(_) => return None,
    })
}

fn causality(c: fmi3::Causality) -> md2::Causality {
    match c {
        fmi3::Causality::Parameter | fmi3::Causality::StructuralParameter => {
            md2::Causality::Parameter
        }
        fmi3::Causality::CalculatedParameter => md2::Causality::CalculatedParameter,
        fmi3::Causality::Input => md2::Causality::Input,
        fmi3::Causality::Output => md2::Causality::Output,
        fmi3::Causality::Local => md2::Causality::Local,
        fmi3::Causality::Independent => md2::Causality::Independent,
    }
}

fn dependency_kind(k: fmi3::DependencyKind) -> md2::DependencyKind {
    match k {
        fmi3::DependencyKind::Constant => md2::DependencyKind::Constant,
        fmi3::DependencyKind::Fixed => md2::DependencyKind::Fixed,
        fmi3::DependencyKind::Tunable => md2::DependencyKind::Tunable,
        fmi3::DependencyKind::Discrete => md2::DependencyKind::Discrete,
        fmi3::DependencyKind::Dependent | fmi3::DependencyKind::Independent => {
            md2::DependencyKind::Dependent
        }
    }
}

fn type_kind(k: &fmi3::TypeKind) -> Option<md2::TypeKind> {
    use fmi3::TypeKind as T;
    fn real<F: Into<f64> + Copy>(t: &fmi3::FloatType<F>) -> md2::TypeKind {
        md2::TypeKind::Real(md2::RealType {
            quantity: t.quantity.clone(),
            unit: t.unit.clone(),
            display_unit: t.display_unit.clone(),
            relative_quantity: t.relative_quantity,
            min: t.min.map(Into::into),
            max: t.max.map(Into::into),
            nominal: t.nominal.map(Into::into),
            unbounded: t.unbounded,
        })
    }
    fn int<I: TryInto<i32> + Copy>(t: &fmi3::IntegerType<I>) -> md2::TypeKind {
        md2::TypeKind::Integer(md2::IntegerType {
            quantity: t.quantity.clone(),
            min: narrow(t.min),
            max: narrow(t.max),
        })
    }
    Some(match k {
        T::Float64(t) => real(t),
        T::Float32(t) => real(t),
        T::Int8(t) => int(t),
        T::UInt8(t) => int(t),
        T::Int16(t) => int(t),
        T::UInt16(t) => int(t),
        T::Int32(t) => int(t),
        T::UInt32(t) => int(t),
        T::Int64(t) => int(t),
        T::UInt64(t) => int(t),
        T::Boolean => md2::TypeKind::Boolean,
        T::String => md2::TypeKind::String,
        T::Enumeration(e) => md2::TypeKind::Enumeration(md2::EnumerationType {
            quantity: e.quantity.clone(),
            items: e
                .items
                .iter()
                .filter_map(|item| {
                    Some(md2::Item {
                        name: item.name.clone(),
                        value: i32::try_from(item.value).ok()?,
                        description: item.description.clone(),
                    })
                })
                .collect(),
        }),
        T::Binary(_) | T::Clock(_) => return None,
    })
}

/// The FMI 2.0-shaped description of `md` and the elements behind its scalars. Errors (an
/// array whose size cannot be resolved, more than [`MAX_ELEMENTS`] scalars, a
/// `<ModelStructure>` entry naming no variable) are messages naming the variable.
pub fn flatten(md: &fmi3::ModelDescription) -> Result<Flat, String> {
    let mut variables = Vec::new();
    let mut elements: Vec<Element> = Vec::new();
    // FMI 3.0 value reference -> (first scalar's 0-based index, count).
    let mut first = std::collections::HashMap::new();
    for v in &md.model_variables {
        let ty = v.kind.variable_type();
        if matches!(ty, fmi3::VariableType::Binary | fmi3::VariableType::Clock) {
            continue;
        }
        let count = md.element_count(v).map_err(|e| e.message)?;
        if elements.len().saturating_add(count) > MAX_ELEMENTS {
            return Err(format!(
                "variable \"{}\" brings the number of scalars above {MAX_ELEMENTS}",
                v.name
            ));
        }
        let names = md.element_names(v).map_err(|e| e.message)?;
        first.insert(v.value_reference, (elements.len(), count));
        for (i, name) in names.into_iter().enumerate() {
            let Some(kind) = kind_of(v, count, i) else {
                continue;
            };
            variables.push(md2::ScalarVariable {
                name,
                value_reference: elements.len() as u32,
                description: v.description.clone(),
                causality: causality(v.causality),
                variability: v.effective_variability(),
                initial: v.initial,
                can_handle_multiple_set_per_time_instant: v
                    .can_handle_multiple_set_per_time_instant,
                kind,
            });
            elements.push(Element {
                value_reference: v.value_reference,
                index: i,
                count,
                ty,
            });
        }
    }
    // `derivative`: FMI 3.0 names the state variable by value reference, FMI 2.0 the state
    // scalar by 1-based index; element i of a derivative array is that of element i.
    for v in &md.model_variables {
        let Some(state) = v.kind.derivative() else {
            continue;
        };
        let (Some(&(start, count)), Some(&(state_start, state_count))) =
            (first.get(&v.value_reference), first.get(&state))
        else {
            return Err(format!(
                "variable \"{}\" is the derivative of value reference {state}, which is no variable",
                v.name
            ));
        };
        if count != state_count {
            return Err(format!(
                "variable \"{}\" has {count} elements but the state it is the derivative of has {state_count}",
                v.name
            ));
        }
        for i in 0..count {
            if let md2::VariableKind::Real(r) = &mut variables[start + i].kind {
                r.derivative = Some((state_start + i + 1) as u32);
            }
        }
    }
    // Variables the flat view leaves out (Binary, Clock): the ModelStructure entries of
    // such a variable, and dependencies on one, are dropped, not errors.
    let left_out: std::collections::HashSet<u32> = md
        .model_variables
        .iter()
        .map(|v| v.value_reference)
        .filter(|vr| !first.contains_key(vr))
        .collect();
    let lift = |list: &[fmi3::Unknown], what: &str| -> Result<Vec<md2::Unknown>, String> {
        let mut out = Vec::new();
        for u in list {
            if left_out.contains(&u.value_reference) {
                continue;
            }
            let &(start, count) = first.get(&u.value_reference).ok_or_else(|| {
                format!(
                    "<{what} valueReference=\"{}\"> names no variable",
                    u.value_reference
                )
            })?;
            let mut dependencies = None;
            let mut kinds = None;
            if let Some(deps) = &u.dependencies {
                let mut d = Vec::new();
                let mut k = Vec::new();
                for (j, vr) in deps.iter().enumerate() {
                    if left_out.contains(vr) {
                        continue;
                    }
                    let &(ds, dc) = first.get(vr).ok_or_else(|| {
                        format!(
                            "<{what} valueReference=\"{}\"> depends on value reference {vr}, which is no variable",
                            u.value_reference
                        )
                    })?;
                    d.extend((ds..ds + dc).map(|i| (i + 1) as u32));
                    if let Some(list) = &u.dependencies_kind {
                        let kind = list
                            .get(j)
                            .copied()
                            .map_or(md2::DependencyKind::Dependent, dependency_kind);
                        k.extend(std::iter::repeat_n(kind, dc));
                    }
                }
                dependencies = Some(d);
                kinds = u.dependencies_kind.as_ref().map(|_| k);
            }
            for i in 0..count {
                out.push(md2::Unknown {
                    index: (start + i + 1) as u32,
                    dependencies: dependencies.clone(),
                    dependencies_kind: kinds.clone(),
                });
            }
        }
        Ok(out)
    };
    let ms = &md.model_structure;
    let model_structure = md2::ModelStructure {
        outputs: lift(&ms.outputs, "Output")?,
        derivatives: lift(
            &ms.continuous_state_derivatives,
            "ContinuousStateDerivative",
        )?,
        initial_unknowns: lift(&ms.initial_unknowns, "InitialUnknown")?,
    };
    let mut indicators = 0usize;
    for u in &ms.event_indicators {
        let &(_, count) = first.get(&u.value_reference).ok_or_else(|| {
            format!(
                "<EventIndicator valueReference=\"{}\"> names no variable",
                u.value_reference
            )
        })?;
        indicators += count;
    }
    let description = md2::ModelDescription {
        fmi_version: md.fmi_version.clone(),
        model_name: md.model_name.clone(),
        guid: md.instantiation_token.clone(),
        description: md.description.clone(),
        author: md.author.clone(),
        version: md.version.clone(),
        copyright: md.copyright.clone(),
        license: md.license.clone(),
        generation_tool: md.generation_tool.clone(),
        generation_date_and_time: md.generation_date_and_time.clone(),
        variable_naming_convention: md.variable_naming_convention,
        number_of_event_indicators: Some(indicators as u32),
        model_exchange: md.model_exchange.as_ref().map(|me| md2::ModelExchange {
            model_identifier: me.model_identifier.clone(),
            needs_execution_tool: me.needs_execution_tool,
            completed_integrator_step_not_needed: !me.needs_completed_integrator_step,
            can_be_instantiated_only_once_per_process: me.can_be_instantiated_only_once_per_process,
            can_not_use_memory_management_functions: false,
            can_get_and_set_fmu_state: me.can_get_and_set_fmu_state,
            can_serialize_fmu_state: me.can_serialize_fmu_state,
            // Not bound (fmi3GetDirectionalDerivative is not resolved).
            provides_directional_derivative: false,
        }),
        co_simulation: md.co_simulation.as_ref().map(|cs| md2::CoSimulation {
            model_identifier: cs.model_identifier.clone(),
            needs_execution_tool: cs.needs_execution_tool,
            can_handle_variable_communication_step_size: cs
                .can_handle_variable_communication_step_size,
            // FMI 3.0 has no input derivatives; output derivatives are not bound.
            can_interpolate_inputs: false,
            max_output_derivative_order: 0,
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: cs.can_be_instantiated_only_once_per_process,
            can_not_use_memory_management_functions: false,
            can_get_and_set_fmu_state: cs.can_get_and_set_fmu_state,
            can_serialize_fmu_state: cs.can_serialize_fmu_state,
            provides_directional_derivative: false,
        }),
        unit_definitions: md
            .unit_definitions
            .iter()
            .map(|u| md2::Unit {
                name: u.name.clone(),
                base_unit: u.base_unit.clone(),
                display_units: u
                    .display_units
                    .iter()
                    .filter(|d| !d.inverse)
                    .map(|d| md2::DisplayUnit {
                        name: d.name.clone(),
                        factor: d.factor,
                        offset: d.offset,
                    })
                    .collect(),
            })
            .collect(),
        type_definitions: md
            .type_definitions
            .iter()
            .filter_map(|t| {
                Some(md2::SimpleType {
                    name: t.name.clone(),
                    description: t.description.clone(),
                    kind: type_kind(&t.kind)?,
                })
            })
            .collect(),
        log_categories: md.log_categories.clone(),
        default_experiment: md.default_experiment.clone(),
        model_variables: variables,
        model_structure,
    };
    Ok(Flat {
        description,
        elements,
        fmi3: md.clone(),
        structural: Vec::new(),
    })
}

/// Whether `v` is a structural parameter of an integer type (the kind that sizes arrays).
pub fn is_structural(v: &fmi3::Variable) -> bool {
    v.causality == fmi3::Causality::StructuralParameter && v.kind.integer_start().is_some()
}

/// Sets the start value of the integer variable `kind` to `value` (`false`: not an integer
/// type, or `value` does not fit it).
fn set_integer_start(kind: &mut fmi3::VariableKind, value: u64) -> bool {
    use fmi3::VariableKind as K;
    fn put<T: TryFrom<u64>>(start: &mut Vec<T>, value: u64) -> bool {
        match T::try_from(value) {
            Ok(v) => {
                *start = vec![v];
                true
            }
            Err(_) => false,
        }
    }
    match kind {
        K::Int8(x) => put(&mut x.start, value),
        K::UInt8(x) => put(&mut x.start, value),
        K::Int16(x) => put(&mut x.start, value),
        K::UInt16(x) => put(&mut x.start, value),
        K::Int32(x) => put(&mut x.start, value),
        K::UInt32(x) => put(&mut x.start, value),
        K::Int64(x) => put(&mut x.start, value),
        K::UInt64(x) => put(&mut x.start, value),
        _ => false,
    }
}

/// [`flatten`] with the structural parameters `values` (name, value) in place of their
/// start values: every array whose dimension names one of them has that many elements
/// (FMI 3.0: structural parameters are set before initialisation and size the arrays that
/// name them). The FMU checks the values itself when the binding sets them; here a name
/// that is no integer structural parameter, or a value beyond FMI 2.0's Integer, is an
/// error naming the variable. Empty `values`: [`flatten`] exactly.
pub fn flatten_sized(
    md: &fmi3::ModelDescription,
    values: &[(String, u64)],
) -> Result<Flat, String> {
    if values.is_empty() {
        return flatten(md);
    }
    let mut sized = md.clone();
    for (name, value) in values {
        let v = sized
            .model_variables
            .iter_mut()
            .find(|v| &v.name == name)
            .ok_or_else(|| format!("the FMU has no variable `{name}`"))?;
        if !is_structural(v) {
            return Err(format!(
                "`{name}` is not a structural parameter of an integer type (its causality is {:?})",
                v.causality
            ));
        }
        if i32::try_from(*value).is_err() || !set_integer_start(&mut v.kind, *value) {
            return Err(format!(
                "the structural parameter `{name}` = {value} does not fit its type"
            ));
        }
    }
    let mut flat = flatten(&sized)?;
    for (name, value) in values {
        let vr = flat
            .description
            .model_variables
            .iter()
            .find(|s| &s.name == name)
            .map(|s| s.value_reference)
            .ok_or_else(|| format!("the structural parameter `{name}` has no scalar"))?;
        flat.structural.push((vr, *value as i32));
    }
    Ok(flat)
}

/// Reads into `md` (the FMI 3.0 description `sized` was flattened from) the start values of
/// every array whose size is not that of its start list (an array sized by a structural
/// parameter given another value): `probe` is an instance of `sized`, put into
/// Initialization Mode here, where the FMU gives its values at this size. Float, integer,
/// Enumeration and Boolean variables; a variable the FMU will not give keeps its start.
/// `false`: the FMU could not enter Initialization Mode, `md` is unchanged.
pub(crate) fn read_resized_starts(
    probe: &mut Instance,
    sized: &Flat,
    md: &mut fmi3::ModelDescription,
) -> bool {
    use fmi3::VariableKind as K;
    if probe.setup_experiment(None, 0.0, None).is_err()
        || probe.enter_initialization_mode().is_err()
    {
        return false;
    }
    for v in &mut md.model_variables {
        if v.dimensions.is_empty() {
            continue;
        }
        let Some(vrs) = scalars_of(sized, v.value_reference) else {
            continue;
        };
        let n = vrs.len();
        let stale = |len: usize| len > 1 && len != n;
        macro_rules! floats {
            ($x:expr, $t:ty) => {{
                if stale($x.start.len()) {
                    let mut out = vec![0.0; n];
                    if probe.get_real(&vrs, &mut out).is_ok() {
                        $x.start = out.into_iter().map(|y| y as $t).collect();
                    }
                }
            }};
        }
        macro_rules! ints {
            ($x:expr, $t:ty) => {{
                if stale($x.start.len()) {
                    let mut out = vec![0i32; n];
                    if probe.get_integer(&vrs, &mut out).is_ok() {
                        let conv: Option<Vec<$t>> =
                            out.into_iter().map(|y| <$t>::try_from(y).ok()).collect();
                        if let Some(c) = conv {
                            $x.start = c;
                        }
                    }
                }
            }};
        }
        match &mut v.kind {
            K::Float64(x) => floats!(x, f64),
            K::Float32(x) => floats!(x, f32),
            K::Int8(x) => ints!(x, i8),
            K::UInt8(x) => ints!(x, u8),
            K::Int16(x) => ints!(x, i16),
            K::UInt16(x) => ints!(x, u16),
            K::Int32(x) => ints!(x, i32),
            K::UInt32(x) => ints!(x, u32),
            K::Int64(x) => ints!(x, i64),
            K::UInt64(x) => ints!(x, u64),
            K::Enumeration(x) => ints!(x, i64),
            K::Boolean(x) => {
                if stale(x.start.len()) {
                    let mut out = vec![false; n];
                    if probe.get_boolean(&vrs, &mut out).is_ok() {
                        x.start = out;
                    }
                }
            }
            K::String(_) | K::Binary(_) | K::Clock(_) => {}
        }
    }
    true
}

/// The synthetic value references of the elements of the FMI 3.0 variable `vr`.
fn scalars_of(flat: &Flat, vr: u32) -> Option<Vec<u32>> {
    let first = flat.elements.iter().position(|e| e.value_reference == vr)?;
    let count = flat.elements[first].count;
    Some((first as u32..(first + count) as u32).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="M" instantiationToken="{t}">
  <ModelExchange modelIdentifier="M" needsCompletedIntegratorStep="true"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="x" valueReference="10" causality="output" initial="exact" start="1 2">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="der(x)" valueReference="11" causality="local" derivative="10">
      <Dimension start="2"/>
    </Float64>
    <Float32 name="k" valueReference="5" causality="parameter" variability="tunable" start="0.5"/>
    <UInt16 name="A" valueReference="7" causality="input" variability="discrete" start="9">
      <Dimension start="2"/><Dimension start="2"/>
    </UInt16>
    <Binary name="blob" valueReference="8" causality="parameter" variability="fixed"/>
    <Float64 name="z" valueReference="12" causality="local"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="10" dependencies="7 5" dependenciesKind="discrete dependent"/>
    <ContinuousStateDerivative valueReference="11"/>
    <EventIndicator valueReference="12"/>
  </ModelStructure>
</fmiModelDescription>
"#;

    #[test]
    fn arrays_become_scalars_with_their_structure() {
        let md = fmi3::ModelDescription::from_xml(XML).expect("parse");
        let flat = flatten(&md).expect("flatten");
        let d = &flat.description;
        let names: Vec<&str> = d.model_variables.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "time",
                "x[1]",
                "x[2]",
                "der(x)[1]",
                "der(x)[2]",
                "k",
                "A[1,1]",
                "A[1,2]",
                "A[2,1]",
                "A[2,2]",
                "z"
            ],
            "Binary is left out, matrices row-major"
        );
        assert_eq!(d.guid, "{t}");
        assert_eq!(d.fmi_version, "3.0");
        // Synthetic value references and where each scalar lives.
        let a12 = d.variable("A[1,2]").expect("A[1,2]");
        let e = flat.element(a12.value_reference).expect("its element");
        assert_eq!(
            (e.value_reference, e.index, e.count, e.ty),
            (7, 1, 4, fmi3::VariableType::UInt16)
        );
        // Start values per element; a single start is every element's.
        let start = |n: &str| match &d.variable(n).expect(n).kind {
            md2::VariableKind::Real(r) => r.start.map(|x| x.to_string()),
            md2::VariableKind::Integer(i) => i.start.map(|x| x.to_string()),
            _ => None,
        };
        assert_eq!(start("x[2]").as_deref(), Some("2"));
        assert_eq!(start("A[2,2]").as_deref(), Some("9"));
        assert_eq!(start("k").as_deref(), Some("0.5"));
        // derivative: element i of der(x) is that of x[i] (1-based scalar indices).
        let der2 = d.variable("der(x)[2]").expect("der(x)[2]");
        match &der2.kind {
            md2::VariableKind::Real(r) => assert_eq!(r.derivative, Some(3)),
            other => panic!("{other:?}"),
        }
        // Outputs lifted to elements, each depending on every element of its dependencies.
        let ms = &d.model_structure;
        assert_eq!(
            ms.outputs.iter().map(|u| u.index).collect::<Vec<_>>(),
            [2, 3]
        );
        assert_eq!(ms.outputs[0].dependencies, Some(vec![7, 8, 9, 10, 6]));
        assert_eq!(
            ms.outputs[0].dependencies_kind,
            Some(vec![
                md2::DependencyKind::Discrete,
                md2::DependencyKind::Discrete,
                md2::DependencyKind::Discrete,
                md2::DependencyKind::Discrete,
                md2::DependencyKind::Dependent
            ])
        );
        assert_eq!(
            ms.derivatives.iter().map(|u| u.index).collect::<Vec<_>>(),
            [4, 5]
        );
        assert_eq!(d.number_of_event_indicators, Some(1));
        let me = d.model_exchange.as_ref().expect("<ModelExchange>");
        assert!(!me.completed_integrator_step_not_needed);
        assert_eq!(
            d.variable("k").expect("k").variability,
            md2::Variability::Tunable
        );
    }

    /// The Reference FMU Feedthrough lists a Binary output in ModelStructure: the flat view
    /// leaves the variable out, so its entry and dependencies on it are dropped.
    #[test]
    fn structure_entries_of_left_out_variables_are_dropped() {
        let xml = XML.replace(
            r#"<Output valueReference="10" dependencies="7 5" dependenciesKind="discrete dependent"/>"#,
            r#"<Output valueReference="10" dependencies="8 5" dependenciesKind="discrete dependent"/>
    <Output valueReference="8"/>"#,
        );
        let md = fmi3::ModelDescription::from_xml(&xml).expect("parse");
        let flat = flatten(&md).expect("flatten");
        let ms = &flat.description.model_structure;
        assert_eq!(
            ms.outputs.iter().map(|u| u.index).collect::<Vec<_>>(),
            [2, 3]
        );
        assert_eq!(ms.outputs[0].dependencies, Some(vec![6]));
    }

    #[test]
    fn a_structure_entry_naming_no_variable_is_an_error() {
        let xml = XML.replace(
            r#"<EventIndicator valueReference="12"/>"#,
            r#"<EventIndicator valueReference="99"/>"#,
        );
        let md = fmi3::ModelDescription::from_xml(&xml).expect("parse");
        let message = flatten(&md).expect_err("refused");
        assert!(message.contains("valueReference=\"99\""), "{message}");
    }
}
