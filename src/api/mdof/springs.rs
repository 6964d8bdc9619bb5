//! The springs of a lumped model as sent: a list of spring objects, or a
//! table of columns (the form for large models), and their checks.

use serde::Deserialize;
use utoipa::ToSchema;

use crate::api::common::Count;
use crate::api::domain::MagnitudeValue;
use crate::api::mdof::input::DofIndexDoc;
use crate::api::rules::Rule;
use crate::http::validate::Check;
use crate::solver::mdof::model::Spring;

/// A spring (with an optional parallel dashpot) between two DOFs, or from one
/// DOF to the ground.
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(as = Spring)]
pub struct SpringInput {
    /// `[i, j]` between DOFs i and j (0-based, different), or `[i]` from DOF i
    /// to the ground.
    #[schema(value_type = Vec<DofIndexDoc>, min_items = 1, max_items = 2)]
    pub dofs: Vec<Count>,
    /// Stiffness k [N/m].
    pub stiffness: MagnitudeValue,
    /// Parallel dashpot c [N·s/m]; default 0.
    pub damping: Option<MagnitudeValue>,
}

/// Springs as columns: entry s of each column is spring s. The same springs
/// as a list of spring objects, in a few arrays (cheap to build from numpy,
/// and the columns of an Arrow request body).
#[derive(Debug, Clone, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SpringTable {
    /// The first DOF of each spring (0-based).
    #[schema(value_type = Vec<DofIndexDoc>, max_items = 1_000_000)]
    pub i: Vec<Count>,
    /// The second DOF of each spring (0-based, not its `i`), or null for a
    /// spring to the ground; default: every spring to the ground.
    #[schema(value_type = Option<Vec<Option<DofIndexDoc>>>, max_items = 1_000_000)]
    pub j: Option<Vec<Option<Count>>>,
    /// Stiffness k of each spring [N/m].
    #[schema(max_items = 1_000_000)]
    pub stiffness: Vec<MagnitudeValue>,
    /// Parallel dashpot c of each spring [N·s/m]; default 0.
    #[schema(max_items = 1_000_000)]
    pub damping: Option<Vec<MagnitudeValue>>,
}

/// The springs of a lumped model: a list of spring objects or a table.
#[derive(Debug, Clone)]
pub enum SpringsInput {
    List(Vec<SpringInput>),
    Table(SpringTable),
}

impl<'de> Deserialize<'de> for SpringsInput {
    /// An array is the list, an object the table; each parsed by its own
    /// type, so a bad entry is reported at its own path.
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::value::{MapAccessDeserializer, SeqAccessDeserializer};
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = SpringsInput;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a list of springs or a table of spring columns")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                seq: A,
            ) -> Result<Self::Value, A::Error> {
                Vec::deserialize(SeqAccessDeserializer::new(seq)).map(SpringsInput::List)
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<Self::Value, A::Error> {
                SpringTable::deserialize(MapAccessDeserializer::new(map)).map(SpringsInput::Table)
            }
        }
        d.deserialize_any(V)
    }
}

/// Springs and dashpots: a list of spring objects, or a table of columns;
/// at most --max-springs (1 000 000).
#[derive(Deserialize, ToSchema)]
#[serde(untagged)]
#[schema(as = Springs)]
pub enum SpringsDoc {
    List(SpringListDoc),
    Table(SpringTable),
}

/// One object per spring (at most --max-springs (1 000 000)).
#[derive(Deserialize, ToSchema)]
#[schema(as = SpringList, max_items = 1_000_000)]
pub struct SpringListDoc(pub Vec<SpringInput>);

/// One spring as sent: its DOF indices (one: to the ground), k and c, and
/// where it came from, for the pointers of its checks.
struct Given<'a> {
    dofs: [Option<usize>; 2],
    stiffness: f64,
    damping: f64,
    place: Place<'a>,
}

/// Where a spring's indices are: item s's `dofs` of the list at p, or row
/// s of the table's `i` and `j`. Its pointers are written out only for a
/// message.
enum Place<'a> {
    Item(&'a str, usize),
    Row(&'a str, usize),
}

impl Place<'_> {
    /// The pointer of index t of the spring's DOFs, or of them all.
    fn dofs(&self, t: Option<usize>) -> String {
        match (self, t) {
            (Place::Item(p, s), Some(t)) => format!("{p}/{s}/dofs/{t}"),
            (Place::Item(p, s), None) => format!("{p}/{s}/dofs"),
            (Place::Row(p, s), Some(0)) => format!("{p}/i/{s}"),
            (Place::Row(p, s), _) => format!("{p}/j/{s}"),
        }
    }
}

impl SpringsInput {
    /// How many springs there are (the table's `i`).
    pub fn len(&self) -> usize {
        match self {
            SpringsInput::List(l) => l.len(),
            SpringsInput::Table(t) => t.i.len(),
        }
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether any dashpot is not 0.
    pub fn has_damping(&self) -> bool {
        match self {
            SpringsInput::List(l) => l.iter().any(|s| s.damping.is_some_and(|c| c.get() != 0.0)),
            SpringsInput::Table(t) => t
                .damping
                .as_ref()
                .is_some_and(|c| c.iter().any(|c| c.get() != 0.0)),
        }
    }

    /// The springs of a model of `n` DOFs (pointer `p`, e.g.
    /// "/model/springs"): indices in range, two different DOFs or one, a
    /// table's columns as long as its `i`.
    pub fn check(&self, check: &mut Check, p: &str, n: usize) -> Vec<Spring> {
        let mut springs = Vec::with_capacity(self.len());
        match self {
            SpringsInput::List(list) => {
                for (s, sp) in list.iter().enumerate() {
                    let place = Place::Item(p, s);
                    let dofs = match sp.dofs.as_slice() {
                        [i] => [Some(i.0), None],
                        [i, j] => [Some(i.0), Some(j.0)],
                        _ => {
                            check.fail(
                                place.dofs(None),
                                "one index (to the ground) or two (between DOFs)",
                            );
                            continue;
                        }
                    };
                    let given = Given {
                        dofs,
                        stiffness: sp.stiffness.get(),
                        damping: sp.damping.map_or(0.0, MagnitudeValue::get),
                        place,
                    };
                    springs.extend(given.check(check, n));
                }
            }
            SpringsInput::Table(t) => {
                if !table_sizes(t, check, p) {
                    return springs;
                }
                for (s, i) in t.i.iter().enumerate() {
                    let given = Given {
                        dofs: [Some(i.0), t.j.as_ref().and_then(|j| j[s].map(|j| j.0))],
                        stiffness: t.stiffness[s].get(),
                        damping: t.damping.as_ref().map_or(0.0, |c| c[s].get()),
                        place: Place::Row(p, s),
                    };
                    springs.extend(given.check(check, n));
                }
            }
        }
        springs
    }
}

/// Whether every column of the table is as long as its `i`.
fn table_sizes(t: &SpringTable, check: &mut Check, p: &str) -> bool {
    let n = t.i.len();
    let columns = [
        ("j", t.j.as_ref().map(Vec::len)),
        ("stiffness", Some(t.stiffness.len())),
        ("damping", t.damping.as_ref().map(Vec::len)),
    ];
    for (name, len) in columns {
        if let Some(len) = len.filter(|&len| len != n) {
            check.rule(
                Rule::Sizes,
                format!("{p}/{name}"),
                format!("needs one entry per spring (`i` has {n}), got {len}"),
            );
        }
    }
    check.is_ok()
}

impl Given<'_> {
    /// The spring, if its indices are below `n` and not the same DOF twice.
    fn check(&self, check: &mut Check, n: usize) -> Option<Spring> {
        let mut ok = true;
        for (t, i) in self.dofs.iter().enumerate() {
            if let Some(i) = i.filter(|&i| i >= n) {
                check.rule(
                    Rule::Indices,
                    self.place.dofs(Some(t)),
                    format!("DOF {i} is out of range: the model has {n} DOFs (0-based)"),
                );
                ok = false;
            }
        }
        let [Some(i), j] = self.dofs else {
            return None;
        };
        if j == Some(i) {
            check.rule(
                Rule::Indices,
                self.place.dofs(None),
                "a spring joins two different DOFs (use one index for the ground)",
            );
            return None;
        }
        ok.then_some(Spring {
            i,
            j,
            stiffness: self.stiffness,
            damping: self.damping,
        })
    }
}
