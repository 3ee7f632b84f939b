//! The schema: every scalar setting of a case, declared once.
//!
//! Each settings struct is one table of a case file (or part of one), declared
//! with the `settings!` macro: per field its type, default, unit, bounds and a
//! one-line meaning, and the table it sits in. The field's name *is* its key
//! in the case file (`contact.mu_d`, `material.rho`, `physics.gravity`): no
//! name changes on the way from the file to the physics. The macro gives the
//! struct, its `Default` (the one source of defaults), its table of [`Info`]
//! (exported to Python, which builds its case groups, range checks, case-file
//! comments and the docs' key tables from it) and, through [`Table`], `set`,
//! `values` and `problems` by key — the bounds are checked here, in one
//! place, with the same message whatever the caller.
//!
//! Two keys carry user units, converted to SI by methods of their struct and
//! nowhere else: `operating.rpm` (rev/min) and `operating.wob_kN` (kN).

use crate::error::Error;

/// A setting's value as a caller hands it over.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Float(f64),
    Bool(bool),
    Int(u64),
    Text(String),
    Floats(Vec<f64>),
    Texts(Vec<String>),
}

/// The values a numeric setting may take (or, for a list of names, the names).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bounds {
    /// Any finite value.
    Any,
    /// x ≥ a.
    AtLeast(f64),
    /// x > a.
    Above(f64),
    /// a ≤ x ≤ b.
    Between(f64, f64),
    /// a < x ≤ b.
    AboveUpTo(f64, f64),
    /// a < x < b.
    Inside(f64, f64),
    /// a ≤ x < b.
    AtLeastBelow(f64, f64),
    /// Each name one of these, none twice.
    OneOf(&'static [&'static str]),
}

impl Bounds {
    /// Whether `x` keeps the bounds (a finite `x`; names are checked apart).
    pub fn holds(&self, x: f64) -> bool {
        match *self {
            Bounds::Any | Bounds::OneOf(_) => true,
            Bounds::AtLeast(a) => x >= a,
            Bounds::Above(a) => x > a,
            Bounds::Between(a, b) => a <= x && x <= b,
            Bounds::AboveUpTo(a, b) => a < x && x <= b,
            Bounds::Inside(a, b) => a < x && x < b,
            Bounds::AtLeastBelow(a, b) => a <= x && x < b,
        }
    }

    /// The rule as a message says it, numbers in `unit` ("must be positive",
    /// "must be between 1 and 10").
    pub fn rule(&self, unit: &str) -> String {
        let n = |x: f64| shown_with_unit(x, unit);
        match *self {
            Bounds::Any => String::new(),
            Bounds::AtLeast(0.0) => "must not be negative".into(),
            Bounds::AtLeast(a) => format!("must be at least {}", n(a)),
            Bounds::Above(0.0) => "must be positive".into(),
            Bounds::Above(a) => format!("must exceed {}", n(a)),
            Bounds::Between(a, b) => format!("must be between {} and {}", shown(a), n(b)),
            Bounds::AboveUpTo(0.0, b) => format!("must be positive and at most {}", n(b)),
            Bounds::AboveUpTo(a, b) => format!("must exceed {} and be at most {}", shown(a), n(b)),
            Bounds::Inside(a, b) => format!("must lie in ({}, {})", shown(a), shown(b)),
            Bounds::AtLeastBelow(a, b) => format!("must lie in [{}, {})", shown(a), shown(b)),
            Bounds::OneOf(names) => format!("must each be one of {}", quoted(names)),
        }
    }

    /// (lower, inclusive) and (upper, inclusive) limits, ±∞ where open-ended.
    pub fn limits(&self) -> ((f64, bool), (f64, bool)) {
        let inf = f64::INFINITY;
        match *self {
            Bounds::Any | Bounds::OneOf(_) => ((-inf, false), (inf, false)),
            Bounds::AtLeast(a) => ((a, true), (inf, false)),
            Bounds::Above(a) => ((a, false), (inf, false)),
            Bounds::Between(a, b) => ((a, true), (b, true)),
            Bounds::AboveUpTo(a, b) => ((a, false), (b, true)),
            Bounds::Inside(a, b) => ((a, false), (b, false)),
            Bounds::AtLeastBelow(a, b) => ((a, true), (b, false)),
        }
    }

    /// What is wrong with a list of names under [`Bounds::OneOf`], if anything.
    fn names_problem(&self, names: &[String]) -> Option<String> {
        let Bounds::OneOf(allowed) = *self else { return None };
        if let Some(bad) = names.iter().find(|n| !allowed.contains(&n.as_str())) {
            return Some(format!("holds '{bad}': {}", self.rule("")));
        }
        let twice = names.iter().enumerate().find(|(i, n)| names[..*i].contains(n));
        twice.map(|(_, n)| format!("holds '{n}' twice: must not repeat a name"))
    }
}

/// A number as messages show it: like Python's `repr` (`12.0`, `1e-12`), integers without a fraction in rules.
pub fn shown(x: f64) -> String {
    if x.fract() == 0.0 && x.abs() < 1e15 {
        format!("{x:.0}")
    } else {
        format!("{x:?}")
    }
}

fn shown_with_unit(x: f64, unit: &str) -> String {
    match unit {
        "" | "text" | "bool" | "int" => shown(x),
        _ => format!("{} {unit}", shown(x)),
    }
}

fn quoted(names: &[&str]) -> String {
    names.iter().map(|n| format!("'{n}'")).collect::<Vec<_>>().join(", ")
}

/// One setting of the schema.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Info {
    /// The key as a case file writes it, `table.key` (`contact.mu_d`).
    pub path: &'static str,
    /// SI unit (or the user unit of `operating.rpm` and `operating.wob_kN`);
    /// "" for dimensionless, "text", "bool" or "int".
    pub unit: &'static str,
    /// "number", "extent" (a number that may be +∞), "integer", "bool",
    /// "text", "list" (of numbers) or "names".
    pub kind: &'static str,
    pub bounds: Bounds,
    /// The values a text setting may take (empty otherwise).
    pub choices: &'static [&'static str],
    /// One-line meaning.
    pub doc: &'static str,
}

impl Info {
    /// The value as a message shows it, with its unit.
    pub fn shown(&self, value: &Value) -> String {
        match value {
            Value::Float(x) => shown_with_unit_repr(*x, self.unit),
            Value::Bool(b) => format!("{b}"),
            Value::Int(i) => format!("{i}"),
            Value::Text(s) => format!("'{s}'"),
            Value::Floats(v) => format!("{v:?}"),
            Value::Texts(v) => format!("{v:?}"),
        }
    }
}

fn shown_with_unit_repr(x: f64, unit: &str) -> String {
    match unit {
        "" | "text" | "bool" | "int" => repr(x),
        _ => format!("{} {unit}", repr(x)),
    }
}

/// A value as Python's `repr` writes it (`12.0`, `1e-12`, `nan`, `-inf`).
fn repr(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else {
        format!("{x:?}")
    }
}

/// A type a setting can have.
pub trait Setting: Sized {
    /// As [`Info::kind`].
    const KIND: &'static str;
    /// The values a text setting may take.
    const CHOICES: &'static [&'static str] = &[];
    fn to_value(&self) -> Value;
    /// From a handed-over value; the error names `key` and says what is expected.
    fn from_value(key: &str, value: &Value) -> Result<Self, Error>;
    /// The rule this value breaks, if any (finite, within `bounds`).
    fn breaks(&self, _bounds: &Bounds, _unit: &str) -> Option<String> {
        None
    }
}

fn wrong(key: &str, value: &Value, want: &str) -> Error {
    let shown = match value {
        Value::Float(x) => repr(*x),
        Value::Bool(b) => format!("{b}"),
        Value::Int(i) => format!("{i}"),
        Value::Text(s) => format!("'{s}'"),
        Value::Floats(v) => format!("{v:?}"),
        Value::Texts(v) => format!("{v:?}"),
    };
    Error::invalid(key, shown, format!("must be {want}"))
}

impl Setting for f64 {
    const KIND: &'static str = "number";
    fn to_value(&self) -> Value {
        Value::Float(*self)
    }
    fn from_value(key: &str, value: &Value) -> Result<Self, Error> {
        match value {
            Value::Float(x) => Ok(*x),
            Value::Int(i) => Ok(*i as f64),
            _ => Err(wrong(key, value, "a number")),
        }
    }
    fn breaks(&self, bounds: &Bounds, unit: &str) -> Option<String> {
        if !self.is_finite() {
            Some("must be finite".into())
        } else {
            (!bounds.holds(*self)).then(|| bounds.rule(unit))
        }
    }
}

impl Setting for bool {
    const KIND: &'static str = "bool";
    fn to_value(&self) -> Value {
        Value::Bool(*self)
    }
    fn from_value(key: &str, value: &Value) -> Result<Self, Error> {
        match value {
            Value::Bool(b) => Ok(*b),
            _ => Err(wrong(key, value, "true or false")),
        }
    }
}

impl Setting for u64 {
    const KIND: &'static str = "integer";
    fn to_value(&self) -> Value {
        Value::Int(*self)
    }
    fn from_value(key: &str, value: &Value) -> Result<Self, Error> {
        match value {
            Value::Int(i) => Ok(*i),
            _ => Err(wrong(key, value, "a non-negative integer")),
        }
    }
    fn breaks(&self, bounds: &Bounds, unit: &str) -> Option<String> {
        (!bounds.holds(*self as f64)).then(|| bounds.rule(unit))
    }
}

impl Setting for Vec<f64> {
    const KIND: &'static str = "list";
    fn to_value(&self) -> Value {
        Value::Floats(self.clone())
    }
    fn from_value(key: &str, value: &Value) -> Result<Self, Error> {
        match value {
            Value::Floats(v) => Ok(v.clone()),
            Value::Texts(v) if v.is_empty() => Ok(Vec::new()),
            _ => Err(wrong(key, value, "a list of numbers")),
        }
    }
    fn breaks(&self, bounds: &Bounds, unit: &str) -> Option<String> {
        self.iter().find_map(|x| x.breaks(bounds, unit)).map(|rule| format!("holds a value that {rule}"))
    }
}

impl Setting for Vec<String> {
    const KIND: &'static str = "names";
    fn to_value(&self) -> Value {
        Value::Texts(self.clone())
    }
    fn from_value(key: &str, value: &Value) -> Result<Self, Error> {
        match value {
            Value::Texts(v) => Ok(v.clone()),
            Value::Floats(v) if v.is_empty() => Ok(Vec::new()),
            _ => Err(wrong(key, value, "a list of names")),
        }
    }
    fn breaks(&self, bounds: &Bounds, _unit: &str) -> Option<String> {
        bounds.names_problem(self)
    }
}

/// A number that may be +∞ (a push's duration: for the rest of the run).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extent(pub f64);

impl Setting for Extent {
    const KIND: &'static str = "extent";
    fn to_value(&self) -> Value {
        Value::Float(self.0)
    }
    fn from_value(key: &str, value: &Value) -> Result<Self, Error> {
        f64::from_value(key, value).map(Extent)
    }
    fn breaks(&self, bounds: &Bounds, unit: &str) -> Option<String> {
        match self.0 {
            x if x == f64::INFINITY => None,
            x if !x.is_finite() => Some("must be a finite number or inf".into()),
            x => (!bounds.holds(x)).then(|| format!("{} (or inf)", bounds.rule(unit))),
        }
    }
}

/// A settings struct: one table (or part of one) of the schema.
pub trait Table: Default {
    /// Path, unit, kind, bounds and meaning of every field, in declaration order.
    const INFO: &'static [Info];
    /// Sets the field whose path is `path`; Ok(false) if there is none.
    fn set(&mut self, path: &str, value: &Value) -> Result<bool, Error>;
    /// Every field's path and value, in declaration order.
    fn values(&self) -> Vec<(&'static str, Value)>;
    /// Every field that breaks its bounds (non-finite numbers included), one error each.
    fn problems(&self) -> Vec<Error>;
}

/// The error of a setting whose `value` breaks `rule`, shown with its unit.
pub fn breach(info: &Info, value: &Value, rule: impl Into<String>) -> Error {
    Error::invalid(info.path, info.shown(value), rule)
}

/// The [`Info`] of `path` among `tables` (for cross-field messages).
pub fn info_of(tables: &[&'static [Info]], path: &str) -> Info {
    *tables.iter().flat_map(|t| t.iter()).find(|i| i.path == path).expect("a declared setting")
}

/// A setting that is one of a few names: `text_setting!(Type { Variant => "name", ... })`.
macro_rules! text_setting {
    ($ty:ident { $($variant:ident => $name:literal),+ $(,)? }) => {
        impl $crate::settings::Setting for $ty {
            const KIND: &'static str = "text";
            const CHOICES: &'static [&'static str] = &[$($name),+];
            fn to_value(&self) -> $crate::settings::Value {
                $crate::settings::Value::Text(self.name().to_string())
            }
            fn from_value(key: &str, value: &$crate::settings::Value) -> Result<Self, $crate::error::Error> {
                let names = [$($name),+];
                match value {
                    $($crate::settings::Value::Text(s) if s == $name => Ok($ty::$variant),)+
                    _ => Err($crate::error::Error::invalid(
                        key,
                        match value {
                            $crate::settings::Value::Text(s) => format!("'{s}'"),
                            other => format!("{other:?}"),
                        },
                        format!("must be one of {}", names.map(|n| format!("'{n}'")).join(", ")),
                    )),
                }
            }
        }
        impl $ty {
            /// The name a caller uses for this value.
            pub fn name(&self) -> &'static str {
                match self {
                    $($ty::$variant => $name,)+
                }
            }
        }
    };
}
pub(crate) use text_setting;

/// Declares a settings struct for table `"table"`: each field as
/// `/// meaning` `name: Type = default, "unit"[, bounds];` — the key in the
/// case file is `table.name`; bounds are a [`Bounds`] (default `Bounds::Any`).
macro_rules! settings {
    (
        $(#[$meta:meta])*
        pub struct $name:ident in $table:literal {
            $( $(#[doc = $doc:literal])* $field:ident : $ty:ty = $default:expr, $unit:literal $(, $bounds:expr)? ; )*
        }
    ) => {
        $(#[$meta])*
        pub struct $name {
            $( $(#[doc = $doc])* pub $field: $ty, )*
        }

        impl Default for $name {
            fn default() -> Self {
                $name { $( $field: $default, )* }
            }
        }

        impl $crate::settings::Table for $name {
            const INFO: &'static [$crate::settings::Info] = &[
                $( $crate::settings::settings!(
                    @info concat!($table, ".", stringify!($field)), $ty, $unit, [$($bounds)?], concat!($($doc),*)
                ), )*
            ];

            fn set(&mut self, path: &str, value: &$crate::settings::Value) -> Result<bool, $crate::error::Error> {
                $( if path == concat!($table, ".", stringify!($field)) {
                    self.$field = <$ty as $crate::settings::Setting>::from_value(path, value)?;
                    return Ok(true);
                } )*
                Ok(false)
            }

            fn values(&self) -> Vec<(&'static str, $crate::settings::Value)> {
                vec![ $( (concat!($table, ".", stringify!($field)), $crate::settings::Setting::to_value(&self.$field)), )* ]
            }

            fn problems(&self) -> Vec<$crate::error::Error> {
                use $crate::settings::Setting;
                let mut out = Vec::new();
                for (info, (_, value)) in <Self as $crate::settings::Table>::INFO.iter().zip(self.values()) {
                    let rule = match info.path {
                        $( p if p == concat!($table, ".", stringify!($field)) => self.$field.breaks(&info.bounds, info.unit), )*
                        _ => None,
                    };
                    if let Some(rule) = rule {
                        out.push($crate::settings::breach(info, &value, rule));
                    }
                }
                out
            }
        }
    };
    (@bounds) => { $crate::settings::Bounds::Any };
    (@bounds $b:expr) => { $b };
    // One row of a table's or a record's INFO.
    (@info $path:expr, $ty:ty, $unit:literal, [$($bounds:expr)?], $doc:expr) => {
        $crate::settings::Info {
            path: $path,
            unit: $unit,
            kind: <$ty as $crate::settings::Setting>::KIND,
            bounds: $crate::settings::settings!(@bounds $($bounds)?),
            choices: <$ty as $crate::settings::Setting>::CHOICES,
            doc: $doc,
        }
    };
}
pub(crate) use settings;

/// A record of one of the lists a case holds (`sections`, `stabilizers`,
/// `kicks`, ...): its fields named as the case file names them, declared with
/// [`record!`] like the settings tables — unit, kind, bounds, default and
/// meaning in one place, exported to Python (`_core.records()`).
pub trait Record: Sized {
    /// The list's name, as the case file and the core's dicts call it.
    const LIST: &'static str;
    /// Per field: path `list[].key`, unit, kind, bounds, choices, meaning.
    const INFO: &'static [Info];
    /// Per field (in [`Record::INFO`]'s order): its default, None where the key is required.
    fn defaults() -> Vec<Option<Value>>;
    /// Record `k` of the list from `get(key)` (None: the key is absent):
    /// defaults for absent optional keys; every key absent without one and
    /// every value of the wrong kind reported, each naming `list[k].key`.
    /// Bounds are the record's owner's to check ([`Record::problems_at`]),
    /// beside its rules between fields and records.
    fn from_fields(k: usize, get: &dyn Fn(&str) -> Option<Value>) -> Result<Self, Vec<Error>>;
    /// Every field of record `k` out of its declared bounds, each naming
    /// `list[k].key` (the same for a record read from a case or built in Rust).
    fn problems_at(&self, k: usize) -> Vec<Error>;
}

/// The key of field `info` in record `k`: `sections[2].od` from `sections[].od`.
pub fn record_key(info: &Info, k: usize) -> String {
    let (list, key) = info.path.split_once("[].").expect("a record path");
    format!("{list}[{k}].{key}")
}

/// The problem of field `info` of record `k` holding `value`, if it breaks its bounds.
pub fn record_breach<T: Setting>(info: &Info, k: usize, value: &T) -> Option<Error> {
    value
        .breaks(&info.bounds, info.unit)
        .map(|rule| Error::invalid(record_key(info, k), info.shown(&value.to_value()), rule))
}

/// Declares a record type of list `"list"`: each field as `/// meaning`
/// `name: Type = default, "unit"[, bounds];` with `default` an `Option`
/// (None: the key is required) — the key in record k is `list[k].name`.
macro_rules! record {
    (
        $(#[$meta:meta])*
        pub struct $name:ident in $list:literal {
            $( $(#[doc = $doc:literal])* $field:ident : $ty:ty = $default:expr, $unit:literal $(, $bounds:expr)? ; )*
        }
    ) => {
        $(#[$meta])*
        pub struct $name {
            $( $(#[doc = $doc])* pub $field: $ty, )*
        }

        impl $crate::settings::Record for $name {
            const LIST: &'static str = $list;
            const INFO: &'static [$crate::settings::Info] = &[
                $( $crate::settings::settings!(
                    @info concat!($list, "[].", stringify!($field)), $ty, $unit, [$($bounds)?], concat!($($doc),*)
                ), )*
            ];

            fn defaults() -> Vec<Option<$crate::settings::Value>> {
                let defaults: Vec<Option<$crate::settings::Value>> = vec![
                    $( { let d: Option<$ty> = $default; d.map(|v| $crate::settings::Setting::to_value(&v)) }, )*
                ];
                defaults
            }

            #[allow(unused_assignments, non_snake_case)]
            fn from_fields(
                k: usize,
                get: &dyn Fn(&str) -> Option<$crate::settings::Value>,
            ) -> Result<Self, Vec<$crate::error::Error>> {
                let mut problems = Vec::new();
                let mut at = 0;
                $( let $field: Option<$ty> = {
                    let info = &<Self as $crate::settings::Record>::INFO[at];
                    at += 1;
                    let key = $crate::settings::record_key(info, k);
                    let default: Option<$ty> = $default;
                    match get(stringify!($field)) {
                        None if default.is_some() => default,
                        None => {
                            problems.push($crate::error::Error::Missing { field: key });
                            None
                        }
                        Some(value) => match <$ty as $crate::settings::Setting>::from_value(&key, &value) {
                            Ok(v) => Some(v),
                            Err(e) => {
                                problems.push(e);
                                None
                            }
                        },
                    }
                }; )*
                match ($($field,)*) {
                    ($(Some($field),)*) if problems.is_empty() => Ok($name { $($field,)* }),
                    _ => Err(problems),
                }
            }

            #[allow(unused_assignments)]
            fn problems_at(&self, k: usize) -> Vec<$crate::error::Error> {
                let mut out = Vec::new();
                let mut at = 0;
                $(
                    out.extend($crate::settings::record_breach(&<Self as $crate::settings::Record>::INFO[at], k, &self.$field));
                    at += 1;
                )*
                out
            }
        }
    };
}
pub(crate) use record;

/// Gathers settings structs into one: `composite!(Name { field, ... })`
/// gives `set` (by path, to whichever field owns it), `values` (in field
/// order) and `own_problems` (each field's problems, its own cross-field
/// rules included) over fields that are settings structs or composites.
macro_rules! composite {
    ($name:ident { $($field:ident),+ $(,)? }) => {
        impl $name {
            /// Sets the setting at `path`; Ok(false) if no field holds it.
            pub fn set(&mut self, path: &str, value: &$crate::settings::Value) -> Result<bool, $crate::error::Error> {
                #[allow(unused_imports)]
                use $crate::settings::Table;
                $( if self.$field.set(path, value)? { return Ok(true); } )+
                Ok(false)
            }

            /// Every setting's path and value, field by field in declaration order.
            pub fn values(&self) -> Vec<(&'static str, $crate::settings::Value)> {
                #[allow(unused_imports)]
                use $crate::settings::Table;
                let mut out = Vec::new();
                $( out.extend(self.$field.values()); )+
                out
            }

            /// Every field's problems (values out of bounds, each field's own rules).
            fn own_problems(&self) -> Vec<$crate::error::Error> {
                #[allow(unused_imports)]
                use $crate::settings::Table;
                let mut out = Vec::new();
                $( out.extend(self.$field.problems()); )+
                out
            }
        }
    };
}
pub(crate) use composite;

#[cfg(test)]
mod tests {
    use crate::model::Params;
    use crate::simulation::{CaseSettings, Numerics};

    use super::*;

    /// Every key can be read back as it was set, an unknown key is reported
    /// as such, a value of the wrong kind is an error naming the key, and a
    /// value out of bounds is a problem naming the key and the rule.
    #[test]
    fn set_and_values_round_trip() {
        let mut s = CaseSettings::default();
        for (key, value) in CaseSettings::default().values() {
            assert!(s.set(key, &value).unwrap(), "{key} is a field");
        }
        assert_eq!(s, CaseSettings::default());
        assert!(!s.set("contact.no_such_key", &Value::Float(1.0)).unwrap());
        let e = s.set("contact.kp", &Value::Text("stiff".into())).unwrap_err().to_string();
        assert!(e.contains("contact.kp") && e.contains("number"), "{e}");
        let mut n = Numerics::default();
        let e = n.set("numerics.integrator", &Value::Text("euler".into())).unwrap_err().to_string();
        assert!(e.contains("numerics.integrator") && e.contains("'imex', 'dopri5'"), "{e}");
        assert_eq!(CaseSettings::info().count(), CaseSettings::default().values().len());
        assert!(CaseSettings::info().all(|i| !i.doc.trim().is_empty()), "every key documented");
        let mut paths: Vec<_> = CaseSettings::info().map(|i| i.path).collect();
        paths.sort();
        assert!(paths.windows(2).all(|w| w[0] != w[1]), "every path declared once");

        s.set("numerics.grading", &Value::Float(12.0)).unwrap();
        let problems: Vec<String> = s.problems().iter().map(|e| e.to_string()).collect();
        assert_eq!(problems, ["numerics.grading = 12.0: must be between 1 and 10"]);
        assert!(Params::default().validate().is_ok());
    }

    /// A record reads its fields under the file's keys: defaults fill absent
    /// optional keys, every absent required key and wrong kind is reported,
    /// and its bounds name `list[k].key` with the value and its unit,
    /// whether it was read or built in Rust.
    #[test]
    fn records_read_and_report_under_the_files_keys() {
        use crate::model::{KickRecord, SectionSpec, SpeedUnit};
        let values = |pairs: Vec<(&'static str, Value)>| {
            move |key: &str| pairs.iter().find(|(k, _)| *k == key).map(|(_, v)| v.clone())
        };
        let ok = values(vec![
            ("length", Value::Float(30.0)),
            ("od", Value::Float(0.1778)),
            ("id", Value::Int(0)),
            ("eccentricity_ratio", Value::Float(0.013)),
        ]);
        let s = SectionSpec::from_fields(3, &ok).unwrap();
        assert_eq!((s.length, s.id, s.element_length), (30.0, 0.0, 5.0), "the default element length");
        let bad = values(vec![
            ("length", Value::Float(-1.0)),
            ("id", Value::Text("thin".into())),
            ("eccentricity_ratio", Value::Float(1.0)),
        ]);
        let problems: Vec<String> =
            SectionSpec::from_fields(2, &bad).unwrap_err().iter().map(|e| e.to_string()).collect();
        assert_eq!(problems, ["sections[2].od is missing", "sections[2].id = 'thin': must be a number"]);
        let out_of_bounds = values(vec![
            ("length", Value::Float(-1.0)),
            ("od", Value::Float(0.1)),
            ("id", Value::Float(0.0)),
            ("eccentricity_ratio", Value::Float(1.0)),
        ]);
        let read = SectionSpec::from_fields(2, &out_of_bounds).unwrap();
        let problems: Vec<String> = read.problems_at(2).iter().map(|e| e.to_string()).collect();
        assert_eq!(
            problems,
            [
                "sections[2].length = -1.0 m: must be positive",
                "sections[2].eccentricity_ratio = 1.0: must lie in [0, 1)"
            ]
        );
        assert_eq!(s.problems_at(3), []);
        let built = SectionSpec { od: 0.0, ..s };
        assert_eq!(built.problems_at(1)[0].to_string(), "sections[1].od = 0.0 m: must be positive");
        let kick = KickRecord::from_fields(0, &values(vec![("t", Value::Float(2.0))])).unwrap();
        assert_eq!((kick.to_bit, kick.speed_unit, kick.replace), (60.0, SpeedUnit::Rolling, false));
        let e = KickRecord::from_fields(
            1,
            &values(vec![("t", Value::Float(2.0)), ("speed_unit", Value::Text("knots".into()))]),
        );
        assert!(e.unwrap_err()[0].to_string().contains("kicks[1].speed_unit"));
        assert_eq!(KickRecord::INFO.len(), KickRecord::defaults().len());
    }

    /// The rules read as the messages say them, and hold where they say.
    #[test]
    fn bounds_rules() {
        assert_eq!(Bounds::AtLeast(0.0).rule("m"), "must not be negative");
        assert_eq!(Bounds::Above(0.0).rule("m"), "must be positive");
        assert_eq!(Bounds::AboveUpTo(0.0, 0.5).rule("m"), "must be positive and at most 0.5 m");
        assert_eq!(Bounds::Inside(0.0, 1.0).rule(""), "must lie in (0, 1)");
        assert!(Bounds::Between(1.0, 10.0).holds(10.0) && !Bounds::Between(1.0, 10.0).holds(10.5));
        assert!(!Bounds::Inside(0.0, 1.0).holds(1.0) && !Bounds::Above(0.0).holds(0.0));
        let names = Bounds::OneOf(&["x", "y"]);
        assert!(names.names_problem(&["x".into(), "z".into()]).unwrap().contains("'z'"));
        assert!(names.names_problem(&["x".into(), "x".into()]).unwrap().contains("twice"));
        assert!(names.names_problem(&["y".into(), "x".into()]).is_none());
    }
}
