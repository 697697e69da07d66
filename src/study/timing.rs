//! Timing: medians, interleaved runs (so drift in the machine's speed affects
//! every measured configuration alike), warm-ups.

use std::time::{Duration, Instant};

use crate::error::Result;

/// A prepared evaluation: one timed run, and the output of the last run.
pub(crate) type Runner<'a> = Box<dyn FnMut() -> Result<Duration> + 'a>;

/// One runner's times: the warm-up run, and the fastest, median and slowest of
/// the timed runs (the spread `lightbench diff` judges a change against).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Runs {
    pub first: Duration,
    pub min: Duration,
    pub median: Duration,
    pub max: Duration,
}

impl Runs {
    /// The spread of a non-empty set of timed runs after a warm-up of `first`.
    fn of(first: Duration, mut times: Vec<Duration>) -> Runs {
        times.sort();
        Runs {
            first,
            min: times[0],
            median: times[times.len() / 2],
            max: times[times.len() - 1],
        }
    }
}

/// Whether a difference of two configurations' medians stands out of their runs'
/// spread: the slower one's fastest run (`slower_min`) is slower than the faster
/// one's slowest (`faster_max`). Where it is not, the difference is within the
/// machine's run-to-run noise, and a marginal cost taken from it means little.
pub(crate) fn stands_out(slower_min: Duration, faster_max: Duration) -> bool {
    slower_min > faster_max
}

/// Runs every runner once to warm up, then `runs` rounds of all runners in turn,
/// so drift in the machine's speed affects every scene alike; returns per runner
/// the warm-up time and the spread of the timed runs. Round r starts at runner
/// r mod n: a runner's place in a round matters on llvmpipe (an A/A pair of the
/// same kernel had the one run second up to 10% slower, docs/measurements.md),
/// and rotating the start gives each runner every place in turn rather than
/// always the same one.
pub(crate) fn interleaved(runs: usize, runners: &mut [Runner]) -> Result<Vec<Runs>> {
    let firsts = runners
        .iter_mut()
        .map(|r| r())
        .collect::<Result<Vec<_>>>()?;
    let n = runners.len();
    let mut times = vec![Vec::with_capacity(runs); n];
    for round in 0..runs {
        for i in (0..n).map(|k| (k + round) % n) {
            times[i].push(runners[i]()?);
        }
    }
    Ok(firsts
        .into_iter()
        .zip(times)
        .map(|(first, t)| Runs::of(first, t))
        .collect())
}

/// `timed_with` for a call timed here by the wall clock, without a warm-up.
pub(crate) fn timed<T>(runs: usize, mut f: impl FnMut() -> T) -> (T, Runs) {
    let clocked = || {
        let start = Instant::now();
        let v = f();
        Ok((v, start.elapsed()))
    };
    timed_with(runs, false, clocked).expect("a clocked call cannot fail")
}

/// Times `f` `runs` times (after one warm-up call when `warm`), keeping the last
/// result and the spread of the times it reports.
pub(crate) fn timed_with<T>(
    runs: usize,
    warm: bool,
    mut f: impl FnMut() -> Result<(T, Duration)>,
) -> Result<(T, Runs)> {
    let first = if warm { f()?.1 } else { Duration::ZERO };
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..runs.max(1) {
        let (v, t) = f()?;
        last = Some(v);
        times.push(t);
    }
    Ok((last.expect("at least one run"), Runs::of(first, times)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::RefCell;

    #[test]
    fn interleaved_rounds_start_one_runner_later_each_time_and_keep_each_runners_times() {
        let calls = RefCell::new(Vec::new());
        let counts = RefCell::new([0u64; 3]);
        let mut runners: Vec<Runner> = (0..3usize)
            .map(|i| -> Runner {
                let (calls, counts) = (&calls, &counts);
                Box::new(move || {
                    calls.borrow_mut().push(i);
                    let c = &mut counts.borrow_mut()[i];
                    *c += 1;
                    // Runner i's k-th call takes 100 i + k ms: its own times only.
                    Ok(Duration::from_millis(100 * i as u64 + *c))
                })
            })
            .collect();
        let runs = interleaved(4, &mut runners).unwrap();
        drop(runners);
        // The warm-up in order, then rounds starting at 0, 1, 2, 0.
        assert_eq!(
            calls.into_inner(),
            [0, 1, 2, 0, 1, 2, 1, 2, 0, 2, 0, 1, 0, 1, 2]
        );
        for (i, r) in runs.iter().enumerate() {
            let ms = |k: u64| Duration::from_millis(100 * i as u64 + k);
            assert_eq!(r.first, ms(1), "runner {i}");
            assert_eq!(
                (r.min, r.median, r.max),
                (ms(2), ms(4), ms(5)),
                "runner {i}"
            );
        }
    }
}
