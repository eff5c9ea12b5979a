//! Value parsers of numeric flags: a flag out of range is refused by clap (exit 2) with the
//! range it expects, before any work starts, rather than meaning something else (a chunk of
//! 0 cases), doing nothing (0 draws) or asking for more memory than the machine has.

/// Most draws of `robust` (each is a whole simulation; about 100 MB of outcomes at the most).
pub const MAX_DRAWS: usize = 1_000_000;
/// Most trajectory samples of `simulate` (a CSV of about 100 MB at the most).
pub const MAX_SAMPLES: usize = 1_000_000;
/// Most sampled cases of `bench` and most repeats.
pub const MAX_BENCH_CASES: usize = 1_000_000;
/// Most repeats of `bench`.
pub const MAX_REPEAT: usize = 1000;

fn whole(s: &str, lo: usize, hi: usize) -> Result<usize, String> {
    let v: u128 = s.trim().parse().map_err(|_| format!("expected a whole number in {lo}..={hi}, got `{s}`"))?;
    if v < lo as u128 || v > hi as u128 {
        return Err(format!("expected a whole number in {lo}..={hi}, got {v}"));
    }
    Ok(v as usize)
}

fn real(s: &str) -> Result<f64, String> {
    let v: f64 = s.trim().parse().map_err(|_| format!("expected a number, got `{s}`"))?;
    if !v.is_finite() {
        return Err(format!("expected a finite number, got {v}"));
    }
    Ok(v)
}

/// At least 1 (cases per chunk, designs, candidates, resamples).
pub fn count(s: &str) -> Result<usize, String> {
    whole(s, 1, usize::MAX)
}

/// Draws of `robust`: 1 to [`MAX_DRAWS`].
pub fn draws(s: &str) -> Result<usize, String> {
    whole(s, 1, MAX_DRAWS)
}

/// Trajectory samples of `simulate`: 2 to [`MAX_SAMPLES`].
pub fn samples(s: &str) -> Result<usize, String> {
    whole(s, 2, MAX_SAMPLES)
}

/// Sampled cases of `bench`: 1 to [`MAX_BENCH_CASES`].
pub fn bench_cases(s: &str) -> Result<usize, String> {
    whole(s, 1, MAX_BENCH_CASES)
}

/// Repeats of `bench`: 1 to [`MAX_REPEAT`].
pub fn repeat(s: &str) -> Result<usize, String> {
    whole(s, 1, MAX_REPEAT)
}

/// Highest polynomial order of `fit accumulator`: 1 to the order a scene takes.
pub fn order(s: &str) -> Result<usize, String> {
    whole(s, 1, crate::models::robot::equations::MAX_ORDER)
}

/// A number strictly between 0 and 1 (a threshold, a quantile, a confidence level).
pub fn open_fraction(s: &str) -> Result<f64, String> {
    let v = real(s)?;
    if !(v > 0.0 && v < 1.0) {
        return Err(format!("expected a number in (0, 1), got {v}"));
    }
    Ok(v)
}

/// A fraction in [0, 1) (the part of each stroke dropped).
pub fn fraction(s: &str) -> Result<f64, String> {
    let v = real(s)?;
    if !(0.0..1.0).contains(&v) {
        return Err(format!("expected a number in [0, 1), got {v}"));
    }
    Ok(v)
}

/// A positive finite number.
pub fn positive(s: &str) -> Result<f64, String> {
    let v = real(s)?;
    if !(v > 0.0) {
        return Err(format!("expected a positive number, got {v}"));
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_are_enforced() {
        assert_eq!(count("3"), Ok(3));
        assert!(count("0").is_err() && count("-1").is_err() && count("x").is_err());
        assert!(draws("100000000").unwrap_err().contains("1..=1000000"));
        assert!(open_fraction("NaN").is_err() && open_fraction("-1").is_err() && open_fraction("1").is_err());
        assert_eq!(fraction("0"), Ok(0.0));
        assert!(fraction("1").is_err() && fraction("inf").is_err());
        assert!(order("1000").is_err() && order("8").is_ok());
        assert!(positive("0").is_err() && positive("1e-3").is_ok());
    }
}
