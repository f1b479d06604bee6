//! One declaration per variable.
//!
//! A model crate declares each group of its variables once, as a Rust struct written inside
//! [`variables!`](crate::variables): every field carries its FMI name, causality, start value
//! (the field's default), unit, bounds, description, validation and dependencies. From that one
//! declaration come
//!
//! - the table rows (hence modelDescription.xml and the get/set dispatch), in field order,
//!   through [`VarGroup::declare`], which hands back the group's value references (`…Vrs`);
//! - typed reading of the variable store into the struct ([`VarGroup::read`]) and writing
//!   back ([`VarGroup::write`]);
//! - the struct's `Default` (the start values), and [`VarGroup::set_by_name`] for tools that
//!   take `name=value` settings in the FMU's own names;
//! - per-variable validation ([`Check`]), run by the layer for every model before its own
//!   cross-checks ([`crate::Model::validate`]).
//!
//! [`model_vars!`](crate::model_vars) assembles a model's groups, in order, into its table
//! and its `vars()` (all value references), built once per load of the binary. Internal state that is
//! not a variable (an integrator, a discrete controller's memory) is declared with
//! [`state!`](crate::state), which gives it [`State`]: FMU-state save/restore without
//! hand-counted offsets.

use crate::model::Values;
use crate::table::{Causality, TableBuilder, VarDef, VarType};

/// A number as messages write it: its shortest round-trip form, in exponent notation
/// (`{:e}`) when plain decimals would be long (below 1e-4 or from 1e6 on), so `1e308` or
/// `5e-324` never become hundreds of digits. `NaN`, `inf` and `-inf` as Rust writes them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num(pub f64);

impl std::fmt::Display for Num {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let x = self.0;
        let a = x.abs();
        if x == 0.0 || !x.is_finite() || (1e-4..1e6).contains(&a) {
            write!(f, "{x}")
        } else {
            write!(f, "{x:e}")
        }
    }
}

/// What the layer checks of one parameter or input before the model uses it, at
/// fmi2ExitInitializationMode, before a value set between steps is accepted, and in an FMU
/// state that fmi2SetFMUstate or fmi2DeSerializeFMUstate restores past initialisation. The
/// refusal names the variable as modelDescription.xml does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Check {
    /// Anything, NaN included (the model checks it itself, if at all).
    None,
    /// Finite.
    Finite,
    /// Finite and > 0.
    Positive,
    /// Finite and ≥ 0.
    NonNegative,
    /// Finite and strictly between the two bounds.
    Open(f64, f64),
    /// Finite and within the two bounds, both included: a physical magnitude whose meaningful
    /// values stay far from the double's subnormals and overflow.
    Range(f64, f64),
    /// Exactly 0, or within the two bounds (both included): a magnitude that may be absent.
    ZeroOrRange(f64, f64),
}

impl Check {
    /// `Err` with the variable's name and what is wrong.
    pub fn check(self, name: &str, v: f64) -> Result<(), String> {
        let (ok, what) = match self {
            Check::None => (true, String::new()),
            Check::Finite => (v.is_finite(), "is not finite".to_string()),
            Check::Positive => (
                v.is_finite() && v > 0.0,
                "must be positive and finite".to_string(),
            ),
            Check::NonNegative => (
                v.is_finite() && v >= 0.0,
                "must be finite and non-negative".to_string(),
            ),
            Check::Open(lo, hi) => (
                v.is_finite() && v > lo && v < hi,
                within(v, lo, lo < 0.0, format!("in ({}, {})", Num(lo), Num(hi))),
            ),
            Check::Range(lo, hi) => (
                v.is_finite() && v >= lo && v <= hi,
                within(v, lo, lo <= 0.0, format!("in [{}, {}]", Num(lo), Num(hi))),
            ),
            Check::ZeroOrRange(lo, hi) => (
                v == 0.0 || (v.is_finite() && v >= lo && v <= hi),
                within(v, lo, true, format!("0 or in [{}, {}]", Num(lo), Num(hi))),
            ),
        };
        if ok {
            Ok(())
        } else {
            Err(format!("{name} = {} {what}", Num(v)))
        }
    }
}

/// What a bounded check says of `v`: first what is wrong in words (not finite, the wrong
/// sign for a magnitude whose lower bound is `lo` ≥ 0), then the accepted values.
fn within(v: f64, lo: f64, zero_allowed: bool, accepted: String) -> String {
    if !v.is_finite() {
        format!("must be finite and {accepted}")
    } else if lo >= 0.0 && (v < 0.0 || (v == 0.0 && !zero_allowed)) {
        let sign = if zero_allowed {
            "non-negative"
        } else {
            "positive"
        };
        format!("must be {sign} and {accepted}")
    } else {
        format!("must be {accepted}")
    }
}

/// The Rust type of one declared field: a scalar (`f64`, `i32`, `bool`) or an array of them,
/// `[T; N]` being the FMI variables `name[1]`..`name[N]`.
pub trait Field: Sized {
    /// The value reference(s): `usize` for a scalar, `[usize; N]` for an array.
    type Vrs: Clone + std::fmt::Debug;
    /// The FMI type of the scalar (an `i32` becomes an Enumeration with `enumeration(..)`).
    const TYPE: VarType;
    /// Add the variable(s) named `name` (arrays: `name[1]`..) built by `make(i, name)`.
    fn declare(
        t: &mut TableBuilder,
        name: &str,
        make: impl FnMut(usize, String) -> VarDef,
    ) -> Self::Vrs;
    fn read(v: &Values, vrs: &Self::Vrs) -> Self;
    fn write(&self, v: &mut Values, vrs: &Self::Vrs);
    /// Set the element that `name` designates (`base` or `base[i]`), if it is one of these.
    fn set_named(&mut self, base: &str, name: &str, value: f64) -> bool;
}

macro_rules! scalar_field {
    ($t:ty, $ty:expr, |$v:ident| $from:expr, |$x:ident| $to:expr) => {
        impl Field for $t {
            type Vrs = usize;
            const TYPE: VarType = $ty;
            fn declare(
                t: &mut TableBuilder,
                name: &str,
                mut make: impl FnMut(usize, String) -> VarDef,
            ) -> usize {
                t.add(make(0, name.to_string()))
            }
            #[inline]
            fn read(v: &Values, vr: &usize) -> Self {
                let $v = v.get(*vr);
                $from
            }
            #[inline]
            fn write(&self, v: &mut Values, vr: &usize) {
                let $x = *self;
                v.set(*vr, $to)
            }
            fn set_named(&mut self, base: &str, name: &str, value: f64) -> bool {
                let $v = value;
                (base == name).then(|| *self = $from).is_some()
            }
        }
    };
}

scalar_field!(f64, VarType::Real, |v| v, |x| x);
scalar_field!(i32, VarType::Integer, |v| v as i32, |x| f64::from(x));
scalar_field!(bool, VarType::Boolean, |v| v != 0.0, |x| f64::from(
    u8::from(x)
));

impl<T: Field<Vrs = usize> + Copy, const N: usize> Field for [T; N] {
    type Vrs = [usize; N];
    const TYPE: VarType = T::TYPE;
    fn declare(
        t: &mut TableBuilder,
        name: &str,
        make: impl FnMut(usize, String) -> VarDef,
    ) -> [usize; N] {
        t.array(name, make)
    }
    #[inline]
    fn read(v: &Values, vrs: &[usize; N]) -> Self {
        std::array::from_fn(|i| T::read(v, &vrs[i]))
    }
    #[inline]
    fn write(&self, v: &mut Values, vrs: &[usize; N]) {
        for (x, vr) in self.iter().zip(vrs) {
            x.write(v, vr);
        }
    }
    fn set_named(&mut self, base: &str, name: &str, value: f64) -> bool {
        let index = name
            .strip_prefix(base)
            .and_then(|r| r.strip_prefix('['))
            .and_then(|r| r.strip_suffix(']'))
            .and_then(|i| i.parse::<usize>().ok());
        match index {
            Some(i) if (1..=N).contains(&i) => self[i - 1].set_named(base, base, value),
            _ => false,
        }
    }
}

/// A group of variables declared with [`variables!`](crate::variables).
pub trait VarGroup: Sized {
    /// The group's value references, one field per declared field.
    type Vrs: Clone + std::fmt::Debug;
    /// Add the group's rows to the table, in declaration order.
    fn declare(t: &mut TableBuilder) -> Self::Vrs;
    /// The group's current values, typed.
    fn read(v: &Values, vrs: &Self::Vrs) -> Self;
    /// Store the group's values (e.g. outputs).
    fn write(&self, v: &mut Values, vrs: &Self::Vrs);
    /// Set the variable called `name` (as in modelDescription.xml) if it belongs to this
    /// group; false if it does not.
    fn set_by_name(&mut self, name: &str, value: f64) -> bool;
}

/// The element `i` of a per-element value: arrays give their element, anything else itself.
pub trait Elem {
    type Out;
    fn elem(self, i: usize) -> Self::Out;
}
macro_rules! same_elem {
    ($($t:ty),*) => {$(
        impl Elem for $t {
            type Out = $t;
            #[inline]
            fn elem(self, _: usize) -> $t { self }
        }
    )*};
}
same_elem!(f64, i32, bool, &'static str, String, Check);
impl<T: Copy, const N: usize> Elem for [T; N] {
    type Out = T;
    fn elem(self, i: usize) -> T {
        self[i]
    }
}
/// Dependency lists are one list for every element (`depends: &["d_ext"]`).
impl<const N: usize> Elem for &'static [&'static str; N] {
    type Out = &'static [&'static str];
    fn elem(self, _: usize) -> Self::Out {
        self
    }
}

/// A start value of any scalar type, stored as `f64`.
pub trait StartValue {
    fn to_f64(self) -> f64;
}
impl StartValue for f64 {
    fn to_f64(self) -> f64 {
        self
    }
}
impl StartValue for i32 {
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
}
impl StartValue for bool {
    fn to_f64(self) -> f64 {
        f64::from(u8::from(self))
    }
}

/// Constructors named after the causality, used by [`variables!`](crate::variables).
pub mod causality {
    use super::*;
    pub fn input(name: String, ty: VarType) -> VarDef {
        VarDef::new(name, ty, Causality::Input)
    }
    pub fn output(name: String, ty: VarType) -> VarDef {
        VarDef::new(name, ty, Causality::Output)
    }
    pub fn parameter(name: String, ty: VarType) -> VarDef {
        VarDef::new(name, ty, Causality::Parameter)
    }
}

/// Internal state of a model that is not a variable, saved in FMU states
/// (fmi2GetFMUstate, fmi2SerializeFMUstate) as plain numbers.
pub trait State {
    /// Append the state to `out`.
    fn save(&self, out: &mut Vec<f64>);
    /// Read back what [`State::save`] wrote, from the front of `data` (advanced past it).
    fn load(&mut self, data: &mut &[f64]) -> Result<(), String>;
}

impl State for f64 {
    fn save(&self, out: &mut Vec<f64>) {
        out.push(*self);
    }
    fn load(&mut self, data: &mut &[f64]) -> Result<(), String> {
        let (first, rest) = data
            .split_first()
            .ok_or_else(|| "model state is too short".to_string())?;
        *self = *first;
        *data = rest;
        Ok(())
    }
}

impl<T: State, const N: usize> State for [T; N] {
    fn save(&self, out: &mut Vec<f64>) {
        self.iter().for_each(|x| x.save(out));
    }
    fn load(&mut self, data: &mut &[f64]) -> Result<(), String> {
        self.iter_mut().try_for_each(|x| x.load(data))
    }
}

impl State for () {
    fn save(&self, _: &mut Vec<f64>) {}
    fn load(&mut self, _: &mut &[f64]) -> Result<(), String> {
        Ok(())
    }
}

/// Declare a struct whose fields are a model's internal state; every field is saved and
/// restored, in declaration order (fields must implement [`State`]: `f64`, arrays, other
/// `state!` structs). `state!(impl Existing { a, b })` does the same for a struct defined
/// elsewhere in the crate, listing all of its fields.
///
/// ```
/// fmi_export::state! {
///     #[derive(Clone, Debug, Default)]
///     pub struct Memory {
///         pub z: [f64; 3],
///         pub h_prev: f64,
///     }
/// }
/// ```
#[macro_export]
macro_rules! state {
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident {
            $( $(#[$fmeta:meta])* $fvis:vis $field:ident : $ty:ty ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        $vis struct $name {
            $( $(#[$fmeta])* $fvis $field: $ty ),*
        }
        $crate::state!(impl $name { $($field),* });
    };
    (impl $name:ident { $($field:ident),* $(,)? }) => {
        impl $crate::State for $name {
            fn save(&self, out: &mut ::std::vec::Vec<f64>) {
                $( $crate::State::save(&self.$field, out); )*
            }
            fn load(&mut self, data: &mut &[f64]) -> ::std::result::Result<(), ::std::string::String> {
                $( $crate::State::load(&mut self.$field, data)?; )*
                Ok(())
            }
        }
    };
}

/// Declare a group of FMI variables as a Rust struct, once.
///
/// ```
/// fmi_export::variables! {
///     /// Parameters of a damped spring.
///     #[derive(Clone, Debug, PartialEq)]
///     pub struct Spring / SpringVrs {
///         /// Stiffness, N/m.
///         pub k: f64 = 20.0 => "k" parameter {
///             unit: "N/m", check: fmi_export::Check::Positive, describe: "Stiffness"
///         },
///         /// Initial positions.
///         pub x0: [f64; 2] = [0.1, -0.1] => "x0" parameter { unit: "m", tunable },
///         pub x: [f64; 2] => "x" output { unit: "m", initial_depends: &["x0"] },
///     }
/// }
/// ```
///
/// `impl Existing / ExistingVrs { field: Type [= start] => … }` declares the variables of a
/// struct defined elsewhere in the crate (every field listed, types restated; no `Default`
/// generated).
///
/// Each field: `name: Type [= start] => "FMI name" causality { key[: value], ... }`.
/// - `Type` is `f64` (Real), `i32` (Integer, or Enumeration with `enumeration: "TypeName"`),
///   `bool` (Boolean) or an array `[T; N]` of them: the variables `name[1]`..`name[N]`.
/// - `start` (inputs and parameters) is the start value and the field's `Default` (of the
///   field's type: an array of starts for an array).
/// - `causality` is `input`, `output` or `parameter`.
/// - every key is a [`VarDef`] builder method (`unit`, `describe`, `min`, `max`, `tunable`,
///   `check`, `enumeration`, `depends`, `initial_depends`, …); array values of keys are taken
///   element by element. Dependencies name other variables; an array's element `i` depending on
///   array `a` depends on `a[i]` (elementwise), on a scalar `b` on `b` itself.
#[macro_export]
macro_rules! variables {
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident / $vrs:ident {
            $(
                $(#[$fmeta:meta])*
                $fvis:vis $field:ident : $ty:ty $(= $start:expr)? => $fmi:literal $causality:ident
                    { $( $key:ident $(: $val:expr)? ),* $(,)? }
            ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        $vis struct $name {
            $( $(#[$fmeta])* $fvis $field: $ty ),*
        }

        impl ::std::default::Default for $name {
            fn default() -> Self {
                $name {
                    $( $field: $crate::__start_or_default!($($start)?) ),*
                }
            }
        }

        $crate::variables! {
            impl $name / $vrs {
                $( $field : $ty $(= $start)? => $fmi $causality { $( $key $(: $val)? ),* } ),*
            }
        }
    };
    (
        impl $name:ident / $vrs:ident {
            $(
                $field:ident : $ty:ty $(= $start:expr)? => $fmi:literal $causality:ident
                    { $( $key:ident $(: $val:expr)? ),* $(,)? }
            ),* $(,)?
        }
    ) => {
        /// Value references of
        #[doc = concat!("[`", stringify!($name), "`]")]
        /// , field by field.
        #[derive(Clone, Debug)]
        pub struct $vrs {
            $( pub $field: <$ty as $crate::decl::Field>::Vrs ),*
        }

        impl $crate::decl::VarGroup for $name {
            type Vrs = $vrs;
            #[allow(unused_variables)]
            fn declare(t: &mut $crate::TableBuilder) -> $vrs {
                $vrs {
                    $(
                        $field: <$ty as $crate::decl::Field>::declare(t, $fmi, |i, n| {
                            $crate::decl::causality::$causality(
                                n,
                                <$ty as $crate::decl::Field>::TYPE,
                            )
                            $( .start($crate::decl::Elem::elem($start, i)) )?
                            $( .$key($( $crate::decl::Elem::elem($val, i) )?) )*
                        }),
                    )*
                }
            }
            #[inline]
            fn read(v: &$crate::Values, vrs: &$vrs) -> Self {
                $name {
                    $( $field: <$ty as $crate::decl::Field>::read(v, &vrs.$field) ),*
                }
            }
            #[inline]
            fn write(&self, v: &mut $crate::Values, vrs: &$vrs) {
                $( $crate::decl::Field::write(&self.$field, v, &vrs.$field); )*
            }
            fn set_by_name(&mut self, name: &str, value: f64) -> bool {
                false $( || $crate::decl::Field::set_named(&mut self.$field, $fmi, name, value) )*
            }
        }
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __start_or_default {
    () => {
        ::std::default::Default::default()
    };
    ($start:expr) => {
        $start
    };
}

/// Assemble a model's variable groups, in order, into its table and value references, built
/// once per load of the binary ([`crate::unload::Table`]: freed when the binary is unloaded).
///
/// ```ignore
/// fmi_export::model_vars! {
///     /// Value references of the plant's variables.
///     pub struct Vars {
///         pub inputs: Inputs,
///         pub params: PlantParams,
///     }
///     /// The plant's table and its value references.
///     fn description() = |table| ModelInfo::new("Plant", "Plant", "…", "1", table, vec![], None);
/// }
/// ```
/// generates `struct Vars` (a field of `…Vrs` per group), `pub fn vars() -> &'static Vars`
/// and `fn description() -> &'static ModelInfo` (the name given).
#[macro_export]
macro_rules! model_vars {
    (
        $(#[$meta:meta])*
        $vis:vis struct $vars:ident {
            $( $(#[$fmeta:meta])* pub $field:ident : $group:ty ),* $(,)?
        }
        $(#[$imeta:meta])*
        $ivis:vis fn $info:ident() = |$table:ident| $build:expr;
    ) => {
        $(#[$meta])*
        #[derive(Clone, Debug)]
        $vis struct $vars {
            $( $(#[$fmeta])* pub $field: <$group as $crate::decl::VarGroup>::Vrs ),*
        }

        fn __model_description() -> &'static ($crate::ModelInfo, $vars) {
            // Freed when the binary is unloaded ($crate::unload), never while in use.
            static D: $crate::unload::Table<($crate::ModelInfo, $vars)> =
                $crate::unload::Table::new();
            D.get_or_init(|| {
                let mut t = $crate::TableBuilder::new();
                let vars = $vars {
                    $( $field: <$group as $crate::decl::VarGroup>::declare(&mut t) ),*
                };
                let $table = t.finish();
                ($build, vars)
            })
        }

        /// All value references of this model, by group and field.
        $vis fn vars() -> &'static $vars {
            &__model_description().1
        }

        $(#[$imeta])*
        $ivis fn $info() -> &'static $crate::ModelInfo {
            &__model_description().0
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_in_messages_are_short() {
        for (x, text) in [
            (0.0, "0"),
            (-1.0, "-1"),
            (0.1, "0.1"),
            (120.0, "120"),
            (1e308, "1e308"),
            (-1e308, "-1e308"),
            (1e-308, "1e-308"),
            (5e-324, "5e-324"),
            (1.5e-7, "1.5e-7"),
            (1e6, "1e6"),
            (999999.5, "999999.5"),
            (123456789.25, "1.2345678925e8"),
            (f64::NAN, "NaN"),
            (f64::INFINITY, "inf"),
            (f64::NEG_INFINITY, "-inf"),
        ] {
            assert_eq!(Num(x).to_string(), text, "{x:?}");
            if !x.is_nan() {
                let back: f64 = text.parse().expect("a number");
                assert_eq!(back.to_bits(), x.to_bits(), "round trip of {x:?}");
            }
        }
    }

    #[test]
    fn bounded_checks_say_what_is_wrong_in_short_numbers() {
        let range = Check::Range(1e-6, 1e6);
        assert!(range.check("m[1]", 0.1).is_ok());
        assert!(range.check("m[1]", 1e6).is_ok());
        for (v, text) in [
            (-1.0, "m[1] = -1 must be positive and in [1e-6, 1e6]"),
            (0.0, "m[1] = 0 must be positive and in [1e-6, 1e6]"),
            (1e-308, "m[1] = 1e-308 must be in [1e-6, 1e6]"),
            (5e-324, "m[1] = 5e-324 must be in [1e-6, 1e6]"),
            (1e308, "m[1] = 1e308 must be in [1e-6, 1e6]"),
            (f64::NAN, "m[1] = NaN must be finite and in [1e-6, 1e6]"),
        ] {
            assert_eq!(range.check("m[1]", v).unwrap_err(), text);
        }
        let zero_or = Check::ZeroOrRange(1e-6, 1e6);
        assert!(zero_or.check("m0[1]", 0.0).is_ok());
        assert_eq!(
            zero_or.check("m0[1]", 1e-310).unwrap_err(),
            "m0[1] = 1e-310 must be 0 or in [1e-6, 1e6]"
        );
        assert_eq!(
            zero_or.check("m0[1]", -2.0).unwrap_err(),
            "m0[1] = -2 must be non-negative and 0 or in [1e-6, 1e6]"
        );
        let gain = Check::Range(0.0, 1e100);
        assert!(gain.check("K_rho[2]", 0.0).is_ok());
        assert_eq!(
            gain.check("K_rho[2]", f64::INFINITY).unwrap_err(),
            "K_rho[2] = inf must be finite and in [0, 1e100]"
        );
        assert_eq!(
            gain.check("K_rho[2]", -1e-300).unwrap_err(),
            "K_rho[2] = -1e-300 must be non-negative and in [0, 1e100]"
        );
        assert_eq!(
            Check::Open(0.0, 1e100).check("alpha", 0.0).unwrap_err(),
            "alpha = 0 must be positive and in (0, 1e100)"
        );
        assert_eq!(
            Check::Positive.check("k", 1e308).map_err(|e| e.len() < 40),
            Ok(())
        );
        assert_eq!(
            Check::Finite.check("x0", f64::NAN).unwrap_err(),
            "x0 = NaN is not finite"
        );
    }
}
