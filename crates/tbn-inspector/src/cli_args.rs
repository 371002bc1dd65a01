//! The command line's names for tangent methods and views: the ones `tbn-core` and
//! `tbn-render` define ([`TangentMethod::name`], [`View::name`]), offered to clap as its
//! possible values, so each name is written once.

use clap::ValueEnum;
use clap::builder::PossibleValue;
use tbn_core::{FaceWeighting, TangentMethod};
use tbn_render::View;

/// A tangent method on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MethodArg(pub TangentMethod);

/// Every method, as clap lists them (the order of [`TangentMethod::ALL`]).
const METHODS: [MethodArg; TangentMethod::ALL.len()] = {
    let mut out = [MethodArg(TangentMethod::Seed); TangentMethod::ALL.len()];
    let mut k = 0;
    while k < out.len() {
        out[k] = MethodArg(TangentMethod::ALL[k]);
        k += 1;
    }
    out
};

impl ValueEnum for MethodArg {
    fn value_variants<'a>() -> &'a [Self] {
        &METHODS
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        let value = PossibleValue::new(self.0.name()).help(self.0.about());
        // `lengyel` alone meant the angle weighting before the weightings had names.
        Some(if self.0 == TangentMethod::Lengyel(FaceWeighting::Angle) {
            value.alias("lengyel")
        } else {
            value
        })
    }
}

/// A renderer view on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ViewArg(pub View);

const VIEWS: [ViewArg; View::ALL.len()] = {
    let mut out = [ViewArg(View::Lit); View::ALL.len()];
    let mut k = 0;
    while k < out.len() {
        out[k] = ViewArg(View::ALL[k]);
        k += 1;
    }
    out
};

impl ValueEnum for ViewArg {
    fn value_variants<'a>() -> &'a [Self] {
        &VIEWS
    }

    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(self.0.name()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_method_and_view_parses_by_its_name() {
        for m in TangentMethod::ALL {
            assert_eq!(MethodArg::from_str(m.name(), false), Ok(MethodArg(m)));
        }
        assert_eq!(
            MethodArg::from_str("lengyel", false),
            Ok(MethodArg(TangentMethod::Lengyel(FaceWeighting::Angle)))
        );
        for v in View::ALL {
            assert_eq!(ViewArg::from_str(v.name(), false), Ok(ViewArg(v)));
        }
        assert!(ViewArg::from_str("hologram", false).is_err());
    }
}
