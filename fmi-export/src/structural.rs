//! FMI 3.0 structural parameters: one FMU whose array variables have `n` elements, `n` chosen
//! by the importer before initialisation.
//!
//! A model crate that is generic over its size (`const N`) and declares several sizes (one
//! [`Model`] type each, every variable declared once for all of them) lists those sizes in
//! [`structural!`](crate::structural): the macro makes an enum over the sizes that is itself a
//! [`Model`] (every call dispatched to the size in use) whose [`Model::info`] is the FMU's
//! identity (its modelIdentifier and instantiation token) and FMI 3.0 layout: the variables
//! and value references of the default size. The structural parameters are UInt64 variables
//! at [`STRUCTURAL_VR`], [`STRUCTURAL_VR`] + 1, ...: the first is `n`, each other one is
//! `n + offset` (a chain of `n` pendulums has `n − 1` springs, and FMI 3.0 sizes an array only
//! by a structural parameter or a constant, never by an expression), so the importer sets `n`
//! only and the others follow.
//!
//! What the layer does with it ([`crate::instance`]): `fmi3SetUInt64(n)` in Instantiated or
//! Configuration Mode switches the instance to the model of that size (every other variable
//! back to its start value for that size; a size not declared is refused, naming the sizes);
//! FMI 3.0 value references of arrays are those of the layout and are mapped onto the table of
//! the size in use, so a get/set of an array takes `n` elements; FMU states carry their size;
//! fmi3Reset returns to the default size. The FMI 3.0 description
//! ([`structural_description`]) declares the structural parameters and sizes every array
//! whose length follows one of them with `<Dimension valueReference=…/>`.

use crate::instance::TIME_VR;
use crate::model::Model;
use model_description::fmi3;

/// The value reference of the first structural parameter (`n`); the others follow it. Outside
/// every table (as `time`'s [`TIME_VR`]), so no variable's value reference moves.
pub const STRUCTURAL_VR: u32 = TIME_VR + 1;

/// One structural parameter: UInt64, causality structuralParameter, variability fixed.
#[derive(Debug)]
pub struct StructuralParam {
    pub name: &'static str,
    pub description: &'static str,
    /// The parameter's value is `n + offset` (0 for `n` itself, the first parameter).
    pub offset: i64,
}

/// The structural parameters of a model and the sizes it declares.
#[derive(Debug)]
pub struct Structure {
    /// The first is `n` (offset 0).
    pub params: &'static [StructuralParam],
    /// The default `n` (the start value of `n`).
    pub default: usize,
    /// The declared sizes, ascending.
    pub sizes: &'static [usize],
}

impl Structure {
    /// The value of parameter `k` at size `n`.
    pub fn value(&self, k: usize, n: usize) -> u64 {
        (n as i64 + self.params[k].offset) as u64
    }

    /// Parameter `k`'s value as a formula of `n`: `n`, `n - 1`, `n + 2`.
    pub fn formula(&self, k: usize) -> String {
        let n = self.params[0].name;
        match self.params[k].offset {
            0 => n.to_string(),
            o if o < 0 => format!("{n} - {}", -o),
            o => format!("{n} + {o}"),
        }
    }

    /// The declared sizes for messages: `2..=10`, or `2, 3, 6`.
    pub fn sizes_text(&self) -> String {
        let s = self.sizes;
        let contiguous = s.windows(2).all(|w| w[1] == w[0] + 1);
        match (s.first(), s.last()) {
            (Some(a), Some(b)) if contiguous && s.len() > 2 => format!("{a}..={b}"),
            _ => s
                .iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", "),
        }
    }

    /// The value reference of parameter `k`.
    pub fn vr(k: usize) -> u32 {
        STRUCTURAL_VR + k as u32
    }

    /// The parameter index of value reference `vr`, if it is one.
    pub fn param_of(&self, vr: u32) -> Option<usize> {
        vr.checked_sub(STRUCTURAL_VR)
            .map(|k| k as usize)
            .filter(|&k| k < self.params.len())
    }

    /// The text the identity's description ends with (so the GUID depends on it too).
    pub fn describe(&self) -> String {
        let others: Vec<String> = (1..self.params.len())
            .map(|k| format!("{} = {}", self.params[k].name, self.formula(k)))
            .collect();
        format!(
            " FMI 3.0: structural parameter {} (sizes {}, default {}){}{}; every per-{} array has {} elements.",
            self.params[0].name,
            self.sizes_text(),
            self.default,
            if others.is_empty() { "" } else { ", " },
            others.join(", "),
            self.params[0].name,
            self.params[0].name,
        )
    }
}

/// The FMI 3.0 description of a model with structural parameters: [`Model::info`]'s (the
/// default size's variables and value references) with the structural parameters after
/// `time` and each array whose length is a structural parameter's value at every declared
/// size sized by it (`<Dimension valueReference=…/>`); an array of the same length at every
/// size keeps its fixed dimension.
///
/// # Panics
/// When the sizes do not declare the same variables in the same order, or an array's length
/// follows no structural parameter: a bug of the model crate, found by its tests.
pub fn structural_description<M: Model>() -> fmi3::ModelDescription {
    let s = M::structure().expect("a model with structural parameters");
    let layout = M::info();
    let mut md = layout.model_description_fmi3();
    let tables: Vec<_> = s
        .sizes
        .iter()
        .map(|&n| {
            let m = M::with_size(n).expect("a declared size");
            (n, m.table())
        })
        .collect();
    let heads = layout.heads();
    for &(n, t) in &tables {
        let names = |i: &crate::table::ModelInfo| -> Vec<String> {
            i.heads()
                .iter()
                .map(|&vr| i.variables[vr].base_name().to_string())
                .collect()
        };
        assert_eq!(
            names(layout),
            names(t),
            "size {n} declares other variables than the default size"
        );
    }
    for (k, &vr) in heads.iter().enumerate() {
        let base = layout.variables[vr].base_name().to_string();
        let Some(var) = md.model_variables.iter_mut().find(|v| v.name == base) else {
            continue;
        };
        if layout.variables[vr].array.is_none() {
            continue;
        }
        let lens: Vec<(usize, usize)> = tables
            .iter()
            .map(|&(n, t)| {
                let first = t.heads()[k];
                (n, t.variables[first].array.as_ref().map_or(1, |a| a.len))
            })
            .collect();
        if lens.iter().all(|&(_, len)| len == lens[0].1) {
            continue;
        }
        let p = (0..s.params.len())
            .find(|&p| lens.iter().all(|&(n, len)| s.value(p, n) == len as u64))
            .unwrap_or_else(|| {
                panic!(
                    "array {base}: its lengths {lens:?} (n, length) follow no structural parameter"
                )
            });
        var.dimensions = vec![fmi3::Dimension::Variable(Structure::vr(p))];
    }
    let params = (0..s.params.len()).map(|k| {
        let p = &s.params[k];
        let mut v = fmi3::Variable::new(
            p.name,
            Structure::vr(k),
            fmi3::Causality::StructuralParameter,
            fmi3::VariableKind::UInt64(fmi3::IntegerVariable {
                min: Some(s.value(k, s.sizes[0])),
                max: Some(s.value(k, *s.sizes.last().expect("a size"))),
                start: vec![s.value(k, s.default)],
                ..Default::default()
            }),
        );
        v.description = Some(if k == 0 {
            format!("{} (sizes {})", p.description, s.sizes_text())
        } else {
            format!(
                "{} (= {}: set {} only)",
                p.description,
                s.formula(k),
                s.params[0].name
            )
        });
        v.variability = Some(crate::table::Variability::Fixed);
        v
    });
    // After `time`, the first variable: importers set variables in description order, so n
    // is set before anything else (setting n resets the others to their start values).
    let rest = md.model_variables.split_off(1);
    md.model_variables.extend(params);
    md.model_variables.extend(rest);
    md
}

/// An enum over the declared sizes of a model family that is one [`Model`] with FMI 3.0
/// structural parameters (see the [module documentation](crate::structural)).
///
/// ```ignore
/// fmi_export::structural! {
///     /// The chain for any declared n.
///     pub enum PendulumChain = "PendulumChain";
///     description = "n inverted pendulums in a row";
///     params = ["n": "Number of pendulums" = n + 0, "n_s": "Number of springs" = n - 1];
///     default = 3;
///     sizes = { 2 => N2(PendulumChainN2), 3 => N3(PendulumChainN3) }
/// }
/// ```
#[macro_export]
macro_rules! structural {
    (
        $(#[$doc:meta])*
        pub enum $name:ident = $id:literal;
        description = $description:expr;
        params = [$($pname:literal : $pdesc:literal = n $op:tt $off:literal),+ $(,)?];
        default = $default:literal;
        sizes = { $($n:literal => $variant:ident($ty:ty)),+ $(,)? }
    ) => {
        $(#[$doc])*
        #[derive(Clone)]
        pub enum $name {
            $(#[doc = concat!("n = ", stringify!($n))] $variant($ty)),+
        }

        impl $crate::State for $name {
            fn save(&self, out: &mut Vec<f64>) {
                out.push(<Self as $crate::Model>::size(self) as f64);
                match self { $($name::$variant(m) => $crate::State::save(m, out)),+ }
            }
            fn load(&mut self, data: &mut &[f64]) -> Result<(), String> {
                let (&first, rest) = data
                    .split_first()
                    .ok_or_else(|| "model state is too short".to_string())?;
                let s = <Self as $crate::Model>::structure().expect("structural");
                let sized = (first.fract() == 0.0 && first >= 0.0)
                    .then(|| <Self as $crate::Model>::with_size(first as usize))
                    .flatten();
                let Some(model) = sized else {
                    return Err(format!(
                        "the state's {} = {} is not one of the sizes {}",
                        s.params[0].name,
                        $crate::Num(first),
                        s.sizes_text()
                    ));
                };
                *self = model;
                *data = rest;
                match self { $($name::$variant(m) => $crate::State::load(m, data)),+ }
            }
        }

        impl $crate::Model for $name {
            fn info() -> &'static $crate::ModelInfo {
                static IDENTITY: $crate::unload::Table<$crate::ModelInfo> =
                    $crate::unload::Table::new();
                IDENTITY.get_or_init(|| {
                    let d = <Self as $crate::Model>::new();
                    let t = $crate::Model::table(&d);
                    let s = <Self as $crate::Model>::structure().expect("structural");
                    t.renamed($id, $id, format!("{}{}", $description, s.describe()))
                })
            }
            fn new() -> Self {
                <Self as $crate::Model>::with_size($default).expect("the default size is declared")
            }
            /// The size is the one whose table has as many variables as `values`.
            fn validate(values: &$crate::Values) -> Result<(), String> {
                $(if <$ty as $crate::Model>::info().variables.len() == values.len() {
                    return <$ty as $crate::Model>::validate(values);
                })+
                Err(format!("{} values fit no declared size", values.len()))
            }
            fn initialize(&mut self, values: &$crate::Values, experiment: &$crate::Experiment) {
                match self { $($name::$variant(m) => $crate::Model::initialize(m, values, experiment)),+ }
            }
            fn calculate(&mut self, values: &mut $crate::Values, t: f64) {
                match self { $($name::$variant(m) => $crate::Model::calculate(m, values, t)),+ }
            }
            fn do_step(&mut self, values: &mut $crate::Values, t: f64, h: f64) -> Result<(), String> {
                match self { $($name::$variant(m) => $crate::Model::do_step(m, values, t, h)),+ }
            }
            fn warnings(&self, values: &$crate::Values) -> Vec<String> {
                match self { $($name::$variant(m) => $crate::Model::warnings(m, values)),+ }
            }
            fn validate_state(&self) -> Result<(), String> {
                match self { $($name::$variant(m) => $crate::Model::validate_state(m)),+ }
            }
            fn restored(&mut self, values: &$crate::Values) {
                match self { $($name::$variant(m) => $crate::Model::restored(m, values)),+ }
            }
            fn continuous_states(&self, x: &mut [f64]) {
                match self { $($name::$variant(m) => $crate::Model::continuous_states(m, x)),+ }
            }
            fn set_continuous_states(&mut self, x: &[f64]) {
                match self { $($name::$variant(m) => $crate::Model::set_continuous_states(m, x)),+ }
            }
            fn derivatives(&mut self, values: &$crate::Values, t: f64, dx: &mut [f64]) {
                match self { $($name::$variant(m) => $crate::Model::derivatives(m, values, t, dx)),+ }
            }
            fn calculate_me(&mut self, values: &mut $crate::Values, t: f64) {
                match self { $($name::$variant(m) => $crate::Model::calculate_me(m, values, t)),+ }
            }
            fn update_discrete(&mut self, values: &mut $crate::Values, t: f64) -> Result<Option<f64>, String> {
                match self { $($name::$variant(m) => $crate::Model::update_discrete(m, values, t)),+ }
            }
            fn table(&self) -> &'static $crate::ModelInfo {
                match self { $($name::$variant(m) => $crate::Model::table(m)),+ }
            }
            fn check(&self, values: &$crate::Values) -> Result<(), String> {
                match self { $($name::$variant(m) => $crate::Model::check(m, values)),+ }
            }
            fn structure() -> Option<&'static $crate::structural::Structure> {
                static S: $crate::structural::Structure = $crate::structural::Structure {
                    params: &[$($crate::structural::StructuralParam {
                        name: $pname,
                        description: $pdesc,
                        offset: 0 $op $off,
                    }),+],
                    default: $default,
                    sizes: &[$($n),+],
                };
                Some(&S)
            }
            fn size(&self) -> usize {
                match self { $($name::$variant(_) => $n),+ }
            }
            fn with_size(n: usize) -> Option<Self> {
                match n {
                    $($n => Some($name::$variant(<$ty as $crate::Model>::new())),)+
                    _ => None,
                }
            }
        }
    };
}
