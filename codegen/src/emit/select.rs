//! Which functions a robot module gets ([`FunctionSet`]) and which runtime
//! traits that makes it implement ([`RuntimeTrait`]).
//!
//! The primal functions behind `Robot` are always compiled (they are small
//! and every other trait builds on `Robot`); the rest are chosen. A trait is
//! implemented iff all of its functions and those of its supertraits are in
//! the set; a set that selects part of a trait is refused
//! ([`FunctionSet::check`]) rather than silently grown, so that what a build
//! compiles is what it asked for; [`FunctionSet::complete`] adds what is
//! missing on request.

use crate::compile::functions::Function;
use std::fmt;
use std::str::FromStr;

/// A runtime trait a generated robot can implement.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RuntimeTrait {
    /// `Robot`: the primal dynamics (always implemented).
    Robot,
    /// `RneaDerivatives`: `rnea_derivatives`.
    RneaDerivatives,
    /// `MrneacDerivatives`: `mrneac_grad`, `mrneac_hess`.
    MrneacDerivatives,
    /// `Derivatives`: the union of the two above (a blanket impl, no
    /// functions of its own).
    Derivatives,
    /// `TaskSpace`: `task_kinematics`, `task_hess`.
    TaskSpace,
    /// `ResidualDerivatives` (`: Derivatives + TaskSpace`):
    /// `contact_id_derivatives`, `impact_derivatives`, `impact_hess`.
    ResidualDerivatives,
}

impl RuntimeTrait {
    /// Every trait, supertraits first.
    pub const ALL: [RuntimeTrait; 6] = [
        RuntimeTrait::Robot,
        RuntimeTrait::RneaDerivatives,
        RuntimeTrait::MrneacDerivatives,
        RuntimeTrait::Derivatives,
        RuntimeTrait::TaskSpace,
        RuntimeTrait::ResidualDerivatives,
    ];

    /// The trait's name in `rbdgen_runtime`.
    pub fn name(self) -> &'static str {
        match self {
            RuntimeTrait::Robot => "Robot",
            RuntimeTrait::RneaDerivatives => "RneaDerivatives",
            RuntimeTrait::MrneacDerivatives => "MrneacDerivatives",
            RuntimeTrait::Derivatives => "Derivatives",
            RuntimeTrait::TaskSpace => "TaskSpace",
            RuntimeTrait::ResidualDerivatives => "ResidualDerivatives",
        }
    }

    /// The trait whose method `f` is.
    pub fn of(f: Function) -> RuntimeTrait {
        match f {
            Function::Rnea
            | Function::Bias
            | Function::Crba
            | Function::ContactJacobian
            | Function::ContactDrift
            | Function::ContactPositions
            | Function::Mrneac => RuntimeTrait::Robot,
            Function::RneaDerivatives => RuntimeTrait::RneaDerivatives,
            Function::MrneacGrad | Function::MrneacHess => RuntimeTrait::MrneacDerivatives,
            Function::TaskKinematics | Function::TaskHess => RuntimeTrait::TaskSpace,
            Function::ContactIdDerivatives | Function::ImpactDerivatives | Function::ImpactHess => {
                RuntimeTrait::ResidualDerivatives
            }
        }
    }

    /// The trait's own functions, in emission order.
    pub fn functions(self) -> impl Iterator<Item = Function> {
        Function::ALL
            .into_iter()
            .filter(move |&f| RuntimeTrait::of(f) == self)
    }

    /// The direct supertraits.
    pub fn supertraits(self) -> &'static [RuntimeTrait] {
        match self {
            RuntimeTrait::Robot => &[],
            RuntimeTrait::RneaDerivatives
            | RuntimeTrait::MrneacDerivatives
            | RuntimeTrait::TaskSpace => &[RuntimeTrait::Robot],
            RuntimeTrait::Derivatives => &[
                RuntimeTrait::RneaDerivatives,
                RuntimeTrait::MrneacDerivatives,
            ],
            RuntimeTrait::ResidualDerivatives => {
                &[RuntimeTrait::Derivatives, RuntimeTrait::TaskSpace]
            }
        }
    }

    /// The functions the trait needs: its own and its supertraits'.
    pub fn needs(self) -> FunctionSet {
        let mut set = FunctionSet::primal();
        set.insert_trait(self);
        set
    }
}

impl fmt::Display for RuntimeTrait {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Why a function selection was refused.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SelectionError {
    /// A name that is no compiled function.
    #[error("unknown function '{name}'; valid: {}", valid_names())]
    Unknown {
        /// The name given.
        name: String,
    },
    /// Selected functions whose traits need functions that were not selected.
    #[error(
        "{}: add {} to the selection, or drop {}",
        .gaps.iter().map(|g| format!("{} of trait {} needs {}", g.selected, g.runtime_trait, g.missing)).collect::<Vec<_>>().join("; "),
        .missing,
        .selected
    )]
    Incomplete {
        /// Each trait left incomplete.
        gaps: Vec<TraitGap>,
        /// The selected functions whose traits are incomplete.
        selected: FunctionSet,
        /// Everything those traits still need.
        missing: FunctionSet,
    },
}

/// A trait some of whose functions were selected, but not all it needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TraitGap {
    /// The trait.
    pub runtime_trait: RuntimeTrait,
    /// Its own functions that were selected.
    pub selected: FunctionSet,
    /// What it needs (its own functions and its supertraits') that was not.
    pub missing: FunctionSet,
}

fn valid_names() -> String {
    Function::ALL
        .iter()
        .map(|f| f.name())
        .collect::<Vec<_>>()
        .join(", ")
}

fn names(set: &FunctionSet) -> String {
    set.iter().map(|f| f.name()).collect::<Vec<_>>().join(", ")
}

/// A set of compiled functions, always holding the primal functions behind
/// `Robot`. Iterates in emission order ([`Function::ALL`]).
///
/// ```
/// use rbdgen_codegen::{Function, FunctionSet, RuntimeTrait};
/// let set = FunctionSet::new([Function::RneaDerivatives]);
/// assert!(set.contains(Function::Rnea) && set.contains(Function::RneaDerivatives));
/// assert!(set.implements(RuntimeTrait::RneaDerivatives));
/// assert!(!set.implements(RuntimeTrait::MrneacDerivatives));
/// let by_name: FunctionSet = "rnea,rnea_derivatives".parse().unwrap();
/// assert_eq!(by_name, set);
/// ```
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct FunctionSet {
    /// Bit `i`: `Function::ALL[i]`.
    bits: u32,
}

const _: () = assert!(Function::ALL.len() <= 32, "FunctionSet holds 32 functions");

fn bit(f: Function) -> u32 {
    let i = Function::ALL
        .iter()
        .position(|&g| g == f)
        .expect("Function::ALL lists every function");
    1 << i
}

impl FunctionSet {
    /// Every function (the default: a module implementing every trait).
    pub fn all() -> Self {
        Self::from_iter_raw(Function::ALL)
    }

    /// The primal functions behind `Robot` alone.
    pub fn primal() -> Self {
        Self::from_iter_raw(RuntimeTrait::Robot.functions())
    }

    /// The primal functions and `functions` (unchecked: see [`Self::check`]).
    pub fn new(functions: impl IntoIterator<Item = Function>) -> Self {
        let mut set = Self::primal();
        set.bits |= Self::from_iter_raw(functions).bits;
        set
    }

    fn from_iter_raw(functions: impl IntoIterator<Item = Function>) -> Self {
        FunctionSet {
            bits: functions.into_iter().fold(0, |b, f| b | bit(f)),
        }
    }

    /// Parses comma-separated [`Function::name`]s (`"rnea,rnea_derivatives"`;
    /// spaces around names are ignored, `all` means every function). The
    /// result holds the primal functions too; it is not checked for
    /// completeness.
    pub fn parse_names(names: &str) -> Result<Self, SelectionError> {
        let mut set = Self::primal();
        for name in names.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            if name == "all" {
                set = Self::all();
                continue;
            }
            let f = Function::parse(name).ok_or_else(|| SelectionError::Unknown {
                name: name.to_string(),
            })?;
            set.bits |= bit(f);
        }
        Ok(set)
    }

    /// Whether `f` is in the set.
    pub fn contains(&self, f: Function) -> bool {
        self.bits & bit(f) != 0
    }

    /// Whether every function is in the set.
    pub fn is_all(&self) -> bool {
        *self == Self::all()
    }

    /// The functions, in emission order.
    pub fn iter(&self) -> impl Iterator<Item = Function> + '_ {
        Function::ALL.into_iter().filter(|&f| self.contains(f))
    }

    /// The functions not in the set, in emission order.
    pub fn missing(&self) -> FunctionSet {
        FunctionSet {
            bits: Self::all().bits & !self.bits,
        }
    }

    /// The functions of `self` that `other` lacks.
    fn missing_from(&self, other: FunctionSet) -> FunctionSet {
        FunctionSet {
            bits: self.bits & !other.bits,
        }
    }

    /// Whether the module implements `t`: all the functions it needs are in
    /// the set.
    pub fn implements(&self, t: RuntimeTrait) -> bool {
        t.needs().missing_from(*self).bits == 0
    }

    fn insert_trait(&mut self, t: RuntimeTrait) {
        self.bits |= Self::from_iter_raw(t.functions()).bits;
        for &s in t.supertraits() {
            self.insert_trait(s);
        }
    }

    /// The set grown so that every trait it touches is implemented (every
    /// function the selected functions' traits need is added).
    pub fn complete(self) -> Self {
        let mut set = self;
        for f in self.iter() {
            set.insert_trait(RuntimeTrait::of(f));
        }
        set
    }

    /// `Ok` iff every selected function's trait is implemented, i.e. no
    /// function would be compiled without a trait to call it through.
    pub fn check(&self) -> Result<(), SelectionError> {
        let none = FunctionSet { bits: 0 };
        let (mut selected, mut missing) = (none, none);
        let mut gaps = Vec::new();
        for t in RuntimeTrait::ALL {
            let chosen = FunctionSet {
                bits: Self::from_iter_raw(t.functions()).bits & self.bits,
            };
            let lacks = t.needs().missing_from(*self);
            if chosen.bits != 0 && lacks.bits != 0 {
                selected.bits |= chosen.bits;
                missing.bits |= lacks.bits;
                gaps.push(TraitGap {
                    runtime_trait: t,
                    selected: chosen,
                    missing: lacks,
                });
            }
        }
        if gaps.is_empty() {
            Ok(())
        } else {
            Err(SelectionError::Incomplete {
                gaps,
                selected,
                missing,
            })
        }
    }
}

impl Default for FunctionSet {
    fn default() -> Self {
        Self::all()
    }
}

impl fmt::Debug for FunctionSet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_set()
            .entries(self.iter().map(|g| g.name()))
            .finish()
    }
}

impl fmt::Display for FunctionSet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&names(self))
    }
}

impl FromStr for FunctionSet {
    type Err = SelectionError;
    fn from_str(s: &str) -> Result<Self, SelectionError> {
        Self::parse_names(s)
    }
}

impl FromIterator<Function> for FunctionSet {
    /// The primal functions and the given ones.
    fn from_iter<I: IntoIterator<Item = Function>>(iter: I) -> Self {
        Self::new(iter)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn primal_all_and_traits() {
        assert_eq!(FunctionSet::primal().iter().count(), 7);
        assert!(FunctionSet::all().is_all());
        for t in RuntimeTrait::ALL {
            assert!(FunctionSet::all().implements(t), "{t}");
            assert_eq!(
                FunctionSet::primal().implements(t),
                t == RuntimeTrait::Robot,
                "{t}"
            );
        }
        assert!(RuntimeTrait::ResidualDerivatives.needs().is_all());
        let d = FunctionSet::new([
            Function::RneaDerivatives,
            Function::MrneacGrad,
            Function::MrneacHess,
        ]);
        assert!(d.implements(RuntimeTrait::Derivatives));
        assert!(!d.implements(RuntimeTrait::TaskSpace));
        assert_eq!(d.check(), Ok(()));
    }

    #[test]
    fn names_parse_and_unknown_lists_the_valid_ones() {
        let s: FunctionSet = " rnea , rnea_derivatives,".parse().unwrap();
        assert_eq!(s, FunctionSet::new([Function::RneaDerivatives]));
        assert_eq!("all".parse::<FunctionSet>(), Ok(FunctionSet::all()));
        let e = "rnea,hessian".parse::<FunctionSet>().unwrap_err();
        assert_eq!(
            e,
            SelectionError::Unknown {
                name: "hessian".into()
            }
        );
        let msg = e.to_string();
        assert!(msg.contains("'hessian'"), "{msg}");
        for f in Function::ALL {
            assert!(msg.contains(f.name()), "{msg}");
        }
    }

    #[test]
    fn part_of_a_trait_is_refused_naming_what_is_missing() {
        let s = FunctionSet::new([Function::RneaDerivatives, Function::MrneacGrad]);
        let e = s.check().unwrap_err();
        let msg = e.to_string();
        assert_eq!(
            msg,
            "mrneac_grad of trait MrneacDerivatives needs mrneac_hess: add mrneac_hess to the \
             selection, or drop mrneac_grad"
        );
        let c = s.complete();
        assert_eq!(c.check(), Ok(()));
        assert!(c.implements(RuntimeTrait::Derivatives));
        assert!(!c.contains(Function::TaskHess));
        // a residual function pulls in every trait below it
        let r = FunctionSet::new([Function::ImpactHess]);
        let SelectionError::Incomplete { missing, .. } = r.check().unwrap_err() else {
            panic!("not an incompleteness")
        };
        assert_eq!(
            missing,
            FunctionSet::all().missing_from(FunctionSet::new([Function::ImpactHess]))
        );
        assert!(r.complete().is_all());
    }
}
