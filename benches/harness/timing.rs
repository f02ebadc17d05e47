//! Timing as users get it: interleaved rounds (round r times every cell once, then round
//! r + 1 ...; at least `rounds`, more while the table has run less than `min_wall`), each
//! cell reported as the median over rounds with the spread (min-max), never
//! the best sample. Calls come from the calling thread (the example's main thread, a plain
//! thread: never inside a rayon pool).
//!
//! Each round times every cell back to back first (after a 5 ms spin), then the engine cells
//! idle, so that no back-to-back sample runs on a core that has just slept.
//!
//! Two modes for engine cells: back to back (a sample is `k` consecutive calls, `k` chosen so
//! a sample lasts at least `sample`, after as many untimed calls (two at least) when calls are
//! shorter than 1 ms, so that the sample does not run in caches the other rows filled), and
//! idle (sleep `idle_gap` before each call and time
//! each call alone; a sample is the mean of `idle_calls` such calls (4; the example's full
//! run 16), fewer when they would take more than `idle_calls` ms). Peers and streaming
//! references are timed back to back only.

use std::time::{Duration, Instant};

use super::Cell;

#[derive(Clone, Debug)]
pub struct Opts {
    pub rounds: usize,
    /// Back to back: a sample lasts at least this long.
    pub sample: Duration,
    /// Idle: the sleep before each call.
    pub idle_gap: Duration,
    /// Idle: calls in one sample, at most.
    pub idle_calls: usize,
    /// A cell whose call takes longer is timed in the first two rounds only.
    pub slow: Duration,
    /// More rounds (up to `max_rounds`) until the table has taken this long, so that its
    /// samples spread over more of the neighbours' load than a fraction of a second.
    pub min_wall: Duration,
    pub max_rounds: usize,
    /// Busy time before each round's back-to-back samples.
    pub spin: Duration,
}

impl Opts {
    pub fn new(rounds: usize) -> Opts {
        Opts {
            rounds: rounds.max(1),
            sample: Duration::from_micros(50),
            idle_gap: Duration::from_millis(1),
            idle_calls: 4,
            slow: Duration::from_millis(100),
            min_wall: Duration::ZERO,
            max_rounds: 25,
            spin: Duration::from_millis(5),
        }
    }
}

/// Seconds per call over the samples of one cell in one mode.
#[derive(Clone, Copy, Debug)]
pub struct Summary {
    pub median: f64,
    /// Fastest sample (highest throughput).
    pub min: f64,
    /// Slowest sample.
    pub max: f64,
    pub samples: usize,
}

impl Summary {
    fn of(mut v: Vec<f64>) -> Summary {
        assert!(!v.is_empty(), "a cell has at least one sample");
        v.sort_by(f64::total_cmp);
        let k = v.len();
        let median = if k % 2 == 1 {
            v[k / 2]
        } else {
            0.5 * (v[k / 2 - 1] + v[k / 2])
        };
        Summary {
            median,
            min: v[0],
            max: v[k - 1],
            samples: k,
        }
    }
}

pub struct Stats {
    pub b2b: Summary,
    /// Engine cells only.
    pub idle: Option<Summary>,
    /// The samples in round order (seconds per call), back to back and idle, for
    /// [`paired`] ratios.
    pub rounds: (Vec<f64>, Vec<f64>),
}

/// The median over rounds of `a`'s sample over `b`'s in the same round (two cells of one
/// table: the rounds alternate every cell, so a round's pair ran seconds apart under the
/// same load, where the medians of the two cells may come from rounds minutes apart). NaN
/// when the cells share no round.
pub fn paired(a: &[f64], b: &[f64]) -> f64 {
    let mut r: Vec<f64> = a.iter().zip(b).map(|(x, y)| x / y).collect();
    if r.is_empty() {
        return f64::NAN;
    }
    r.sort_by(f64::total_cmp);
    let k = r.len();
    if k % 2 == 1 {
        r[k / 2]
    } else {
        0.5 * (r[k / 2 - 1] + r[k / 2])
    }
}

fn secs(d: Duration) -> f64 {
    d.as_secs_f64()
}

/// Times every cell in `opts.rounds` interleaved rounds; `tick` is called after each cell of
/// each round (progress).
pub fn measure(cells: &mut [Cell<'_>], opts: &Opts, tick: &mut dyn FnMut(&str)) -> Vec<Stats> {
    struct Plan {
        k: usize,
        m: usize,
        warm: bool,
    }
    // Calibration: two calls each (every cell has already made one, its error check, on
    // buffers of its own).
    let plans: Vec<Plan> = cells
        .iter_mut()
        .map(|c| {
            let time = |c: &mut Cell<'_>| {
                let t = Instant::now();
                (c.run)();
                secs(t.elapsed()).max(1e-9)
            };
            // The first call may have been the first on a shared buffer (its allocation, page
            // faults): the faster of two, unless they are long.
            let mut one = time(c);
            if one < 0.1 {
                one = one.min(time(c));
            }
            Plan {
                k: ((secs(opts.sample) / one).ceil() as usize).clamp(1, 100_000),
                // `idle_calls` calls, fewer when they would last more than `idle_calls` ms.
                m: ((opts.idle_calls as f64 * 1e-3 / one).ceil() as usize)
                    .clamp(1, opts.idle_calls),
                warm: one < 1e-3,
            }
        })
        .collect();
    let mut b2b: Vec<Vec<f64>> = vec![Vec::new(); cells.len()];
    let mut idle: Vec<Vec<f64>> = vec![Vec::new(); cells.len()];
    let len = cells.len();
    let start = Instant::now();
    let mut r = 0;
    while r < opts.rounds || (start.elapsed() < opts.min_wall && r < opts.max_rounds) {
        // Rotate the order, so that no cell always runs first (or right after another).
        let order: Vec<usize> = (0..len).map(|j| (j + r) % len).collect();
        // Slow by its first round's sample (the calibration call may be the first to touch a
        // shared output's pages).
        let skip = |b2b: &[Vec<f64>], i: usize| r >= 2 && b2b[i][0] > secs(opts.slow);
        // Back to back first, every cell, after a spin that brings the core back from the
        // previous round's sleeps (a core that slept runs slower for a while: a back-to-back
        // sample right after an idle one would be timed on it).
        spin(opts.spin);
        for &i in &order {
            let (c, p) = (&mut cells[i], &plans[i]);
            if skip(&b2b, i) {
                continue;
            }
            if p.warm {
                // Back to back means in steady state: the other rows of the round have
                // evicted this row's buffers from the caches (a call of < 1 ms works in
                // them), and one pass over a buffer that nearly fills L2 does not bring all
                // of it back: a sample's worth of calls first, two at least.
                for _ in 0..p.k.max(2) {
                    (c.run)();
                }
            }
            let t = Instant::now();
            for _ in 0..p.k {
                (c.run)();
            }
            b2b[i].push(secs(t.elapsed()) / p.k as f64);
        }
        // Then idle, the engine cells.
        for &i in &order {
            let (c, p) = (&mut cells[i], &plans[i]);
            if c.is_engine() && !skip(&b2b, i) {
                let mut sum = 0.0;
                for _ in 0..p.m {
                    std::thread::sleep(opts.idle_gap);
                    let t = Instant::now();
                    (c.run)();
                    sum += secs(t.elapsed());
                }
                idle[i].push(sum / p.m as f64);
            }
            tick(&c.name);
        }
        r += 1;
    }
    b2b.into_iter()
        .zip(idle)
        .map(|(b, i)| Stats {
            b2b: Summary::of(b.clone()),
            idle: (!i.is_empty()).then(|| Summary::of(i.clone())),
            rounds: (b, i),
        })
        .collect()
}

/// Keeps the core busy for `d`.
fn spin(d: Duration) {
    let t = Instant::now();
    let mut x = 0u64;
    while t.elapsed() < d {
        x = std::hint::black_box(x.wrapping_add(1));
    }
}
