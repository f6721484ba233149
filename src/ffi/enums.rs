//! C enums: a `uint32_t` typedef with `SC_*` constants (so that no integer a host passes is
//! undefined behaviour), and one Rust enum it maps to. [`c_enum!`] writes the table of one
//! such pair; [`CEnum`] derives everything else from it: the checked conversion from C with
//! the valid values in its message, the conversion to C, and the constant's name (for
//! messages that mention a value).
//!
//! The typedef and the constants stay written out in the module of their type: cbindgen
//! reads source, not macro expansions.

use super::status::{Failure, FfiResult};

/// A Rust enum and the C constants that stand for its variants.
pub(crate) trait CEnum: Copy + PartialEq + 'static {
    /// The C typedef's name, e.g. "ScElasticModel".
    const C_TYPE: &'static str;
    /// Every variant: its constant's name, its value, the Rust variant.
    const VALUES: &'static [(&'static str, u32, Self)];

    /// The variant of a C value; any other value is SC_ERROR_INVALID_ARGUMENT, with a
    /// message naming the argument (`name`), the value and every valid value.
    fn from_c(value: u32, name: &str) -> FfiResult<Self> {
        match Self::VALUES.iter().find(|(_, v, _)| *v == value) {
            Some(&(_, _, variant)) => Ok(variant),
            None => {
                let valid: Vec<String> = Self::VALUES.iter().map(|(c, v, _)| format!("{c} = {v}")).collect();
                Err(Failure::invalid_argument(format!(
                    "{name} = {value} is not an {} ({})",
                    Self::C_TYPE,
                    valid.join(", ")
                )))
            }
        }
    }

    /// The C value of a variant.
    fn to_c(self) -> u32 {
        Self::entry(self).1
    }

    /// The C constant's name of a variant, e.g. "SC_ELASTIC_NEO_HOOKEAN".
    fn c_name(self) -> &'static str {
        Self::entry(self).0
    }

    #[doc(hidden)]
    fn entry(self) -> &'static (&'static str, u32, Self) {
        Self::VALUES
            .iter()
            .find(|(_, _, variant)| *variant == self)
            .unwrap_or_else(|| panic!("{}: a Rust variant without a C constant", Self::C_TYPE))
    }
}

/// `c_enum!(RustEnum as CType { CONSTANT => RustEnum::Variant, ... })`: implements
/// [`CEnum`] for `RustEnum` from the listed constants (which must be in scope).
macro_rules! c_enum {
    ($rust:ty as $c_type:ident { $($constant:ident => $variant:expr),+ $(,)? }) => {
        impl $crate::ffi::enums::CEnum for $rust {
            const C_TYPE: &'static str = stringify!($c_type);
            const VALUES: &'static [(&'static str, u32, Self)] = &[$((stringify!($constant), $constant, $variant)),+];
        }
    };
}
pub(crate) use c_enum;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::SurfaceModel;
    use crate::ffi::status::SC_ERROR_INVALID_ARGUMENT;
    use crate::ffi::{SC_ELASTIC_NEO_HOOKEAN, SC_ELASTIC_STABLE_NEO_HOOKEAN, SC_SURFACE_POLYGONAL, SC_SURFACE_SMOOTH};
    use crate::world::ElasticModel;

    /// Every variant round-trips through its constant, and the table covers each constant
    /// once (a variant added without its constant would panic in `to_c`).
    #[test]
    fn every_variant_round_trips() {
        for &(name, value, variant) in ElasticModel::VALUES {
            assert_eq!(ElasticModel::from_c(value, "m").unwrap(), variant);
            assert_eq!((variant.to_c(), variant.c_name()), (value, name));
        }
        assert_eq!(ElasticModel::NeoHookean.to_c(), SC_ELASTIC_NEO_HOOKEAN);
        assert_eq!(ElasticModel::StableNeoHookean.c_name(), "SC_ELASTIC_STABLE_NEO_HOOKEAN");
        assert_eq!(ElasticModel::StableNeoHookean.to_c(), SC_ELASTIC_STABLE_NEO_HOOKEAN);
        assert_eq!(SurfaceModel::Polygonal.to_c(), SC_SURFACE_POLYGONAL);
        assert_eq!(SurfaceModel::from_c(SC_SURFACE_SMOOTH, "s").unwrap(), SurfaceModel::Smooth);
    }

    #[test]
    fn unknown_values_name_the_argument_and_every_valid_value() {
        let e = SurfaceModel::from_c(7, "def->surface").unwrap_err();
        assert_eq!(e.status, SC_ERROR_INVALID_ARGUMENT);
        assert_eq!(
            e.message,
            "def->surface = 7 is not an ScSurfaceModel (SC_SURFACE_SMOOTH = 0, SC_SURFACE_POLYGONAL = 1)"
        );
        assert!(ElasticModel::from_c(u32::MAX, "def->model").is_err());
    }
}
