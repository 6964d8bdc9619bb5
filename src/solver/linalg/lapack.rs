//! An optional LAPACK for the dense symmetric eigenproblems, loaded at run
//! time: OpenBLAS's (`libopenblas.so.0`, Debian's `libopenblas0-pthread`,
//! the library behind scipy's `eigh`) or any library exporting the Fortran
//! `dsygvd_` and `dsyevd_` with 32-bit integers.
//!
//! On 2 cores its `dsygvd` (Cholesky, `dsygst`, `dsytrd`, divide and
//! conquer on 2 threads) beats faer 0.24 from n ≈ [`LAPACK_FROM`]
//! (benches/mdof.rs, `dense_modal`); below that, and when no library is
//! found, faer does the work. The service never needs it to be correct.

use std::path::PathBuf;
use std::sync::OnceLock;

use libloading::Library;
use nalgebra::DMatrix;

use super::Eigenpairs;

/// Size from which the symmetric eigenproblems go to LAPACK when loaded.
pub const LAPACK_FROM: usize = 300;

/// Largest order for which LAPACK's workspace (2n² + 6n + 1 entries) stays
/// within its 32-bit integers; faer takes anything larger.
const LAPACK_UP_TO: usize = 30_000;

/// The LAPACK to use for an n × n problem, if any.
pub fn for_order(n: usize) -> Option<&'static Lapack> {
    (LAPACK_FROM..=LAPACK_UP_TO)
        .contains(&n)
        .then(get)
        .flatten()
}

/// Which LAPACK to load.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Choice {
    /// OpenBLAS when the system has it, else none.
    Auto,
    /// None: faer only.
    Off,
    /// This shared library, or an error at start-up.
    Path(PathBuf),
}

impl std::str::FromStr for Choice {
    type Err = std::convert::Infallible;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match s {
            "auto" | "" => Choice::Auto,
            "off" | "none" | "faer" => Choice::Off,
            path => Choice::Path(path.into()),
        })
    }
}

impl std::fmt::Display for Choice {
    /// The flag's value that parses back to this choice.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Choice::Auto => f.write_str("auto"),
            Choice::Off => f.write_str("off"),
            Choice::Path(p) => write!(f, "{}", p.display()),
        }
    }
}

/// The library names tried by [`Choice::Auto`].
const AUTO_CANDIDATES: [&str; 2] = ["libopenblas.so.0", "libopenblas.so"];

/// Fortran `dsygvd_(itype, jobz, uplo, n, a, lda, b, ldb, w, work, lwork,
/// iwork, liwork, info)` plus gfortran's hidden lengths of the two strings.
type Dsygvd = unsafe extern "C" fn(
    *const i32,
    *const u8,
    *const u8,
    *const i32,
    *mut f64,
    *const i32,
    *mut f64,
    *const i32,
    *mut f64,
    *mut f64,
    *const i32,
    *mut i32,
    *const i32,
    *mut i32,
    usize,
    usize,
);

/// Fortran `dsyevd_(jobz, uplo, n, a, lda, w, work, lwork, iwork, liwork,
/// info)` plus the hidden string lengths.
type Dsyevd = unsafe extern "C" fn(
    *const u8,
    *const u8,
    *const i32,
    *mut f64,
    *const i32,
    *mut f64,
    *mut f64,
    *const i32,
    *mut i32,
    *const i32,
    *mut i32,
    usize,
    usize,
);

/// A loaded LAPACK: the two routines and where they came from.
pub struct Lapack {
    dsygvd: Dsygvd,
    dsyevd: Dsyevd,
    /// The file name it was loaded from.
    pub name: String,
    _library: Library,
}

static LOADED: OnceLock<Option<Lapack>> = OnceLock::new();

/// Loads the chosen LAPACK once per process (later calls keep the first
/// choice) and says which one is in use; an explicit path that cannot be
/// loaded is an error.
pub fn init(choice: &Choice) -> Result<Option<&'static str>, String> {
    let mut failure = None;
    let loaded = LOADED.get_or_init(|| match load(choice) {
        Ok(l) => l,
        Err(e) => {
            failure = Some(e);
            None
        }
    });
    match failure {
        Some(e) => Err(e),
        None => Ok(loaded.as_ref().map(|l| l.name.as_str())),
    }
}

/// The LAPACK in use, loading [`Choice::Auto`] if [`init`] was not called.
pub fn get() -> Option<&'static Lapack> {
    LOADED
        .get_or_init(|| load(&Choice::Auto).ok().flatten())
        .as_ref()
}

fn load(choice: &Choice) -> Result<Option<Lapack>, String> {
    match choice {
        Choice::Off => Ok(None),
        Choice::Auto => Ok(AUTO_CANDIDATES.iter().find_map(|n| open(n).ok())),
        Choice::Path(p) => open(&p.to_string_lossy()).map(Some),
    }
}

fn open(name: &str) -> Result<Lapack, String> {
    let err = |e: libloading::Error| format!("cannot load LAPACK from {name}: {e}");
    let missing = |symbol: &'static str| {
        move |e: libloading::Error| format!("{name} has no {symbol} (not a LAPACK?): {e}")
    };
    // SAFETY: loading runs the library's initialisers; OpenBLAS's start its
    // thread pool and nothing else. The symbols are LAPACK's reference
    // interface, whose signatures are the types above.
    unsafe {
        let library = Library::new(name).map_err(err)?;
        let dsygvd = *library
            .get::<Dsygvd>(b"dsygvd_\0")
            .map_err(missing("dsygvd_"))?;
        let dsyevd = *library
            .get::<Dsyevd>(b"dsyevd_\0")
            .map_err(missing("dsyevd_"))?;
        Ok(Lapack {
            dsygvd,
            dsyevd,
            name: name.to_owned(),
            _library: library,
        })
    }
}

/// Outcome of one LAPACK call: its `info`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Failure {
    /// `info` in 1 ..= n (or < 0): the divide and conquer did not converge.
    NoConvergence,
    /// `info` > n (`dsygvd`): the mass matrix is not positive definite.
    NotPositiveDefinite,
    /// n > [`LAPACK_UP_TO`]: not called.
    TooLarge,
}

impl Lapack {
    /// K x = λ M x for symmetric K and positive definite M (`dsygvd`,
    /// itype 1, lower triangles): eigenvalues ascending and X with
    /// XᵀMX = I, XᵀKX = Λ.
    pub fn sym_gen_eigen(&self, k: &DMatrix<f64>, m: &DMatrix<f64>) -> Result<Eigenpairs, Failure> {
        let n = dim(k)?;
        let (mut x, mut b) = (k.clone(), m.clone());
        let mut w = vec![0.0; k.nrows()];
        let (x_ptr, b_ptr, w_ptr) = (x.as_mut_ptr(), b.as_mut_ptr(), w.as_mut_ptr());
        query_then_call(n, |work, info| {
            // SAFETY: x, b are n × n column-major with leading dimension n,
            // w holds n values, and work/iwork hold lwork/liwork entries
            // (one each for the query, lwork = liwork = −1).
            unsafe {
                (self.dsygvd)(
                    &1,
                    b"V".as_ptr(),
                    b"L".as_ptr(),
                    &n,
                    x_ptr,
                    &n,
                    b_ptr,
                    &n,
                    w_ptr,
                    work.work.as_mut_ptr(),
                    &work.lwork,
                    work.iwork.as_mut_ptr(),
                    &work.liwork,
                    info,
                    1,
                    1,
                )
            }
        })?;
        Ok((w, x))
    }

    /// A = U diag(s) Uᵀ for symmetric A (`dsyevd`, lower triangle):
    /// eigenvalues ascending, U orthonormal.
    pub fn sym_eigen(&self, a: &DMatrix<f64>) -> Result<Eigenpairs, Failure> {
        let n = dim(a)?;
        let mut u = a.clone();
        let mut s = vec![0.0; a.nrows()];
        let (u_ptr, s_ptr) = (u.as_mut_ptr(), s.as_mut_ptr());
        query_then_call(n, |work, info| {
            // SAFETY: as in `sym_gen_eigen`.
            unsafe {
                (self.dsyevd)(
                    b"V".as_ptr(),
                    b"L".as_ptr(),
                    &n,
                    u_ptr,
                    &n,
                    s_ptr,
                    work.work.as_mut_ptr(),
                    &work.lwork,
                    work.iwork.as_mut_ptr(),
                    &work.liwork,
                    info,
                    1,
                    1,
                )
            }
        })?;
        Ok((s, u))
    }
}

/// A LAPACK routine run as LAPACK expects: a workspace query (lwork =
/// liwork = −1), then the call with the workspace it asked for; `call`
/// writes its `info`.
fn query_then_call(n: i32, mut call: impl FnMut(&mut Workspace, &mut i32)) -> Result<(), Failure> {
    let mut info = 0;
    let mut work = Workspace::query();
    call(&mut work, &mut info);
    let mut work = work.sized(n);
    call(&mut work, &mut info);
    outcome(info, n)
}

/// The matrix order as LAPACK's integer, for n ≤ [`LAPACK_UP_TO`] (so
/// that 1 + 6n + 2n² stays in range too).
fn dim(a: &DMatrix<f64>) -> Result<i32, Failure> {
    match i32::try_from(a.nrows()) {
        Ok(n) if a.nrows() <= LAPACK_UP_TO => Ok(n),
        _ => Err(Failure::TooLarge),
    }
}

/// `info` > n from `dsygvd` means M is not positive definite; any other
/// non-zero value (including a rejected argument, which would be a bug
/// here) is reported as no convergence rather than a panic.
fn outcome(info: i32, n: i32) -> Result<(), Failure> {
    match info {
        0 => Ok(()),
        i if i > n => Err(Failure::NotPositiveDefinite),
        _ => Err(Failure::NoConvergence),
    }
}

/// LAPACK's work arrays.
struct Workspace {
    work: Vec<f64>,
    lwork: i32,
    iwork: Vec<i32>,
    liwork: i32,
}

impl Workspace {
    /// The arrays for a workspace query (lwork = liwork = −1).
    fn query() -> Self {
        Workspace {
            work: vec![0.0],
            lwork: -1,
            iwork: vec![0],
            liwork: -1,
        }
    }

    /// The sizes the query returned, and at least the documented minimum
    /// for eigenvectors (lwork ≥ 1 + 6n + 2n², liwork ≥ 3 + 5n).
    fn sized(self, n: i32) -> Self {
        let lwork = (self.work[0] as i32).max(1 + 6 * n + 2 * n * n);
        let liwork = self.iwork[0].max(3 + 5 * n);
        Workspace {
            work: vec![0.0; lwork as usize],
            lwork,
            iwork: vec![0; liwork as usize],
            liwork,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn choices_parse_and_a_missing_library_is_an_error() {
        assert_eq!("auto".parse(), Ok(Choice::Auto));
        assert_eq!("off".parse(), Ok(Choice::Off));
        let missing: Choice = "/nonexistent/liblapack.so".parse().unwrap();
        assert_eq!(missing, Choice::Path("/nonexistent/liblapack.so".into()));
        assert!(load(&Choice::Off).unwrap().is_none());
        let err = load(&missing).err().unwrap();
        assert!(err.contains("/nonexistent/liblapack.so"), "{err}");
        // a library without the routines
        let err = load(&Choice::Path("libc.so.6".into())).err().unwrap();
        assert!(err.contains("dsygvd_"), "{err}");
    }

    #[test]
    fn only_mid_sized_problems_go_to_lapack() {
        assert!(for_order(LAPACK_FROM - 1).is_none());
        assert!(for_order(LAPACK_UP_TO + 1).is_none());
        assert_eq!(for_order(LAPACK_FROM).is_some(), get().is_some());
    }
}
