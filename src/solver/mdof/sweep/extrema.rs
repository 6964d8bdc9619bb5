//! Resonances and anti-resonances: grid extrema refined by Brent's method,
//! peaks between coarse grid points found from each mode's window, and the
//! undamped case (natural frequencies and sign changes) done exactly.

use super::grid::derivative;
use super::noise_floor::NoiseFloor;
use super::params::SweepParams;
use super::terms::{Term, ZERO};
use super::{Coefficients, Evaluator};
use crate::solver::linalg::C64;
use crate::solver::optimize::{bisect, brent};
use crate::solver::{Deadline, SolverResult, modulus};

/// A located resonance or anti-resonance of one output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extremum {
    /// Index into the outputs.
    pub output: usize,
    pub omega: f64,
    /// Amplitude there; `None` at an undamped resonance (infinite).
    pub amplitude: Option<f64>,
    /// The response here is rounding noise ([`noise`](SweepParams::noise)), not a
    /// physical peak or notch.
    pub at_noise: bool,
}

/// Resonances (interior maxima of |X|) and anti-resonances (interior
/// minima), each refined by Brent's method between the neighbouring
/// grid points; every oscillatory mode (or conjugate pole pair) is also a
/// candidate, searched within ωₙ(1 ± 3ζ), so a peak between coarse grid
/// points is found. For an undamped system the resonances are the natural
/// frequencies in the grid's range and the anti-resonances the sign changes
/// of the real response, found by bisection.
///
/// A window holding [`resolved`](SweepParams::resolved) grid points or more is left to the grid
/// search, which finds that peak anyway. Each output is evaluated through
/// [`Evaluator::output`] (partial fractions where the terms are
/// independent); the low-rank path searches on its complex modes when they
/// pay ([`Evaluator::for_refinement`]). The deadline is checked per output
/// and per window. A grid extremum whose three grid points are all
/// rounding noise ([`NoiseFloor`]) is reported at its grid point, marked
/// and unrefined: refining noise finds more noise (how many there are:
/// docs/BENCHMARKS.md).
pub fn extrema(
    eval: &Evaluator,
    omegas: &[f64],
    responses: &[Vec<Option<C64>>],
    p: i32,
    deadline: &Deadline,
) -> SolverResult<(Vec<Extremum>, Vec<Extremum>)> {
    let refined = eval.for_refinement(responses.len(), deadline)?;
    let search = match eval {
        Evaluator::Hessenberg {
            search: Some(s), ..
        } => s,
        _ => refined.as_ref().unwrap_or(eval),
    };
    search_extrema(eval, search, omegas, responses, p, deadline)
}

/// [`extrema`] with the grid's evaluator `eval` (its rounding-noise floor)
/// and `search` for the peak windows and the refinement. The outputs are
/// searched independently, on every CPU ([`each_output`]).
pub(super) fn search_extrema(
    eval: &Evaluator,
    search: &Evaluator,
    omegas: &[f64],
    responses: &[Vec<Option<C64>>],
    p: i32,
    deadline: &Deadline,
) -> SolverResult<(Vec<Extremum>, Vec<Extremum>)> {
    let mut sorted = omegas.to_vec();
    sorted.sort_by(f64::total_cmp);
    let (lo, hi) = omegas
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &w| {
            (a.min(w), b.max(w))
        });
    let floor = NoiseFloor::of(eval, omegas, responses, p, deadline)?;
    let grid = Grid {
        eval,
        search,
        omegas,
        sorted: &sorted,
        lo,
        hi,
        floor: &floor,
        p,
        deadline,
    };
    let found = each_output(responses.len(), |o| grid.output_extrema(o, &responses[o]))?;
    // grid extrema on rounding noise after the others, as they were found
    let (mut res, mut anti, mut noisy_res, mut noisy_anti) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for f in found {
        res.extend(f.res);
        anti.extend(f.anti);
        noisy_res.extend(f.noisy_res);
        noisy_anti.extend(f.noisy_anti);
    }
    for (e, peak) in res
        .iter_mut()
        .map(|e| (e, true))
        .chain(anti.iter_mut().map(|e| (e, false)))
    {
        e.at_noise = floor.covers(e, peak);
    }
    res.append(&mut noisy_res);
    anti.append(&mut noisy_anti);
    let key = |e: &Extremum| (e.output, e.omega);
    res.sort_by(|a, b| key(a).0.cmp(&key(b).0).then(a.omega.total_cmp(&b.omega)));
    anti.sort_by(|a, b| key(a).0.cmp(&key(b).0).then(a.omega.total_cmp(&b.omega)));
    Ok((res, anti))
}

/// `f(o)` for every output o < `count`, in order, on this thread and
/// scoped ones, one per CPU in all (`available_parallelism`), each taking
/// the next output from a shared counter (outputs differ in cost). The
/// first error wins; the others stop at their next output.
///
/// A worker process's share of the CPUs (`--workers`) bounds its BLAS and
/// rayon threads; this search spreads wider on purpose: alone it takes the
/// idle cores, and under load the threads of concurrent searches share the
/// cores by the scheduler (none spins).
pub(super) fn each_output<T: Send>(
    count: usize,
    f: impl Fn(usize) -> SolverResult<T> + Sync,
) -> SolverResult<Vec<T>> {
    use std::sync::Mutex;
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(count);
    if threads <= 1 {
        return (0..count).map(f).collect();
    }
    let next = AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    let slots: Vec<Mutex<Option<SolverResult<T>>>> = (0..count).map(|_| Mutex::new(None)).collect();
    let work = || {
        while !failed.load(Ordering::Relaxed) {
            let o = next.fetch_add(1, Ordering::Relaxed);
            if o >= count {
                break;
            }
            let r = f(o);
            failed.fetch_or(r.is_err(), Ordering::Relaxed);
            if let Ok(mut slot) = slots[o].lock() {
                *slot = Some(r);
            }
        }
    };
    std::thread::scope(|scope| {
        for _ in 1..threads {
            // a thread that cannot start (the memory budget) leaves its
            // outputs to the others
            let _ = std::thread::Builder::new().spawn_scoped(scope, work);
        }
        work();
    });
    let mut out = Vec::with_capacity(count);
    for slot in slots {
        match slot.into_inner().ok().flatten() {
            Some(r) => out.push(r?),
            // an output no thread reached: only after another's error
            None => continue,
        }
    }
    Ok(out)
}

/// What one output's search needs: the grid, its range and noise floor.
struct Grid<'a> {
    eval: &'a Evaluator,
    search: &'a Evaluator,
    omegas: &'a [f64],
    sorted: &'a [f64],
    lo: f64,
    hi: f64,
    floor: &'a NoiseFloor,
    p: i32,
    deadline: &'a Deadline,
}

/// One output's extrema; those on rounding noise apart.
#[derive(Default)]
struct Found {
    res: Vec<Extremum>,
    anti: Vec<Extremum>,
    noisy_res: Vec<Extremum>,
    noisy_anti: Vec<Extremum>,
}

impl Grid<'_> {
    /// The grid points within [a, b].
    fn points_within(&self, a: f64, b: f64) -> usize {
        self.sorted.partition_point(|&w| w <= b) - self.sorted.partition_point(|&w| w < a)
    }

    /// Output `o`'s resonances and anti-resonances (see [`extrema`]).
    fn output_extrema(&self, o: usize, series: &[Option<C64>]) -> SolverResult<Found> {
        let Grid {
            eval,
            search,
            omegas,
            lo,
            hi,
            floor,
            p,
            deadline,
            ..
        } = *self;
        let mut found = Found::default();
        deadline.check()?;
        if let Some(poles) = undamped_poles(search, o) {
            for &w in poles.iter().filter(|&&w| w >= lo && w <= hi) {
                found.res.push(Extremum {
                    output: o,
                    omega: w,
                    amplitude: None,
                    at_noise: false,
                });
            }
            undamped_zeros(search, omegas, o, p, &mut found.anti);
            return Ok(found);
        }
        let Found {
            res,
            anti,
            noisy_res,
            noisy_anti,
        } = &mut found;
        let output = search.output(o, hi);
        let amp = |w: f64| output.at(w).map(|x| modulus(derivative(x, w, p)));
        // where the search runs on other modes (the low-rank path's
        // complex modes, or those the exact path declined), the amplitude
        // of what it finds comes from the grid's own evaluator
        let exact = |w: f64| {
            if std::ptr::eq(eval, search) {
                amp(w)
            } else {
                eval.at_output(o, w).map(|x| modulus(derivative(x, w, p)))
            }
        };
        let mut push_peak = |w: f64, amplitude: Option<f64>| {
            if !res
                .iter()
                .any(|e: &Extremum| (e.omega - w).abs() <= SweepParams::DEFAULT.same_extremum * w)
            {
                res.push(Extremum {
                    output: o,
                    omega: w,
                    amplitude,
                    at_noise: false,
                });
            }
        };
        // the grid's own windows too (the low-rank path's undamped modes
        // with their modal damping): each set holds peaks the other misses
        let mut windows = peak_windows(search, o);
        if !std::ptr::eq(eval, search) {
            windows.extend(peak_windows(eval, o));
        }
        for (w, delta) in windows {
            if w < lo || w > hi {
                continue;
            }
            let (a, b) = ((w * (1.0 - delta)).max(lo), (w * (1.0 + delta)).min(hi));
            if self.points_within(w * (1.0 - delta), w * (1.0 + delta))
                >= SweepParams::DEFAULT.resolved
            {
                continue;
            }
            deadline.check()?;
            let peak = brent(
                |x| amp(x).unwrap_or(0.0),
                a,
                b,
                true,
                SweepParams::DEFAULT.extremum,
            );
            let (Some(pa), Some(ea), Some(eb)) = (amp(peak), amp(a), amp(b)) else {
                continue;
            };
            if pa > ea * (1.0 + 1e-12) && pa > eb * (1.0 + 1e-12) {
                push_peak(peak, exact(peak));
            }
        }
        let a: Vec<Option<f64>> = series.iter().map(|x| x.map(modulus)).collect();
        for k in 1..a.len().saturating_sub(1) {
            let (Some(l), Some(m), Some(r)) = (a[k - 1], a[k], a[k + 1]) else {
                continue;
            };
            let (wl, wr) = (omegas[k - 1], omegas[k + 1]);
            if (m > l && m >= r) || (m < l && m <= r) {
                deadline.check()?;
            }
            let wm = omegas[k];
            if (k - 1..=k + 1).all(|j| floor.at_grid_point(o, j)) {
                // rounding noise: refining it finds more noise
                let e = Extremum {
                    output: o,
                    omega: wm,
                    amplitude: Some(m),
                    at_noise: true,
                };
                if m > l && m >= r {
                    noisy_res.push(e);
                } else if m < l && m <= r {
                    noisy_anti.push(e);
                }
            } else if m > l && m >= r {
                let w = brent(
                    |w| amp(w).unwrap_or(0.0),
                    wl,
                    wr,
                    true,
                    SweepParams::DEFAULT.extremum,
                );
                push_peak(w, exact(w));
            } else if m < l && m <= r {
                let least = |w| amp(w).unwrap_or(f64::INFINITY);
                let w = brent(least, wl, wr, false, SweepParams::DEFAULT.extremum);
                anti.push(Extremum {
                    output: o,
                    omega: w,
                    amplitude: exact(w),
                    at_noise: false,
                });
            }
        }
        Ok(found)
    }
}

/// The natural frequencies that output `o` resonates at when the expansion
/// is modal and undamped; `None` otherwise.
fn undamped_poles(eval: &Evaluator, o: usize) -> Option<Vec<f64>> {
    let Evaluator::Expansion {
        basis,
        coefficients: Coefficients::Terms(terms),
        ..
    } = eval
    else {
        return None;
    };
    let mut poles = Vec::new();
    for (k, t) in terms.iter().enumerate() {
        match *t {
            Term::Mode {
                lambda,
                damping: 0.0,
                gain,
            } => {
                if lambda > 0.0 && gain != ZERO && basis[(o, k)] != 0.0 {
                    poles.push(lambda.sqrt());
                }
            }
            _ => return None,
        }
    }
    Some(poles)
}

/// (ωₙ, relative half-width) of every oscillatory term output `o` sees.
fn peak_windows(eval: &Evaluator, o: usize) -> Vec<(f64, f64)> {
    let Evaluator::Expansion {
        basis,
        coefficients,
        ..
    } = eval
    else {
        return Vec::new();
    };
    let terms = match coefficients {
        Coefficients::Terms(terms) => terms,
        Coefficients::LowRank(l) => {
            // the undamped modes, with their modal damping as the width
            return (0..l.lambda.len())
                .filter(|&r| basis[(o, r)] != 0.0)
                .filter_map(|r| {
                    Term::Mode {
                        lambda: l.lambda[r],
                        damping: l.modal_damping[r],
                        gain: l.gain[r],
                    }
                    .peak_window()
                })
                .collect();
        }
    };
    terms
        .iter()
        .enumerate()
        .filter_map(|(k, t)| {
            let seen = basis[(o, k)] != 0.0
                || (matches!(t, Term::Pair { .. }) && basis[(o, k + 1)] != 0.0);
            t.peak_window().filter(|_| seen)
        })
        .collect()
}

/// Undamped anti-resonances of output `o`: X is real, so (iω)ᵖX is real
/// (p even) or imaginary (p odd); its zeros are sign changes away from the
/// poles of any output, found by bisection.
fn undamped_zeros(eval: &Evaluator, omegas: &[f64], o: usize, p: i32, anti: &mut Vec<Extremum>) {
    let Evaluator::Expansion {
        coefficients: Coefficients::Terms(terms),
        ..
    } = eval
    else {
        return;
    };
    let poles: Vec<f64> = terms
        .iter()
        .filter_map(|t| match *t {
            Term::Mode { lambda, gain, .. } if lambda > 0.0 && gain != ZERO => Some(lambda.sqrt()),
            _ => None,
        })
        .collect();
    let (lo, hi) = omegas
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &w| {
            (a.min(w), b.max(w))
        });
    let signed = |w: f64| {
        eval.at_output(o, w).map_or(f64::NAN, |x| {
            let d = derivative(x, w, p);
            if p % 2 == 1 { d.im } else { d.re }
        })
    };
    for k in 1..omegas.len() {
        let (a, b) = (omegas[k - 1].min(omegas[k]), omegas[k - 1].max(omegas[k]));
        // split the interval at the poles, stepping just off each one
        let mut knots = vec![a];
        for &w in poles.iter().filter(|&&w| w >= a && w <= b) {
            knots.push(w * (1.0 - 1e-12));
            knots.push(w * (1.0 + 1e-12));
        }
        knots.push(b);
        knots.retain(|&w| w >= a && w <= b);
        knots.sort_by(f64::total_cmp);
        for pair in knots.windows(2) {
            if poles.iter().any(|&w| w >= pair[0] && w <= pair[1]) {
                continue; // straddles a pole: the sign flips through infinity
            }
            if let Some(w) = bisect(signed, pair[0], pair[1])
                && w > lo
                && w < hi
                && !anti
                    .iter()
                    .any(|e: &Extremum| e.output == o && (e.omega - w).abs() <= 1e-12 * w)
            {
                anti.push(Extremum {
                    output: o,
                    omega: w,
                    amplitude: eval.at_output(o, w).map(|x| modulus(derivative(x, w, p))),
                    at_noise: false,
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::each_output;
    use crate::solver::SolverError;

    /// Every output's result comes back at its index, whichever thread
    /// computed it; none, one and many outputs.
    #[test]
    fn each_output_keeps_the_order() {
        for count in [0, 1, 2, 97] {
            let got = each_output(count, |o| Ok(o * o)).unwrap();
            assert_eq!(
                got,
                (0..count).map(|o| o * o).collect::<Vec<_>>(),
                "{count}"
            );
        }
    }

    /// An output's error is the answer, wherever it falls.
    #[test]
    fn each_output_returns_an_error() {
        for bad in [0, 40, 96] {
            let got = each_output(97, |o| {
                if o == bad {
                    Err(SolverError::NotConverged { what: "output" })
                } else {
                    Ok(o)
                }
            });
            assert!(
                matches!(got, Err(SolverError::NotConverged { what: "output" })),
                "{bad}: {got:?}"
            );
        }
    }
}
