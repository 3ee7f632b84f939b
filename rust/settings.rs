//! Named settings: the parameters a caller hands over by name.
//!
//! [`Params`](crate::model::Params) and [`Numerics`](crate::simulation::Numerics)
//! are each declared once, with the `settings!` macro: field, type, default,
//! unit and documentation in one line each. The macro gives the struct, its
//! `Default` (the one source of defaults: the Python layer reads them through
//! the bindings), a table of [`Info`] (key, unit, doc) and `set`/`values` by
//! key, so the bindings hand parameters over by the fields' own names without
//! listing them again.

use crate::error::Error;

/// A setting's value as a caller hands it over.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Float(f64),
    Bool(bool),
    Int(u64),
    Text(String),
}

/// Key, unit and meaning of one setting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Info {
    pub key: &'static str,
    /// SI unit, "" for dimensionless, "text", "bool" or "int".
    pub unit: &'static str,
    pub doc: &'static str,
}

/// A type a setting can have.
pub trait Setting: Sized {
    fn to_value(&self) -> Value;
    /// From a handed-over value; the error names `key` and says what is expected.
    fn from_value(key: &str, value: &Value) -> Result<Self, Error>;
}

fn wrong(key: &str, value: &Value, want: &str) -> Error {
    let shown = match value {
        Value::Float(x) => format!("{x}"),
        Value::Bool(b) => format!("{b}"),
        Value::Int(i) => format!("{i}"),
        Value::Text(s) => format!("{s:?}"),
    };
    Error::invalid(key, shown, format!("must be {want}"))
}

impl Setting for f64 {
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
}

impl Setting for bool {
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
    fn to_value(&self) -> Value {
        Value::Int(*self)
    }
    fn from_value(key: &str, value: &Value) -> Result<Self, Error> {
        match value {
            Value::Int(i) => Ok(*i),
            _ => Err(wrong(key, value, "a non-negative integer")),
        }
    }
}

/// A setting that is one of a few names: `text_setting!(Type { Variant => "name", ... })`.
macro_rules! text_setting {
    ($ty:ident { $($variant:ident => $name:literal),+ $(,)? }) => {
        impl $crate::settings::Setting for $ty {
            fn to_value(&self) -> $crate::settings::Value {
                $crate::settings::Value::Text(self.name().to_string())
            }
            fn from_value(key: &str, value: &$crate::settings::Value) -> Result<Self, $crate::error::Error> {
                let names = [$($name),+];
                match value {
                    $($crate::settings::Value::Text(s) if s == $name => Ok($ty::$variant),)+
                    _ => Err($crate::error::Error::invalid(
                        key,
                        format!("{value:?}"),
                        format!("must be one of {}", names.map(|n| format!("{n:?}")).join(", ")),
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

/// Declares a settings struct: each field as
/// `/// doc` `name: Type = default, "unit";`.
macro_rules! settings {
    (
        $(#[$meta:meta])*
        pub struct $name:ident {
            $( $(#[doc = $doc:literal])* $field:ident : $ty:ty = $default:expr, $unit:literal; )*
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

        impl $name {
            /// Key, unit and meaning of every field, in declaration order.
            pub const INFO: &'static [$crate::settings::Info] = &[
                $( $crate::settings::Info { key: stringify!($field), unit: $unit, doc: concat!($($doc),*) }, )*
            ];

            /// Sets the field named `key`; Ok(false) if there is none.
            pub fn set(&mut self, key: &str, value: &$crate::settings::Value) -> Result<bool, $crate::error::Error> {
                match key {
                    $( stringify!($field) => {
                        self.$field = <$ty as $crate::settings::Setting>::from_value(key, value)?;
                        Ok(true)
                    } )*
                    _ => Ok(false),
                }
            }

            /// Every field's key and value, in declaration order.
            pub fn values(&self) -> Vec<(&'static str, $crate::settings::Value)> {
                vec![ $( (stringify!($field), $crate::settings::Setting::to_value(&self.$field)), )* ]
            }
        }
    };
}
pub(crate) use settings;

#[cfg(test)]
mod tests {
    use crate::model::Params;
    use crate::simulation::Numerics;

    use super::*;

    /// Every key can be read back as it was set, an unknown key is reported
    /// as such, and a value of the wrong kind is an error naming the key.
    #[test]
    fn set_and_values_round_trip() {
        let mut p = Params::default();
        for (key, value) in Params::default().values() {
            assert!(p.set(key, &value).unwrap(), "{key} is a field");
        }
        assert_eq!(p, Params::default());
        assert!(!p.set("no_such_key", &Value::Float(1.0)).unwrap());
        let e = p.set("kp", &Value::Text("stiff".into())).unwrap_err().to_string();
        assert!(e.contains("kp") && e.contains("number"), "{e}");
        let mut n = Numerics::default();
        let e = n.set("integrator", &Value::Text("euler".into())).unwrap_err().to_string();
        assert!(e.contains("integrator") && e.contains("\"imex\""), "{e}");
        assert_eq!(Params::INFO.len(), Params::default().values().len());
        assert!(Params::INFO.iter().chain(Numerics::INFO).all(|i| !i.doc.trim().is_empty()), "every key documented");
    }
}
