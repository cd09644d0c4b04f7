//! Inferential statistics for the reproduction report: a one-way ANOVA and two-sample t-tests.
//!
//! These back §4.2 of Pugh & Martinoli's paper, which states that "ibest significantly
//! outperforms lbest and gbest using an ANOVA test", with "P-value of 0.0084 for lbest and
//! 0.0005 for gbest". The paper does not say which pairwise test produced those two p-values
//! (a two-group ANOVA, which equals Student's pooled-variance t-test, or a Welch test), so both
//! [`student_t_test`] and [`welch_t_test`] are provided next to [`one_way_anova`]. For two
//! groups, `one_way_anova(&[a, b])` gives `F = t²` and the same p as `student_t_test(a, b)`.
//!
//! # Conventions
//!
//! * All functions are pure and never panic: every degenerate input is an
//!   `Err(`[`SignificanceError`]`)`.
//! * Every field of a returned [`Anova`] or [`TTest`] is finite, so results round-trip through
//!   JSON (serde_json writes non-finite floats as `null`, which would not read back as `f64`).
//! * Observations must be finite: NaN and ±∞ are rejected ([`SignificanceError::NonFiniteValue`]).
//! * **Zero within-group variance.** When every group is constant but the groups do not all have
//!   the same value, the statistic would be infinite (F = +∞, |t| = +∞, p = 0: perfect
//!   separation). This module returns [`SignificanceError::ZeroWithinGroupVariance`] instead, so
//!   the caller decides how to report it (e.g. "p → 0, groups perfectly separated"). When all
//!   observations are identical there is nothing to test:
//!   [`SignificanceError::NoVariance`].
//! * Sample variances use the `n − 1` denominator; p-values are upper-tail for F and two-sided
//!   for t, clamped to `[0, 1]`.
//! * In the t-tests sample `a` is group 0 and sample `b` is group 1 in error reports;
//!   `mean_difference = mean(a) − mean(b)`, and `t` and `cohens_d` have its sign.

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, FisherSnedecor, StudentsT};

/// Why a test could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SignificanceError {
    /// A one-way ANOVA needs at least two groups.
    #[error("need at least {required} groups, got {got}")]
    TooFewGroups {
        /// Number of groups given.
        got: usize,
        /// Minimum number of groups.
        required: usize,
    },
    /// A group has fewer observations than the test needs (ANOVA: 1, t-tests: 2).
    #[error("group {group} has {got} observation(s), at least {required} are needed")]
    TooFewObservations {
        /// Index of the offending group (t-tests: `a` is 0, `b` is 1).
        group: usize,
        /// Number of observations in it.
        got: usize,
        /// Minimum number of observations.
        required: usize,
    },
    /// ANOVA with as many groups as observations (every group of size 1): no within-group
    /// degrees of freedom.
    #[error(
        "{observations} observations in {groups} groups leave no within-group degrees of freedom"
    )]
    NoWithinGroupDegreesOfFreedom {
        /// Total number of observations.
        observations: usize,
        /// Number of groups.
        groups: usize,
    },
    /// An observation is NaN or infinite.
    #[error("group {group}, observation {index} is not finite ({value})")]
    NonFiniteValue {
        /// Index of the group holding it.
        group: usize,
        /// Index of the observation in its group.
        index: usize,
        /// The value itself.
        value: f64,
    },
    /// All observations are identical: there is no variance to test.
    #[error("all observations are identical, there is no variance to test")]
    NoVariance,
    /// Every group is constant but the groups differ: the statistic is infinite and p = 0
    /// (perfect separation), which this module reports as an error rather than as +∞.
    #[error(
        "every group is constant but the groups differ: infinite test statistic (perfect separation, p = 0)"
    )]
    ZeroWithinGroupVariance,
    /// An intermediate result overflowed (or underflowed to zero) in `f64`, e.g. for
    /// observations near ±1e308.
    #[error("an intermediate result is out of the range of f64")]
    NumericalRange,
}

/// Result of a classical one-way ANOVA.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Anova {
    /// F statistic, `(ss_between / df_between) / (ss_within / df_within)`.
    pub f: f64,
    /// Between-group degrees of freedom, `k − 1`.
    pub df_between: f64,
    /// Within-group degrees of freedom, `N − k`.
    pub df_within: f64,
    /// Upper-tail p-value of `f` under F(`df_between`, `df_within`).
    pub p: f64,
    /// Effect size `ss_between / (ss_between + ss_within)`, in `[0, 1]`.
    pub eta_squared: f64,
    /// Effect size `(ss_between − df_between·MSW) / (SST + MSW)` with `MSW = ss_within /
    /// df_within`; less biased than η², and negative when F < 1 (not clamped).
    pub omega_squared: f64,
    /// Between-group sum of squares, `Σ nᵢ (meanᵢ − grand mean)²`.
    pub ss_between: f64,
    /// Within-group sum of squares, `Σᵢ Σⱼ (xᵢⱼ − meanᵢ)²`.
    pub ss_within: f64,
}

/// Result of a two-sample t-test.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TTest {
    /// t statistic; positive when `mean(a) > mean(b)`.
    pub t: f64,
    /// Degrees of freedom (Welch–Satterthwaite for Welch, `n_a + n_b − 2` for Student).
    pub df: f64,
    /// Two-sided p-value.
    pub p: f64,
    /// `mean(a) − mean(b)`.
    pub mean_difference: f64,
    /// Cohen's d, `mean_difference / s_pooled` with
    /// `s_pooled² = ((n_a − 1)s_a² + (n_b − 1)s_b²) / (n_a + n_b − 2)` (both tests).
    pub cohens_d: f64,
}

/// Mean and sum of squared deviations of one non-empty, finite sample.
struct Summary {
    n: usize,
    mean: f64,
    /// Σ (x − mean)²; exactly 0 when all values are identical.
    ss: f64,
    /// All values identical.
    constant: bool,
}

impl Summary {
    /// Sample variance (`n − 1` denominator); needs `n ≥ 2`.
    fn variance(&self) -> f64 {
        self.ss / (self.n - 1) as f64
    }
}

/// Summarise a sample already checked to be finite (an empty one is an error, not a panic).
fn summarise(xs: &[f64]) -> Result<Summary, SignificanceError> {
    let n = xs.len();
    let Some(&first) = xs.first() else {
        return Err(SignificanceError::TooFewObservations {
            group: 0,
            got: 0,
            required: 1,
        });
    };
    if xs.iter().all(|&x| x == first) {
        return Ok(Summary {
            n,
            mean: first,
            ss: 0.0,
            constant: true,
        });
    }
    let nf = n as f64;
    let rough = xs.iter().sum::<f64>() / nf;
    // One correction pass (the residual sum is ~0 in exact arithmetic) sharpens the mean.
    let mean = rough + xs.iter().map(|&x| x - rough).sum::<f64>() / nf;
    let ss = xs.iter().map(|&x| (x - mean).powi(2)).sum::<f64>();
    if !mean.is_finite() || !ss.is_finite() {
        return Err(SignificanceError::NumericalRange);
    }
    Ok(Summary {
        n,
        mean,
        ss,
        constant: false,
    })
}

/// Check that every group has at least `min_size` observations, all finite.
fn check_groups(groups: &[&[f64]], min_size: usize) -> Result<(), SignificanceError> {
    for (group, xs) in groups.iter().enumerate() {
        if xs.len() < min_size {
            return Err(SignificanceError::TooFewObservations {
                group,
                got: xs.len(),
                required: min_size,
            });
        }
        if let Some((index, &value)) = xs.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(SignificanceError::NonFiniteValue {
                group,
                index,
                value,
            });
        }
    }
    Ok(())
}

/// When every group is constant: `NoVariance` if they all share one value, else
/// `ZeroWithinGroupVariance`. `Ok` when some group varies.
fn check_within_variance(groups: &[&[f64]], all_constant: bool) -> Result<(), SignificanceError> {
    if !all_constant {
        return Ok(());
    }
    let first = groups.first().and_then(|xs| xs.first());
    if groups.iter().all(|xs| xs.first() == first) {
        Err(SignificanceError::NoVariance)
    } else {
        Err(SignificanceError::ZeroWithinGroupVariance)
    }
}

/// Two-sided p-value of a finite `t` under Student's t with finite `df > 0`.
fn two_sided_t_p(t: f64, df: f64) -> Result<f64, SignificanceError> {
    let dist = StudentsT::new(0.0, 1.0, df).map_err(|_| SignificanceError::NumericalRange)?;
    // `sf` stays finite for any finite |t|: t² may overflow to +∞, giving sf = 0.
    Ok((2.0 * dist.sf(t.abs())).clamp(0.0, 1.0))
}

/// Classical one-way ANOVA (equal variances assumed), groups given as slices.
///
/// Needs at least two groups, each with at least one observation, and more observations than
/// groups. See the module documentation for the zero-variance cases.
pub fn one_way_anova(groups: &[&[f64]]) -> Result<Anova, SignificanceError> {
    if groups.len() < 2 {
        return Err(SignificanceError::TooFewGroups {
            got: groups.len(),
            required: 2,
        });
    }
    check_groups(groups, 1)?;
    let summaries = groups
        .iter()
        .map(|xs| summarise(xs))
        .collect::<Result<Vec<_>, _>>()?;
    let k = groups.len();
    let n_total: usize = groups.iter().map(|xs| xs.len()).sum();
    if n_total <= k {
        return Err(SignificanceError::NoWithinGroupDegreesOfFreedom {
            observations: n_total,
            groups: k,
        });
    }
    check_within_variance(groups, summaries.iter().all(|s| s.constant))?;

    // Grand mean as the size-weighted mean of group means.
    let grand = summaries.iter().map(|s| s.n as f64 * s.mean).sum::<f64>() / n_total as f64;
    let ss_between = summaries
        .iter()
        .map(|s| s.n as f64 * (s.mean - grand).powi(2))
        .sum::<f64>();
    let ss_within = summaries.iter().map(|s| s.ss).sum::<f64>();
    let df_between = (k - 1) as f64;
    let df_within = (n_total - k) as f64;
    let ms_within = ss_within / df_within;
    let f = (ss_between / df_between) / ms_within;
    let ss_total = ss_between + ss_within;
    if !grand.is_finite() || !ss_between.is_finite() || !ss_total.is_finite() {
        return Err(SignificanceError::NumericalRange);
    }
    // Some group is non-constant, so ss_within > 0 unless it underflowed.
    if ms_within <= 0.0 || !f.is_finite() {
        return Err(SignificanceError::NumericalRange);
    }
    let p = if (df_between * f + df_within).is_finite() {
        let dist = FisherSnedecor::new(df_between, df_within)
            .map_err(|_| SignificanceError::NumericalRange)?;
        dist.sf(f).clamp(0.0, 1.0)
    } else {
        // F so large that d1·F overflows: the tail probability underflows to 0 anyway (and
        // statrs would compute ∞/∞ = NaN).
        0.0
    };
    Ok(Anova {
        f,
        df_between,
        df_within,
        p,
        eta_squared: ss_between / ss_total,
        omega_squared: (ss_between - df_between * ms_within) / (ss_total + ms_within),
        ss_between,
        ss_within,
    })
}

/// Checked summaries of two samples, each of at least two finite observations, not both constant.
fn two_samples(a: &[f64], b: &[f64]) -> Result<(Summary, Summary, f64), SignificanceError> {
    let groups = [a, b];
    check_groups(&groups, 2)?;
    let (sa, sb) = (summarise(a)?, summarise(b)?);
    check_within_variance(&groups, sa.constant && sb.constant)?;
    let pooled_var = (sa.ss + sb.ss) / (sa.n + sb.n - 2) as f64;
    if !pooled_var.is_finite() || pooled_var <= 0.0 {
        return Err(SignificanceError::NumericalRange);
    }
    Ok((sa, sb, pooled_var))
}

/// Finish a t-test: check finiteness and attach the p-value.
fn finish_t(
    t: f64,
    df: f64,
    mean_difference: f64,
    cohens_d: f64,
) -> Result<TTest, SignificanceError> {
    if !t.is_finite() || !df.is_finite() || df <= 0.0 || !mean_difference.is_finite() {
        return Err(SignificanceError::NumericalRange);
    }
    if !cohens_d.is_finite() {
        return Err(SignificanceError::NumericalRange);
    }
    Ok(TTest {
        t,
        df,
        p: two_sided_t_p(t, df)?,
        mean_difference,
        cohens_d,
    })
}

/// Welch's two-sample t-test (unequal variances), two-sided p; cohens_d uses the pooled SD.
///
/// `t = (mean_a − mean_b) / √(s_a²/n_a + s_b²/n_b)` with Welch–Satterthwaite degrees of
/// freedom (not rounded). Each sample needs at least two observations; one of the two may be
/// constant (then `df = n − 1` of the other).
pub fn welch_t_test(a: &[f64], b: &[f64]) -> Result<TTest, SignificanceError> {
    let (sa, sb, pooled_var) = two_samples(a, b)?;
    let qa = sa.variance() / sa.n as f64;
    let qb = sb.variance() / sb.n as f64;
    let se2 = qa + qb;
    if !se2.is_finite() || se2 <= 0.0 {
        return Err(SignificanceError::NumericalRange);
    }
    // Welch–Satterthwaite, written in shares of se² so that squaring cannot under/overflow.
    let (ra, rb) = (qa / se2, qb / se2);
    let df = 1.0 / (ra * ra / (sa.n - 1) as f64 + rb * rb / (sb.n - 1) as f64);
    let diff = sa.mean - sb.mean;
    finish_t(diff / se2.sqrt(), df, diff, diff / pooled_var.sqrt())
}

/// Student's two-sample t-test with pooled variance, two-sided p.
///
/// `t = (mean_a − mean_b) / (s_pooled √(1/n_a + 1/n_b))`, `df = n_a + n_b − 2`. Each sample
/// needs at least two observations.
pub fn student_t_test(a: &[f64], b: &[f64]) -> Result<TTest, SignificanceError> {
    let (sa, sb, pooled_var) = two_samples(a, b)?;
    let scale = 1.0 / sa.n as f64 + 1.0 / sb.n as f64;
    let se = (pooled_var * scale).sqrt();
    if se <= 0.0 {
        return Err(SignificanceError::NumericalRange);
    }
    let diff = sa.mean - sb.mean;
    let df = (sa.n + sb.n - 2) as f64;
    finish_t(diff / se, df, diff, diff / pooled_var.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(actual: f64, expected: f64, tol: f64) {
        assert!(
            (actual - expected).abs() <= tol,
            "actual {actual} vs expected {expected} (tolerance {tol})"
        );
    }

    // Textbook one-way ANOVA. Expected values: sums of squares by hand, exactly (grand mean 8;
    // group means 5, 9, 10; SSB = 6·(9 + 1 + 4) = 84; SSW = 16 + 22 + 30 = 68), cross-checked
    // with Python `fractions` (F = 315/34, η² = 21/38, ω² = 281/587) and with scipy 1.17.1
    // `stats.f_oneway` → F = 9.264705882352942, p = 0.0023987773293929083. For d1 = 2 the F
    // tail has the closed form p = (1 + 2F/d2)^(−d2/2) = (1 + 2·(315/34)/15)^(−7.5), which is
    // what the test also checks.
    const G1: [f64; 6] = [6.0, 8.0, 4.0, 5.0, 3.0, 4.0];
    const G2: [f64; 6] = [8.0, 12.0, 9.0, 11.0, 6.0, 8.0];
    const G3: [f64; 6] = [13.0, 9.0, 11.0, 8.0, 7.0, 12.0];

    #[test]
    fn anova_textbook_example() {
        let r = one_way_anova(&[&G1, &G2, &G3]).unwrap();
        close(r.ss_between, 84.0, 1e-10);
        close(r.ss_within, 68.0, 1e-10);
        assert_eq!(r.df_between, 2.0);
        assert_eq!(r.df_within, 15.0);
        close(r.f, 315.0 / 34.0, 1e-12);
        close(r.p, 0.002_398_777_329_392_908_3, 1e-12);
        let closed_form = (1.0 + 2.0 * (315.0 / 34.0) / 15.0_f64).powf(-7.5);
        close(r.p, closed_form, 1e-12);
        close(r.eta_squared, 21.0 / 38.0, 1e-12);
        close(r.omega_squared, 281.0 / 587.0, 1e-12);
    }

    #[test]
    fn anova_is_invariant_to_group_order_and_shift() {
        let base = one_way_anova(&[&G1, &G2, &G3]).unwrap();
        let shifted: Vec<Vec<f64>> = [&G3[..], &G1[..], &G2[..]]
            .iter()
            .map(|g| g.iter().map(|x| x + 1000.0).collect())
            .collect();
        let refs: Vec<&[f64]> = shifted.iter().map(Vec::as_slice).collect();
        let r = one_way_anova(&refs).unwrap();
        close(r.f, base.f, 1e-9);
        close(r.p, base.p, 1e-12);
    }

    // Groups [1] and [2, 3]: grand mean 2, SSB = 1·1² + 2·0.5² = 1.5, SSW = 0.5, df 1/1, F = 3.
    // F(1, 1) is the square of a Cauchy variable: P(F > f) = 1 − (2/π)·atan(√f), so
    // p = 1 − (2/π)(π/3) = 1/3 exactly. (All by hand.)
    #[test]
    fn anova_allows_a_group_of_one_closed_form() {
        let r = one_way_anova(&[&[1.0], &[2.0, 3.0]]).unwrap();
        close(r.ss_between, 1.5, 1e-12);
        close(r.ss_within, 0.5, 1e-12);
        close(r.f, 3.0, 1e-12);
        close(r.p, 1.0 / 3.0, 1e-9);
    }

    #[test]
    fn anova_identical_group_means_give_f_zero_p_one() {
        // Means 2 and 2: SSB = 0 exactly, F = 0, p = 1; ω² = −MSW/(SST + MSW) < 0, not clamped.
        let r = one_way_anova(&[&[1.0, 3.0], &[0.0, 4.0]]).unwrap();
        assert_eq!(r.ss_between, 0.0);
        assert_eq!(r.f, 0.0);
        close(r.p, 1.0, 1e-12);
        assert!(r.omega_squared < 0.0);
    }

    // Wikipedia "Welch's t-test", example 2 (unequal sizes and variances): the article quotes
    // Welch t = −1.57, df = 9.9, p = 0.149 and Student t = −2.10, df = 28, p = 0.040 (rounded).
    // Full precision from the textbook formulas in plain Python (mean, n − 1 variance,
    // Welch–Satterthwaite df) with p from scipy 1.17.1 `stats.t.sf`, identical to
    // `stats.ttest_ind(a, b, equal_var=False/True)`:
    //   Welch   t = −1.5654335235985037, df = 9.904741248650831, p = 0.14884169660532817
    //   Student t = −2.1000496376104434, df = 28,                p = 0.04485851653088632
    //   mean difference = 20.61 − 22.135 = −1.525, Cohen's d (pooled) = −0.8133457272674168.
    const WA: [f64; 10] = [17.2, 20.9, 22.6, 18.1, 21.7, 21.4, 23.5, 24.2, 14.7, 21.8];
    const WB: [f64; 20] = [
        21.5, 22.8, 21.0, 23.0, 21.6, 23.6, 22.5, 20.7, 23.4, 21.8, 20.7, 21.7, 21.5, 22.5, 23.6,
        21.5, 22.5, 23.5, 21.5, 21.8,
    ];

    #[test]
    fn welch_wikipedia_example() {
        let r = welch_t_test(&WA, &WB).unwrap();
        close(r.t, -1.565_433_523_598_503_7, 1e-10);
        close(r.df, 9.904_741_248_650_831, 1e-9);
        close(r.p, 0.148_841_696_605_328_17, 1e-9);
        close(r.mean_difference, -1.525, 1e-10);
        close(r.cohens_d, -0.813_345_727_267_416_8, 1e-10);
    }

    #[test]
    fn student_wikipedia_example() {
        let r = student_t_test(&WA, &WB).unwrap();
        close(r.t, -2.100_049_637_610_443_4, 1e-10);
        assert_eq!(r.df, 28.0);
        close(r.p, 0.044_858_516_530_886_32, 1e-9);
        close(r.mean_difference, -1.525, 1e-10);
        close(r.cohens_d, -0.813_345_727_267_416_8, 1e-10);
    }

    // a = [1, 3], b = [5, 7]: both variances 2, so Welch and Student agree: t = −4/√2,
    // df = 2, Cohen's d = −4/√2. For 2 degrees of freedom the t CDF is closed-form,
    // P(|T| > t) = 1 − t/√(2 + t²) = 1 − √(8/10) = 1 − 2/√5 ≈ 0.105573. (All by hand.)
    #[test]
    fn two_degrees_of_freedom_closed_form() {
        let expected_p = 1.0 - 2.0 / 5.0_f64.sqrt();
        for r in [
            welch_t_test(&[1.0, 3.0], &[5.0, 7.0]).unwrap(),
            student_t_test(&[1.0, 3.0], &[5.0, 7.0]).unwrap(),
        ] {
            close(r.t, -4.0 / 2.0_f64.sqrt(), 1e-12);
            close(r.df, 2.0, 1e-12);
            close(r.p, expected_p, 1e-10);
            close(r.cohens_d, -4.0 / 2.0_f64.sqrt(), 1e-12);
        }
    }

    // One constant sample: a = [5, 5, 5], b = [1, 2, 3, 4]. scipy 1.17.1 `stats.ttest_ind`:
    //   Welch   t = 3.872983346207417 (= 2.5/√(5/12)), df = 3 (= n_b − 1), p = 0.030466291662170977
    //   Student t = 3.273268353539886, df = 5, p = 0.022118466722329443
    #[test]
    fn one_constant_sample_is_fine() {
        let w = welch_t_test(&[5.0, 5.0, 5.0], &[1.0, 2.0, 3.0, 4.0]).unwrap();
        close(w.t, 3.872_983_346_207_417, 1e-12);
        close(w.df, 3.0, 1e-12);
        close(w.p, 0.030_466_291_662_170_977, 1e-10);
        let s = student_t_test(&[5.0, 5.0, 5.0], &[1.0, 2.0, 3.0, 4.0]).unwrap();
        close(s.t, 3.273_268_353_539_886, 1e-12);
        assert_eq!(s.df, 5.0);
        close(s.p, 0.022_118_466_722_329_443, 1e-10);
    }

    // Independent cross-check between code paths: for two groups F = t² (Student) and the
    // ANOVA p equals the Student p (scipy: f_oneway(WA, WB) → F = 4.410208480427765,
    // p = 0.044858516530886156).
    #[test]
    fn two_group_anova_matches_student() {
        let a = one_way_anova(&[&WA, &WB]).unwrap();
        let s = student_t_test(&WA, &WB).unwrap();
        close(a.f, s.t * s.t, 1e-9);
        close(a.f, 4.410_208_480_427_765, 1e-9);
        close(a.p, s.p, 1e-9);
    }

    #[test]
    fn swapping_samples_flips_signs_only() {
        for test in [welch_t_test, student_t_test] {
            let ab = test(&WA, &WB).unwrap();
            let ba = test(&WB, &WA).unwrap();
            close(ba.t, -ab.t, 1e-12);
            close(ba.mean_difference, -ab.mean_difference, 1e-12);
            close(ba.cohens_d, -ab.cohens_d, 1e-12);
            close(ba.df, ab.df, 1e-12);
            close(ba.p, ab.p, 1e-14);
        }
    }

    #[test]
    fn equal_samples_give_t_zero_p_one() {
        for test in [welch_t_test, student_t_test] {
            let r = test(&[1.0, 2.0, 3.0], &[3.0, 2.0, 1.0]).unwrap();
            assert_eq!(r.t, 0.0);
            close(r.p, 1.0, 1e-12);
        }
    }

    // serde_json writes non-finite floats as `null`, which does not read back as `f64`; finite
    // fields always read back (serde_json's default float parser may differ in the last bit,
    // hence the tolerance).
    #[test]
    fn results_round_trip_through_json() {
        let a = one_way_anova(&[&G1, &G2, &G3]).unwrap();
        let json = serde_json::to_string(&a).unwrap();
        assert!(!json.contains("null"), "{json}");
        let back: Anova = serde_json::from_str(&json).unwrap();
        for (x, y) in [
            (back.f, a.f),
            (back.p, a.p),
            (back.eta_squared, a.eta_squared),
            (back.omega_squared, a.omega_squared),
            (back.ss_between, a.ss_between),
            (back.ss_within, a.ss_within),
            (back.df_between, a.df_between),
            (back.df_within, a.df_within),
        ] {
            close(x, y, 1e-15 * y.abs());
        }
        let t = welch_t_test(&WA, &WB).unwrap();
        let json = serde_json::to_string(&t).unwrap();
        assert!(!json.contains("null"), "{json}");
        let back: TTest = serde_json::from_str(&json).unwrap();
        for (x, y) in [
            (back.t, t.t),
            (back.df, t.df),
            (back.p, t.p),
            (back.mean_difference, t.mean_difference),
            (back.cohens_d, t.cohens_d),
        ] {
            close(x, y, 1e-15 * y.abs());
        }
    }

    #[test]
    fn anova_errors() {
        use SignificanceError as E;
        assert_eq!(
            one_way_anova(&[]),
            Err(E::TooFewGroups {
                got: 0,
                required: 2
            })
        );
        assert_eq!(
            one_way_anova(&[&G1]),
            Err(E::TooFewGroups {
                got: 1,
                required: 2
            })
        );
        assert_eq!(
            one_way_anova(&[&G1, &[]]),
            Err(E::TooFewObservations {
                group: 1,
                got: 0,
                required: 1
            })
        );
        assert_eq!(
            one_way_anova(&[&[1.0], &[2.0]]),
            Err(E::NoWithinGroupDegreesOfFreedom {
                observations: 2,
                groups: 2
            })
        );
        assert!(matches!(
            one_way_anova(&[&G1, &[1.0, f64::NAN]]),
            Err(E::NonFiniteValue {
                group: 1,
                index: 1,
                value
            }) if value.is_nan()
        ));
        assert_eq!(
            one_way_anova(&[&[f64::INFINITY, 1.0], &G2]),
            Err(E::NonFiniteValue {
                group: 0,
                index: 0,
                value: f64::INFINITY
            })
        );
        assert_eq!(
            one_way_anova(&[&[2.0, 2.0], &[2.0, 2.0, 2.0]]),
            Err(E::NoVariance)
        );
        assert_eq!(
            one_way_anova(&[&[1.0, 1.0], &[2.0, 2.0, 2.0]]),
            Err(E::ZeroWithinGroupVariance)
        );
    }

    #[test]
    fn t_test_errors() {
        use SignificanceError as E;
        for test in [welch_t_test, student_t_test] {
            assert_eq!(
                test(&[], &[1.0, 2.0]),
                Err(E::TooFewObservations {
                    group: 0,
                    got: 0,
                    required: 2
                })
            );
            assert_eq!(
                test(&[1.0, 2.0], &[3.0]),
                Err(E::TooFewObservations {
                    group: 1,
                    got: 1,
                    required: 2
                })
            );
            assert!(matches!(
                test(&[1.0, 2.0], &[f64::NAN, 3.0]),
                Err(E::NonFiniteValue {
                    group: 1,
                    index: 0,
                    value
                }) if value.is_nan()
            ));
            assert_eq!(test(&[4.0, 4.0], &[4.0, 4.0, 4.0]), Err(E::NoVariance));
            assert_eq!(
                test(&[4.0, 4.0], &[5.0, 5.0]),
                Err(E::ZeroWithinGroupVariance)
            );
        }
    }

    #[test]
    fn extreme_values_do_not_panic() {
        let huge = [f64::MAX, -f64::MAX, f64::MAX];
        let tiny = [0.0, 5e-324, 0.0];
        let inputs: [&[f64]; 4] = [&huge, &tiny, &[1.0, 2.0], &[1e300, -1e300]];
        for a in inputs {
            for b in inputs {
                // Any outcome but a panic is acceptable; Ok results must be finite.
                if let Ok(r) = welch_t_test(a, b) {
                    assert!(r.t.is_finite() && r.df.is_finite() && (0.0..=1.0).contains(&r.p));
                }
                if let Ok(r) = student_t_test(a, b) {
                    assert!(r.t.is_finite() && (0.0..=1.0).contains(&r.p));
                }
                if let Ok(r) = one_way_anova(&[a, b]) {
                    assert!(r.f.is_finite() && (0.0..=1.0).contains(&r.p));
                }
            }
        }
        // A gigantic but finite F (within-group spread of one ulp around 1e6): p underflows to 0.
        let r = one_way_anova(&[&[0.0, 0.0, 0.0], &[1e6, 1e6 + 1.2e-10]]).unwrap();
        assert!(r.f > 1e20 && r.p < 1e-20, "{r:?}");
    }
}
