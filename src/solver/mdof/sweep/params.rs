//! Every tolerance of the sweep in one place: what it decides, its default,
//! and why that value. The sweep runs with [`SweepParams::DEFAULT`]; no
//! request sets them.

/// The tolerances that choose the sweep's path and bound its answers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepParams {
    /// Largest off-diagonal |(ΦᵀCΦ)ᵢⱼ| relative to the largest entry under
    /// which damping counts as classical (modal superposition), and under
    /// which a mode's row counts as uncoupled in the modal state form.
    /// Default 10⁻⁹: the sweep's own accuracy goal.
    pub classical: f64,
    /// Largest relative asymmetry of C for the symmetric paths (the modal
    /// state form, the symmetric left eigenvectors). Default 10⁻¹²: a
    /// few ulps of rounding in an assembled matrix.
    pub symmetric_damping: f64,
    /// Singular values of the non-classical part of ΦᵀCΦ below this
    /// fraction of the largest are dropped from its low-rank factors.
    /// Default 10⁻¹³: rounding, not damping.
    pub low_rank_drop: f64,
    /// |λⱼ − ω²| ≤ this · (|λⱼ| + ω²) counts as at resonance on the
    /// low-rank path: that mode joins the low-rank part instead of being
    /// divided by. Default 10⁻³.
    pub near_resonance: f64,
    /// Largest eigenvalue condition number ‖w‖‖ψ‖/|wᵀψ| (or ‖V‖‖V⁻¹‖) of
    /// an eigen-expansion; beyond it the Hessenberg path is taken. A
    /// defective eigenvalue comes out of an eigensolver split by rounding
    /// into two with κ ~ ε^(−1/2) ≈ 7·10⁷ (a free-free chain with dashpots
    /// only between its masses: 6.7·10⁷ and 8.2·10⁷ in the physical state
    /// form), so the default 10⁶ sits well below that; an accepted
    /// expansion is then accurate to about κε ≈ 2·10⁻¹⁰.
    pub eigen_condition: f64,
    /// Largest error accepted in an expansion's response, relative to the
    /// largest response at the checked frequencies (`verify`). Default
    /// 10⁻⁹: the sweep's goal. The estimate holds the rounding of the
    /// residual too, so it errs on the side of the exact path.
    pub expansion: f64,
    /// Undamped eigenvalues λᵣ below this fraction of the largest are
    /// rigid-body modes: their coordinate in the modal state form is not
    /// scaled by √λᵣ (rounding noise). Default 10⁻¹⁰ (on λ, so 10⁻⁵ on ω).
    pub rigid_mode: f64,
    /// Poles |λ| below this fraction of the largest are rigid-body poles,
    /// where the expansion check does not look (rounding noise about 0).
    /// Default 10⁻⁸ (on |λ|, a frequency).
    pub rigid_pole: f64,
    /// Relative precision of a located extremum: near an optimum |X| is
    /// flat to second order, so ω is only resolved to about √ε of the
    /// function. Default 10⁻⁹.
    pub extremum: f64,
    /// Two extrema of one output closer than this relative to their
    /// frequency are one. Default 10⁻⁶.
    pub same_extremum: f64,
    /// Grid points within a peak window ωₙ(1 ± 3ζ) from which the grid
    /// alone resolves the peak (no search around the pole). Default 8.
    pub resolved: usize,
    /// Smallest relative half-width of a peak window. Default 10⁻⁴.
    pub narrowest_window: f64,
    /// |X| below this fraction of Σₖ|B_ok zₖ|, the terms it is summed from,
    /// is rounding noise: cancellation leaves at most ~10⁷ ε of that sum
    /// (eigenvector errors included, up to `eigen_condition`) as signal.
    /// Default 10⁻⁹.
    pub noise: f64,
    /// Coefficients and residues of the partial fractions up to this size
    /// keep |d|² and r·d̄ finite for every ω up to the same bound. Default
    /// 10¹⁵⁰.
    pub fraction_range: f64,
    /// |d|² below this counts as too near a pole for the partial fractions
    /// (subnormal range, or an exact zero): the caller divides exactly.
    /// Default 10⁻²⁸⁰.
    pub fraction_floor: f64,
}

impl SweepParams {
    /// The tolerances every sweep runs with.
    pub const DEFAULT: SweepParams = SweepParams {
        classical: 1e-9,
        symmetric_damping: 1e-12,
        low_rank_drop: 1e-13,
        near_resonance: 1e-3,
        eigen_condition: 1e6,
        expansion: 1e-9,
        rigid_mode: 1e-10,
        rigid_pole: 1e-8,
        extremum: 1e-9,
        same_extremum: 1e-6,
        resolved: 8,
        narrowest_window: 1e-4,
        noise: 1e-9,
        fraction_range: 1e150,
        fraction_floor: 1e-280,
    };
}

impl Default for SweepParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}
