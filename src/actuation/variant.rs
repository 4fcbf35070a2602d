//! The inertia variants of the impact map and a value per variant.
//!
//! The impact map (eqs 9–16) is evaluated with one of three joint-space inertias `M_θ`: the link
//! inertia `M(q)` alone (ref. \[1\]), `M(q) + B_ρ` (the physical motor inertia, eq 3) or `M(q) + B_θ`
//! (the apparent motor inertia under the torque loop, eq 5). The variant belongs with the actuator
//! parameters, which give its diagonal ([`ActuatorParams::motor_inertia`](super::ActuatorParams::motor_inertia)).

use serde::{Deserialize, Serialize};

/// Which inertia the impact map uses as `M_θ` in eqs (9)–(16).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default, Hash)]
#[serde(rename_all = "snake_case")]
pub enum InertiaVariant {
    /// `M(q)`: the link-side inertia only (the earlier rigid predictor, ref. \[1\]).
    Link,
    /// `M(q) + B_ρ`: with the physical motor inertia.
    #[serde(rename = "rho")]
    MotorRho,
    /// `M(q) + B_θ`: with the apparent motor inertia under torque control (the paper's).
    #[default]
    #[serde(rename = "theta")]
    MotorTheta,
}

impl InertiaVariant {
    /// All three variants, in the order `M`, `M + B_ρ`, `M + B_θ`.
    pub const ALL: [InertiaVariant; 3] = [
        InertiaVariant::Link,
        InertiaVariant::MotorRho,
        InertiaVariant::MotorTheta,
    ];

    /// Short name: `link`, `rho`, `theta`.
    pub fn name(self) -> &'static str {
        match self {
            InertiaVariant::Link => "link",
            InertiaVariant::MotorRho => "rho",
            InertiaVariant::MotorTheta => "theta",
        }
    }

    /// Parse `link`, `rho` or `theta`.
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|v| v.name() == s)
    }
}

/// One value per inertia variant, indexed by [`InertiaVariant`] (`values[InertiaVariant::MotorTheta]`).
/// Serialises as `{ "link": …, "rho": …, "theta": … }`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct PerVariant<T> {
    /// `M`.
    pub link: T,
    /// `M + B_ρ`.
    pub rho: T,
    /// `M + B_θ`.
    pub theta: T,
}

impl<T> PerVariant<T> {
    /// Build from a function of the variant (called in the order of [`InertiaVariant::ALL`]).
    pub fn from_fn(mut f: impl FnMut(InertiaVariant) -> T) -> Self {
        Self {
            link: f(InertiaVariant::Link),
            rho: f(InertiaVariant::MotorRho),
            theta: f(InertiaVariant::MotorTheta),
        }
    }

    /// Build from a fallible function of the variant; the first error is returned.
    pub fn try_from_fn<E>(mut f: impl FnMut(InertiaVariant) -> Result<T, E>) -> Result<Self, E> {
        Ok(Self {
            link: f(InertiaVariant::Link)?,
            rho: f(InertiaVariant::MotorRho)?,
            theta: f(InertiaVariant::MotorTheta)?,
        })
    }

    /// Map every value.
    pub fn map<U>(&self, mut f: impl FnMut(InertiaVariant, &T) -> U) -> PerVariant<U> {
        PerVariant::from_fn(|v| f(v, &self[v]))
    }

    /// `(variant, value)` pairs in the order of [`InertiaVariant::ALL`].
    pub fn iter(&self) -> impl Iterator<Item = (InertiaVariant, &T)> {
        InertiaVariant::ALL.into_iter().map(move |v| (v, &self[v]))
    }
}

impl<T> std::ops::Index<InertiaVariant> for PerVariant<T> {
    type Output = T;
    fn index(&self, v: InertiaVariant) -> &T {
        match v {
            InertiaVariant::Link => &self.link,
            InertiaVariant::MotorRho => &self.rho,
            InertiaVariant::MotorTheta => &self.theta,
        }
    }
}

impl<T> std::ops::IndexMut<InertiaVariant> for PerVariant<T> {
    fn index_mut(&mut self, v: InertiaVariant) -> &mut T {
        match v {
            InertiaVariant::Link => &mut self.link,
            InertiaVariant::MotorRho => &mut self.rho,
            InertiaVariant::MotorTheta => &mut self.theta,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn per_variant_index_matches_fields() {
        let p = PerVariant::from_fn(|v| v.name());
        assert_eq!(p[InertiaVariant::Link], "link");
        assert_eq!(p[InertiaVariant::MotorRho], "rho");
        assert_eq!(p[InertiaVariant::MotorTheta], "theta");
        let names: Vec<_> = p.iter().map(|(v, n)| (v.name(), *n)).collect();
        assert_eq!(
            names,
            [("link", "link"), ("rho", "rho"), ("theta", "theta")]
        );
        assert_eq!(
            serde_json::to_string(&p).unwrap(),
            r#"{"link":"link","rho":"rho","theta":"theta"}"#
        );
    }
}
