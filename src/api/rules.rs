//! Cross-field rules: what a request that satisfies its JSON Schema can
//! still break. Each rule has a stable name, its own problem type
//! (`urn:vibration-service:problem:<name>`), and is listed in the
//! description and the `x-rules` extension of every operation that
//! applies it. A 422 of any other type means the request broke its
//! schema.

use crate::solver::Condition;

macro_rules! rules {
    ($($rule:ident = $name:literal, $title:literal: $statement:literal;)*) => {
        /// A cross-field rule.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum Rule {
            $(#[doc = $statement] $rule,)*
        }

        impl Rule {
            /// Every rule, in the order of this table.
            pub const ALL: &[Rule] = &[$(Rule::$rule,)*];

            /// The stable name (the problem type's last part).
            pub fn name(self) -> &'static str {
                match self { $(Rule::$rule => $name,)* }
            }

            /// The problem's title.
            pub fn title(self) -> &'static str {
                match self { $(Rule::$rule => $title,)* }
            }

            /// What the rule requires.
            pub fn statement(self) -> &'static str {
                match self { $(Rule::$rule => $statement,)* }
            }
        }
    };
}

rules! {
    Sizes = "sizes", "Sizes disagree":
        "Lists that describe one thing agree in size: every matrix is n×n for one n, every per-DOF list (forces, phases, initial conditions, modal damping) has n entries, parallel arrays (instants and samples, frequencies and values, real and imaginary parts) have equal lengths.";
    Indices = "indices", "An index is out of range":
        "Every DOF index (a spring's ends, an output) is below the model's number of DOFs, a spring joins two different DOFs, and `modes` is at most the number of DOFs.";
    Order = "order", "Values are out of order":
        "Ranges and grids run forward: q_min < q_max, and instants and frequencies increase strictly.";
    Cost = "cost", "The request asks for too much":
        "The work and the answer a request asks for stay within the service's limits: products of sizes (outputs × frequencies, DOFs × samples, modes × DOFs), the fill of a sparse factor (--memory-budget-bytes), an expression scan's steps, and the answer's size (--max-answer-bytes).";
    Resonance = "undamped-resonance", "No steady state":
        "An undamped many-DOF system is not driven exactly at one of its natural frequencies (it has no steady state there; a single DOF answers its resonant growth instead).";
    Singular = "singular-matrix", "A matrix is singular":
        "A matrix that must be inverted (the mass matrix, the dynamic stiffness at a frequency) is not singular.";
    Finite = "finite-result", "The result overflows":
        "Every result is a finite double: inputs whose answer overflows (a near-resonant amplitude, a product of extreme values) are refused.";
    Excitation = "excitation", "The excitation does not fit the system":
        "A force on a system in the modal form needs its stiffness, and a rotor's mass is at most the machine's mass k/ωn².";
    Load = "load", "The load does not fit the request":
        "A load in time fits its request: a built-in or periodic load comes with a `time` grid (a record's own instants are the default), a record gives exactly one of `time_s` and `sample_rate`, a periodic load has no initial conditions, distinct harmonics and (as a base acceleration) no mean, and acts on one DOF; a force on many DOFs gives its `distribution`.";
    Expression = "expression", "An expression cannot be used":
        "Expressions parse, name only the coordinate, the parameters, functions and constants, and give a(q₀) > 0 and a finite V″ at every equilibrium; parameter names are not the coordinate's.";
    Constraints = "constraints", "The system is over-constrained":
        "A system has no more constraints than coordinates, and each joint exists in the chosen dimension.";
    Data = "data", "The data do not show it":
        "Measured data show what is identified from them: enough samples, an oscillation, a peak inside the band, stable poles.";
    Design = "design", "No design meets the requirements":
        "A design's requirements admit a solution (a magnification above 1 that finite damping can meet, a limit the peak condition does not already imply).";
    Domain = "domain", "Outside the formulas' domain":
        "The inputs together lie in the domain of the formulas and methods used (the detail names the bound).";
    Convergence = "not-converged", "The computation did not converge":
        "The iterative eigensolvers converge on the model (they do on every physical model the limits allow; a report is welcome when they do not).";
}

/// A rule is written as its name.
impl serde::Serialize for Rule {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl Rule {
    /// The problem type URI of this rule.
    pub fn type_uri(self) -> String {
        format!("urn:vibration-service:problem:{}", self.name())
    }
}

impl From<Condition> for Rule {
    fn from(c: Condition) -> Self {
        match c {
            Condition::Sizes => Rule::Sizes,
            Condition::Order => Rule::Order,
            Condition::Cost => Rule::Cost,
            Condition::Data => Rule::Data,
            Condition::Expression => Rule::Expression,
            Condition::Design => Rule::Design,
            Condition::Constraints => Rule::Constraints,
            Condition::Domain => Rule::Domain,
            Condition::Excitation => Rule::Excitation,
        }
    }
}

/// The rules each operation applies, by path.
pub fn of(path: &str) -> &'static [Rule] {
    use Rule::*;
    const MODEL: &[Rule] = &[Sizes, Indices, Cost, Singular, Domain, Convergence, Finite];
    const MDOF: &[Rule] = &[
        Sizes,
        Indices,
        Order,
        Cost,
        Singular,
        Resonance,
        Domain,
        Convergence,
        Finite,
    ];
    const SDOF: &[Rule] = &[Order, Cost, Domain, Finite];
    const FORCED: &[Rule] = &[Excitation, Order, Cost, Domain, Finite];
    const MEASURED: &[Rule] = &[Sizes, Order, Cost, Data, Domain, Convergence, Finite];
    match path {
        "/v1/sdof/properties" | "/v1/harmonic" => &[Domain, Finite],
        "/v1/sdof/free-response" => SDOF,
        "/v1/sdof/forced-response" | "/v1/sdof/sweep" => FORCED,
        "/v1/sdof/response" => &[
            Load, Excitation, Sizes, Order, Cost, Resonance, Domain, Finite,
        ],
        "/v1/mdof/response" => &[
            Load, Sizes, Indices, Order, Cost, Resonance, Singular, Domain, Finite,
        ],
        "/v1/sdof/linearize" => &[Expression, Order, Cost, Finite],
        "/v1/dof-count" => &[Constraints],
        "/v1/modal" => MODEL,
        "/v1/modal/mac" => &[Sizes, Data],
        "/v1/mdof/free-response" | "/v1/mdof/forced-response" | "/v1/mdof/sweep" => MDOF,
        "/v1/identify/free-decay"
        | "/v1/identify/half-power"
        | "/v1/identify/frf"
        | "/v1/signal/features" => MEASURED,
        "/v1/identify/frf-estimate" => &[Load, Sizes, Order, Cost, Data, Domain, Finite],
        "/v1/identify/operational" => {
            &[Load, Sizes, Order, Cost, Data, Domain, Convergence, Finite]
        }
        "/v1/spectrum/shock" | "/v1/spectrum/response" => &[Sizes, Order, Cost, Domain, Finite],
        "/v1/random/response" => &[
            Excitation,
            Load,
            Sizes,
            Indices,
            Order,
            Cost,
            Singular,
            Resonance,
            Domain,
            Convergence,
            Finite,
        ],
        "/v1/design/absorber" | "/v1/design/suspension" => &[Design, Domain, Convergence, Finite],
        _ => &[],
    }
}

/// The paragraph of an operation's description that lists its rules.
pub fn described(rules: &[Rule]) -> String {
    let mut out = String::from(
        "**Cross-field rules** (a 422 whose problem `type` is `urn:vibration-service:problem:` and the rule's name):\n",
    );
    for r in rules {
        out.push_str(&format!("- `{}`: {}\n", r.name(), r.statement()));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_slugs_and_every_condition_has_a_rule() {
        let mut names: Vec<&str> = Rule::ALL.iter().map(|r| r.name()).collect();
        assert!(
            names
                .iter()
                .all(|n| n.chars().all(|c| c.is_ascii_lowercase() || c == '-'))
        );
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), Rule::ALL.len());
        assert_eq!(Rule::from(Condition::Cost), Rule::Cost);
    }
}
