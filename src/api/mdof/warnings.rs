//! The words of the solver's modal warnings, as the answers give them.

use crate::solver::mdof::modal::ModalWarning;

/// The sentence of a warning in an answer's `warnings`.
pub fn worded(w: &ModalWarning) -> String {
    match w {
        ModalWarning::IndefiniteMass => {
            "the mass matrix is not positive definite: general eigensolver used".into()
        }
        ModalWarning::Flutter { pairs } => format!(
            "{pairs} complex eigenvalue pair(s) of M⁻¹K: those modes are unstable (flutter); their shapes are the real part of the rotated complex eigenvector"
        ),
        ModalWarning::Repeated {
            first,
            last,
            eigenvalue,
            orthonormal,
        } => {
            let basis = if *orthonormal {
                "an M-orthonormal basis of the eigenspace is returned"
            } else {
                "the shapes span the eigenspace"
            };
            format!("modes {first}–{last} share the eigenvalue {eigenvalue:.6e} (repeated): {basis}")
        }
        ModalWarning::Defective { eigenvalue } => format!(
            "the eigenvalue {:.6e}{:+.6e}i is defective (its eigenvectors coincide): a modal expansion fails there; time responses use the matrix exponential",
            eigenvalue.re, eigenvalue.im
        ),
        ModalWarning::RepeatedState { eigenvalue } => format!(
            "the state eigenvalue {:.6e}{:+.6e}i is repeated",
            eigenvalue.re, eigenvalue.im
        ),
        ModalWarning::Overdamped => "some eigenvalues are real (overdamped, non-oscillatory): they are reported with their decay rate and no frequency".into(),
    }
}

/// Every warning of `ws`, worded.
pub fn all_worded(ws: &[ModalWarning]) -> Vec<String> {
    ws.iter().map(worded).collect()
}
