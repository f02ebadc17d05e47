//! Splitting batch calls across cores (feature `parallel`): plumbing only, no maths. Not
//! public API.
//!
//! [`run`] decides from the call's estimated serial time ([`Cost`] per element × length)
//! against the engine's threshold whether to split at all. When it does, it cuts the batch
//! into blocks whose boundaries are multiples of [`LANES`](crate::batch::LANES) elements
//! (so only the last block has a partial vector) and runs a small team: the calling thread
//! and up to `threads - 1` rayon workers take blocks from one shared cursor. The caller
//! never blocks waiting for a worker to wake up: it works from the first block on, and at
//! the end waits only for blocks that a worker has already claimed (workers that wake up
//! after the last block was claimed find nothing and leave). With the automatic threshold and
//! `DUALQUAT_ADAPTIVE_SPLIT=1` (off by default, see [`chooser_on`]), a [`Chooser`] times the
//! split calls of each kind and, once they turn slow, tries a serial call and runs the kind
//! serially while that is faster, probing the split now and then. Because every element goes
//! through the same operations wherever a block boundary falls, parallel output is
//! bit-identical to serial output.
//!
//! This is the one place outside `kernel::x86` with `unsafe`: the team's workers reach the
//! caller's closure through a pointer whose lifetime is erased (rayon's `spawn` wants
//! `'static`); the SAFETY comments say why that pointer is never used after the call returns.
#![cfg_attr(not(feature = "parallel"), allow(dead_code))]

use core::sync::atomic::{AtomicU64, Ordering};

/// Something that can be cut at an element index into two disjoint parts that can go to
/// different threads: a slice, an array or a pair of them.
pub(crate) trait Split: Sized + Send {
    /// The elements before `mid` and those from `mid`.
    fn split_at(self, mid: usize) -> (Self, Self);
}

impl Split for &[f32] {
    #[inline]
    fn split_at(self, mid: usize) -> (Self, Self) {
        <[f32]>::split_at(self, mid)
    }
}

impl Split for &mut [f32] {
    #[inline]
    fn split_at(self, mid: usize) -> (Self, Self) {
        self.split_at_mut(mid)
    }
}

impl<S: Split, const K: usize> Split for [S; K] {
    #[inline]
    fn split_at(self, mid: usize) -> (Self, Self) {
        let mut rights: [Option<S>; K] = core::array::from_fn(|_| None);
        let mut it = self.into_iter();
        let lefts = core::array::from_fn(|k| {
            let (l, r) = it.next().expect("array length").split_at(mid);
            rights[k] = Some(r);
            l
        });
        (lefts, rights.map(|r| r.expect("filled above")))
    }
}

impl<A: Split, B: Split> Split for (A, B) {
    #[inline]
    fn split_at(self, mid: usize) -> (Self, Self) {
        let (a0, a1) = self.0.split_at(mid);
        let (b0, b1) = self.1.split_at(mid);
        ((a0, b0), (a1, b1))
    }
}

impl<A: Split, B: Split, C: Split> Split for (A, B, C) {
    #[inline]
    fn split_at(self, mid: usize) -> (Self, Self) {
        let (a0, a1) = self.0.split_at(mid);
        let (b0, b1) = self.1.split_at(mid);
        let (c0, c1) = self.2.split_at(mid);
        ((a0, b0, c0), (a1, b1, c1))
    }
}

/// A run of items of any kind (one instance each in a batch call), split at an item index
/// (used by the glTF sampler's batch).
#[cfg(feature = "gltf")]
#[derive(Debug)]
pub(crate) struct Each<'a, T>(pub &'a mut [T]);

#[cfg(feature = "gltf")]
impl<T: Send> Split for Each<'_, T> {
    #[inline]
    fn split_at(self, mid: usize) -> (Self, Self) {
        let (a, b) = self.0.split_at_mut(mid.min(self.0.len()));
        (Each(a), Each(b))
    }
}

/// [`Each`] that knows where its items start in the whole batch (for errors naming an
/// item).
#[derive(Debug)]
pub(crate) struct EachAt<'a, T> {
    /// The index of `items[0]` in the batch.
    pub start: usize,
    /// The items.
    pub items: &'a mut [T],
}

impl<T: Send> Split for EachAt<'_, T> {
    #[inline]
    fn split_at(self, mid: usize) -> (Self, Self) {
        let mid = mid.min(self.items.len());
        let (a, b) = self.items.split_at_mut(mid);
        (
            EachAt {
                start: self.start,
                items: a,
            },
            EachAt {
                start: self.start + mid,
                items: b,
            },
        )
    }
}

/// A flat buffer of `x, y, z` triples, split at a point index (three floats a point).
#[derive(Debug)]
pub(crate) struct Triples<S>(pub S);

impl<S: Split> Split for Triples<S> {
    #[inline]
    fn split_at(self, mid: usize) -> (Self, Self) {
        let (a, b) = self.0.split_at(3 * mid);
        (Triples(a), Triples(b))
    }
}

/// Elements `stride` floats apart in one flat buffer (the last one may end right after its
/// three floats), split at an element index.
#[derive(Debug)]
pub(crate) struct Strided<'a> {
    /// The floats, from the first element's `x` to the last one's `z`.
    pub buf: &'a mut [f32],
    /// Floats from one element to the next (at least 3).
    pub stride: usize,
}

impl Split for Strided<'_> {
    #[inline]
    fn split_at(self, mid: usize) -> (Self, Self) {
        let at = mid.saturating_mul(self.stride).min(self.buf.len());
        let (a, b) = self.buf.split_at_mut(at);
        let stride = self.stride;
        (Strided { buf: a, stride }, Strided { buf: b, stride })
    }
}

/// What one element of a workload costs when run on one thread with its data in memory:
/// the bytes it reads and writes, and its arithmetic. Only an estimate, to decide whether a
/// call is long enough to share.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Cost {
    /// Bytes read + written per element.
    pub bytes: u32,
    /// Arithmetic per element, in nanoseconds of one core (beyond the memory traffic).
    pub ns: f32,
}

/// Bytes a nanosecond one core moves, by where a call's data lives (measured with the
/// in-place point transform on the development machine: ~70 GB/s within L2 and the near L3,
/// ~30 GB/s further out, ~16 GB/s from DRAM on a loaded machine; the design notes: ~24 GB/s quiet).
/// Rounded down: an underestimate of the time only makes a call go parallel a little later.
fn bytes_per_ns(total: f64) -> f64 {
    if total <= f64::from(4u32 << 20) {
        64.0
    } else if total <= f64::from(32u32 << 20) {
        32.0
    } else {
        16.0
    }
}

/// Estimated length of a team's block: long enough that claiming one costs nothing next to
/// it, short enough that the last block claimed leaves the others little to wait for.
const BLOCK_NS: f64 = 20_000.0;

/// Blocks per team member at most (for balance when a member is slow, and so that the block
/// a preempted helper holds at the end is short).
const BLOCKS_PER_THREAD: usize = 32;

impl Cost {
    /// The estimated serial time of `len` elements, in nanoseconds.
    #[inline]
    pub(crate) fn serial_ns(self, len: usize) -> f64 {
        let total = len as f64 * f64::from(self.bytes);
        total / bytes_per_ns(total) + len as f64 * f64::from(self.ns)
    }
}

/// How a call may split: whether at all, the estimated serial time from which it pays, and
/// how long the helper threads wait spinning for the next call after it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct Policy {
    /// `false`: always one serial call.
    pub parallel: bool,
    /// Calls whose estimated serial time is below this many nanoseconds run serially; `None`:
    /// automatic, [`AUTO_MIN_NS`] or twice the measured time workers take to join a team,
    /// whichever is larger.
    pub threshold_ns: Option<u64>,
    /// How long, in nanoseconds, the team's helper threads keep spinning for the next call
    /// after a split call before they park; `None`: [`default_spin_ns`].
    pub spin_ns: Option<u64>,
}

/// The helpers' spin after a call when the engine sets none: `DUALQUAT_HELPER_SPIN_US`
/// (microseconds, read once per process) when it is set to a non-negative integer, else
/// [`DEFAULT_SPIN_NS`].
pub(crate) fn default_spin_ns() -> u64 {
    static ENV: std::sync::OnceLock<u64> = std::sync::OnceLock::new();
    *ENV.get_or_init(|| {
        std::env::var("DUALQUAT_HELPER_SPIN_US")
            .ok()
            .and_then(|v| v.trim().parse::<u64>().ok())
            .map_or(DEFAULT_SPIN_NS, |us| us.saturating_mul(1000))
    })
}

/// 200 µs: the calls of one frame come back to back, and a parked helper takes 50-100 µs
/// to wake here; a frame loop's gap between frames is longer, so the helpers park there.
pub(crate) const DEFAULT_SPIN_NS: u64 = 200_000;

/// The least estimated serial time at which the automatic policy splits a call: twice what
/// waking rayon's sleeping workers from a plain thread costs on the development machine
/// (80-100 µs; calls of 1e5 elements, ~100 µs, lost 10-25 % when split)
/// (ARCHITECTURE.md).
pub(crate) const AUTO_MIN_NS: u64 = 200_000;

impl Policy {
    /// The helpers' spin after a split call, in nanoseconds.
    pub(crate) fn spin_ns(self) -> u64 {
        self.spin_ns.unwrap_or_else(default_spin_ns)
    }

    /// The threshold in force now, in nanoseconds.
    pub(crate) fn threshold_ns(self) -> u64 {
        self.threshold_ns
            .unwrap_or_else(|| AUTO_MIN_NS.max(2 * join_ns()))
    }

    /// Whether a call of estimated serial time `est` ns goes parallel. A call that the
    /// automatic threshold keeps serial only because of a high measured join latency lowers
    /// that measurement by 1/16: a latency measured while the machine was busy is forgotten
    /// after some dozens of such calls, and the next team measures it afresh.
    #[cfg_attr(not(feature = "parallel"), allow(dead_code))]
    fn splits(self, est: f64) -> bool {
        match self.threshold_ns {
            Some(t) => est >= t as f64,
            None => {
                let join = join_ns();
                if est >= AUTO_MIN_NS.max(2 * join) as f64 {
                    true
                } else {
                    if est >= AUTO_MIN_NS as f64 {
                        JOIN_NS.store(join - join / 16, Ordering::Relaxed);
                    }
                    false
                }
            }
        }
    }
}

/// How long, in nanoseconds, recent workers took from being asked to join a team to starting
/// (a running average: high while the machine is busy or the workers sleep, low when they are
/// awake). Starts at half [`AUTO_MIN_NS`] (the 100 µs a wake-up from sleep costs here).
static JOIN_NS: AtomicU64 = AtomicU64::new(AUTO_MIN_NS / 2);

/// The measured join latency ([`JOIN_NS`]).
fn join_ns() -> u64 {
    JOIN_NS.load(Ordering::Relaxed)
}

/// Folds one measured join latency into the running average (weight 1/4).
#[cfg_attr(not(feature = "parallel"), allow(dead_code))]
fn record_join(ns: u64) {
    let old = JOIN_NS.load(Ordering::Relaxed);
    let new = old - old / 4 + ns.min(10_000_000) / 4;
    JOIN_NS.store(new, Ordering::Relaxed);
}

/// What a split call measured: from the team's start to the end of its wait.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Outcome {
    /// Nanoseconds from the start of the team to the end of the caller's wait.
    pub wall_ns: f64,
    /// Elements the caller ran itself.
    #[cfg_attr(not(test), allow(dead_code))]
    pub mine: usize,
    /// Whether the call ran on the crate's helper pool (else on `rayon::scope`).
    #[cfg_attr(not(test), allow(dead_code))]
    pub pooled: bool,
}

/// How a call that the threshold would split runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Way {
    Split,
    Serial,
}

/// The automatic policy's chooser: calls split (the threshold's estimate says that pays)
/// unless the split calls of their kind (cost per element and power of two of the length)
/// have turned slow and a serial call of the kind has then measured faster. Per kind it keeps
/// the running average (weight [`NEW_WEIGHT`]) of the split calls' nanoseconds per element
/// and the fastest split call seen. While the average stays within [`TROUBLE`] of the fastest
/// (a quiet machine), nothing else runs: no serial call, no cost. Past it (a helper preempted
/// while it holds a block; the caller's core shared with another process once a helper has
/// taken the other one), the next call runs serially as a probe; if it was faster than
/// [`KEEP_SPLIT`] of the split average, the kind goes serial, else a serial probe waits
/// [`Arm::every`] calls. While serial, every [`Arm::every`]-th call splits as a probe, and
/// the kind splits again once a probe is within 1/[`KEEP_SPLIT`] of the serial average. The
/// interval doubles from [`PROBE_MIN`] to [`PROBE_MAX`] calls while the probes confirm the
/// way and drops back when one reverses it, so a busy machine costs one split call in
/// [`PROBE_MAX`] and a quiet one nothing. Measured on the calls themselves, not predicted from
/// the team's blocks: under load the lost time is mostly a caller slowed by its own core
/// being shared, not a wait for a helper (ARCHITECTURE.md).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Chooser {
    arms: [Arm; ARMS],
    /// The slot a new kind takes next (round robin).
    next: usize,
}

/// What the chooser knows of one kind of call.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Arm {
    /// The kind ([`kind`]); 0: a free slot.
    key: u64,
    /// Nanoseconds per element: the running average of the split calls, the fastest split
    /// call, the last serial call (a probe, or the running average while serial); NaN until
    /// measured.
    split: f64,
    best: f64,
    serial: f64,
    /// The way chosen now.
    way: Way,
    /// Calls of this kind since the last probe (or since trouble was last ruled out).
    since: u32,
    /// Calls between probes.
    every: u32,
}

impl Arm {
    const FREE: Arm = Arm {
        key: 0,
        split: f64::NAN,
        best: f64::NAN,
        serial: f64::NAN,
        way: Way::Split,
        since: 0,
        every: PROBE_MIN,
    };

    /// Split calls run slow next to the fastest one (a busy machine, or noise).
    fn troubled(&self) -> bool {
        self.split > TROUBLE * self.best
    }
}

/// Kinds of call the chooser tells apart at once (a frame loop's calls are a few dozen).
const ARMS: usize = 32;
/// A split call is kept while it takes at most 1/0.95 of the serial time (the target: never
/// below 0.95x serial).
const KEEP_SPLIT: f64 = 0.95;
/// The split average past this many times the fastest split call is trouble: the next call
/// is a serial probe.
const TROUBLE: f64 = 1.25;
/// The weight of a new time in an average.
const NEW_WEIGHT: f64 = 0.25;
/// The probe interval, from a probe that reversed the way to one confirmed many times.
const PROBE_MIN: u32 = 4;
const PROBE_MAX: u32 = 128;

/// The chooser's key of a call: its cost per element and the power of two of its length
/// (so a call in L2 and one from DRAM, or a batch of 10 items and one of 100, are apart).
pub(crate) fn kind(cost: Cost, len: usize) -> u64 {
    let c = (u64::from(cost.bytes) << 32) ^ u64::from(cost.ns.to_bits());
    (c.rotate_left(7) ^ u64::from(len.max(1).ilog2())) | 1 << 63
}

impl Chooser {
    /// Knows nothing.
    pub(crate) const NEW: Chooser = Chooser {
        arms: [Arm::FREE; ARMS],
        next: 0,
    };

    fn arm(&mut self, key: u64) -> &mut Arm {
        let i = match self.arms.iter().position(|a| a.key == key) {
            Some(i) => i,
            None => {
                let i = self.next;
                self.next = (i + 1) % ARMS;
                self.arms[i] = Arm { key, ..Arm::FREE };
                i
            }
        };
        &mut self.arms[i]
    }

    /// The way the next call of kind `key` runs.
    pub(crate) fn choose(&mut self, key: u64) -> Way {
        let a = self.arm(key);
        a.since = a.since.saturating_add(1);
        match a.way {
            Way::Split if a.troubled() && a.since >= a.every => Way::Serial,
            Way::Serial if a.since >= a.every => Way::Split,
            way => way,
        }
    }

    /// Learns that a call of kind `key` ran `way` at `ns` nanoseconds an element.
    pub(crate) fn record(&mut self, key: u64, way: Way, ns: f64) {
        if !ns.is_finite() {
            return;
        }
        let a = self.arm(key);
        let probe = way != a.way;
        match way {
            Way::Split => {
                // A probe's time replaces the average, as old as the way's last call.
                a.split = if a.split.is_nan() || probe {
                    ns
                } else {
                    a.split + NEW_WEIGHT * (ns - a.split)
                };
                a.best = if a.best.is_nan() { ns } else { a.best.min(ns) };
            }
            Way::Serial => {
                a.serial = if a.serial.is_nan() || probe {
                    ns
                } else {
                    a.serial + NEW_WEIGHT * (ns - a.serial)
                };
            }
        }
        if !probe {
            return;
        }
        // A probe: the way it took wins if it beat the other by the margin.
        let split_wins = KEEP_SPLIT * a.split <= a.serial;
        let reversed = split_wins == (a.way == Way::Serial);
        if reversed {
            a.way = way;
            a.every = PROBE_MIN;
        } else {
            a.every = (2 * a.every).min(PROBE_MAX);
        }
        a.since = 0;
    }

    /// The way chosen now for kind `key`, if it is known.
    #[cfg(test)]
    pub(crate) fn way(&self, key: u64) -> Option<Way> {
        self.arms.iter().find(|a| a.key == key).map(|a| a.way)
    }
}

/// Whether the [`Chooser`] runs (the automatic threshold only): where
/// `DUALQUAT_ADAPTIVE_SPLIT=1` (read once a process). Off by default: on the quiet 2-core
/// machine the throughput summary's 2e6 rows split 10-15 % less well with it on (same
/// binary, alternately, 2026-12-22 11:15), and under load it held `aos` near 1.0x serial
/// (0.67-0.98x without) but not `oop` or `strided4` (ARCHITECTURE.md, BENCHMARKS.md).
fn chooser_on() -> bool {
    static ON: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *ON.get_or_init(|| std::env::var_os("DUALQUAT_ADAPTIVE_SPLIT").is_some_and(|v| v == "1"))
}

/// The process's chooser (every automatic engine shares it: the helpers and the cores are
/// the process's). Locked once before and once after a call that reaches the threshold;
/// nothing panics while it is held.
fn chooser() -> std::sync::MutexGuard<'static, Chooser> {
    static CHOOSER: std::sync::Mutex<Chooser> = std::sync::Mutex::new(Chooser::NEW);
    CHOOSER
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Calls `f` on parts of `parts` (which holds `len` elements) that together cover it once:
/// as one call, or (see the module docs) shared by a team when `policy` allows and the
/// estimated serial time `cost.serial_ns(len)` reaches `policy.threshold_ns()`. Block
/// boundaries are multiples of [`LANES`](crate::batch::LANES) elements.
pub(crate) fn run<S: Split, F: Fn(S) + Sync>(
    parts: S,
    len: usize,
    policy: Policy,
    cost: Cost,
    f: &F,
) {
    run_grain(parts, len, crate::batch::LANES, policy, cost, f);
}

/// [`run`] with block boundaries at multiples of `grain` elements (1 for a batch of items,
/// each a whole call of its own).
///
/// Blocks are about [`BLOCK_NS`] of estimated work: at most [`BLOCKS_PER_THREAD`] a thread
/// for element calls; for a batch of items (`grain` 1) as many as that gives, down to one
/// item a block, so the members finish within about one item of each other (with blocks of
/// 7 of 100 Fox, one core waited up to a block at the end). Blocks of equal length, not
/// long ones first (guided scheduling): a helper preempted while it holds a block (the
/// other cores busy) keeps the caller waiting for that block, so none may be long.
///
/// With the automatic threshold (and [`chooser_on`]), a call that would split runs the way
/// the [`Chooser`] says, and its time goes back to the chooser.
pub(crate) fn run_grain<S: Split, F: Fn(S) + Sync>(
    parts: S,
    len: usize,
    grain: usize,
    policy: Policy,
    cost: Cost,
    f: &F,
) {
    #[cfg(feature = "parallel")]
    if policy.parallel {
        let grain = grain.max(1);
        let est = cost.serial_ns(len);
        // The thread count last: `rayon::current_num_threads` reads a thread-local and the
        // global registry, ~18 ns that a call under the threshold should not pay.
        if len >= 2 * grain && policy.splits(est) && rayon::current_num_threads() > 1 {
            let threads = rayon::current_num_threads();
            let most = if grain == 1 {
                len
            } else {
                threads * BLOCKS_PER_THREAD
            };
            let blocks = ((est / BLOCK_NS) as usize).clamp(2, most.max(2));
            let block = len.div_ceil(blocks).div_ceil(grain) * grain;
            let key = kind(cost, len);
            let auto = policy.threshold_ns.is_none() && chooser_on();
            let way = if auto {
                chooser().choose(key)
            } else {
                Way::Split
            };
            if way == Way::Serial {
                let t = std::time::Instant::now();
                f(parts);
                let ns = t.elapsed().as_nanos() as f64 / len as f64;
                chooser().record(key, Way::Serial, ns);
                return;
            }
            let outcome = team::run(parts, len, block, threads - 1, policy.spin_ns(), f);
            if auto {
                chooser().record(key, Way::Split, outcome.wall_ns / len as f64);
            }
            return;
        }
    }
    let _ = (len, grain, policy, cost);
    f(parts);
}

/// The team of a split call. A call from a plain thread takes the crate's own helper threads
/// ([`team`]'s pool: started once, then parked between calls), so a split call allocates
/// nothing; a call made while the pool is taken (another thread's call, a call nested in a
/// block) or from inside a rayon pool shares its blocks with rayon workers instead
/// (`rayon::scope`, which allocates its jobs).
#[cfg(feature = "parallel")]
#[allow(unsafe_code)]
mod team {
    use super::{record_join, Outcome, Split};
    use std::any::Any;
    use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
    use std::ptr;
    use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering::SeqCst};
    use std::sync::{Mutex, MutexGuard, OnceLock, PoisonError};
    use std::thread::Thread;
    use std::time::{Duration, Instant};

    /// A panic payload, as `catch_unwind` returns it.
    type Payload = Box<dyn Any + Send + 'static>;

    /// Aborts the process if dropped: held across a region that must not unwind (the team's
    /// work and wait, while helpers may still run blocks of the caller's data), and forgotten
    /// at its end. rayon guards its own such regions the same way.
    struct AbortIfPanic;

    impl Drop for AbortIfPanic {
        fn drop(&mut self) {
            eprintln!(
                "dualquat: unwinding while a parallel batch call's workers may run; aborting"
            );
            std::process::abort();
        }
    }

    /// Locks `m`, poisoned or not (nothing panics while the team's locks are held, but a
    /// poisoned lock is used all the same).
    fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
        m.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// The blocks not yet claimed: the rest of the parts, cut one block off at each claim
    /// (so no list of parts is made).
    struct Claim<S> {
        /// Elements in `rest`.
        left: usize,
        /// The unclaimed elements (`None` once every block is claimed).
        rest: Option<S>,
    }

    /// The blocks and elements a member ran.
    #[derive(Clone, Copy)]
    struct Taken {
        blocks: usize,
        elems: usize,
    }

    impl Taken {
        const NONE: Taken = Taken {
            blocks: 0,
            elems: 0,
        };

        /// Counts a block of `n` elements.
        fn count(&mut self, n: usize) {
            self.blocks += 1;
            self.elems += n;
        }
    }

    /// The type-independent part of a call, first in [`Call`] so a helper reaches it (and
    /// the call's `work`) through a thin pointer.
    struct Head {
        /// `work_erased` of the [`Call`] this head starts.
        work: unsafe fn(*const Head, u64),
        /// When the caller started the team (helpers measure how late they join).
        start: Instant,
        /// The first block's panic payload. Later ones are forgotten, not dropped: a
        /// payload's `Drop` may panic itself, and nothing may unwind out of the team before
        /// the wait.
        panic: Mutex<Option<Payload>>,
        /// The test hook of this call (see `tests::Hook`).
        #[cfg(test)]
        hook: Option<&'static tests::Hook>,
    }

    /// One split call: its blocks and the caller's closure.
    #[repr(C)]
    struct Call<'a, S, F> {
        head: Head,
        claim: Mutex<Claim<S>>,
        /// Elements a block (the last one takes what is left).
        block: usize,
        f: &'a F,
    }

    impl<S: Split, F: Fn(S) + Sync> Call<'_, S, F> {
        /// Cuts the next block off the rest: the block, its length and whether it was the
        /// last; `None` when none is left, or when `leave_last` and only the last one is.
        fn cut(&self, leave_last: bool) -> Option<(S, usize, bool)> {
            let mut c = lock(&self.claim);
            let take = self.block.min(c.left);
            if take == 0 || (leave_last && take >= c.left) {
                return None;
            }
            let rest = c.rest.take()?;
            if take < c.left {
                let (a, b) = rest.split_at(take);
                c.rest = Some(b);
                c.left -= take;
                Some((a, take, false))
            } else {
                c.left = 0;
                Some((rest, take, true))
            }
        }

        /// Runs one block, keeping its panic.
        fn run_block(&self, part: S) {
            if let Err(p) = catch_unwind(AssertUnwindSafe(|| (self.f)(part))) {
                keep_panic(&self.head, p);
            }
        }

        /// Claims and runs blocks until none is left (the `rayon::scope` team); a helper
        /// (`leave_last`) stops before the last block and leaves it to the caller, so a
        /// helper that joins late (its caches cold, or its core shared) never holds the
        /// caller up by more than a block of its own.
        fn work(&self, leave_last: bool) -> Taken {
            let mut t = Taken::NONE;
            while let Some((part, n, _)) = self.cut(leave_last) {
                self.run_block(part);
                t.count(n);
            }
            t
        }

        /// Claims and runs blocks of the pool's call `epoch` (this call, at `head`) until
        /// none is left; a helper (`helper`) leaves the last block to the caller. The claim
        /// that takes the last block closes the call (`SHARED.open` back to 0), under the
        /// lock that every claim takes: a member that comes after that, however late, finds
        /// the call closed and touches nothing of it.
        ///
        /// # Safety
        /// `head` points to the `head` of a `Call<S, F>` of these types that stays alive
        /// while `SHARED.open == epoch` and while a block claimed from it is counted in
        /// `OUTSTANDING` (the caller waits for both before it returns).
        unsafe fn pool_work(head: *const Head, epoch: u64, helper: bool) -> Taken {
            let mut t = Taken::NONE;
            loop {
                let part = {
                    let mut sh = lock(&SHARED);
                    if sh.open != epoch {
                        break;
                    }
                    // SAFETY: the call `epoch` is open, and stays so while the lock is held.
                    let call = unsafe { &*head.cast::<Self>() };
                    let Some((part, n, last)) = call.cut(helper) else {
                        break;
                    };
                    if last {
                        sh.open = 0;
                        sh.job = JobPtr(ptr::null());
                    }
                    OUTSTANDING.fetch_add(1, SeqCst);
                    (part, n)
                };
                let (part, n) = part;
                {
                    // SAFETY: this member's block is counted in OUTSTANDING until
                    // `finish_block` below: the call is alive.
                    let call = unsafe { &*head.cast::<Self>() };
                    if helper && t.blocks == 0 {
                        let late = call.head.start.elapsed().as_nanos();
                        record_join(u64::try_from(late).unwrap_or(u64::MAX));
                        #[cfg(test)]
                        if let Some(h) = call.head.hook {
                            h.hold_after_claim();
                        }
                    }
                    call.run_block(part);
                    t.count(n);
                }
                // The call may be gone from here on: `call` is not used again.
                finish_block(helper);
            }
            t
        }

        /// [`pool_work`](Self::pool_work) for a helper, through the head's pointer.
        ///
        /// # Safety
        /// As [`pool_work`](Self::pool_work).
        unsafe fn work_erased(head: *const Head, epoch: u64) {
            // SAFETY: the caller's guarantee.
            unsafe { Self::pool_work(head, epoch, true) };
        }
    }

    /// Keeps `p` when it is the first payload; forgets it otherwise (never drops one here:
    /// its `Drop` could panic). Storing cannot panic, so the lock is never poisoned by this; a
    /// poisoned lock is used all the same.
    fn keep_panic(head: &Head, p: Payload) {
        let mut slot = lock(&head.panic);
        if slot.is_none() {
            *slot = Some(p);
        } else {
            drop(slot);
            core::mem::forget(p);
        }
    }

    /// The crate's helper threads: started on the first split call from a plain thread
    /// (`rayon::current_num_threads() - 1` of them), parked when idle.
    ///
    /// The protocol: a caller takes the pool (`BUSY`), opens its call in `SHARED` (its
    /// epoch and a pointer to its head), bumps `EPOCH` and unparks the helpers that sleep.
    /// A helper that sees a new epoch reads the open call under `SHARED`'s lock. Every
    /// claim of a block takes that lock, checks that the call is still the open one, and
    /// counts the block in `OUTSTANDING`; the claim of the last block (always the
    /// caller's) closes the call. The caller then waits until `OUTSTANDING` is 0, spinning
    /// about a block's time and then parked (`WAITER`: the last helper out unparks it), so
    /// a preempted helper that holds a block can run on the caller's core. A helper that
    /// has claimed nothing never holds the caller up, however late it is: it finds the call
    /// closed and touches nothing of it.
    struct Pool {
        helpers: Vec<Helper>,
    }

    struct Helper {
        thread: Thread,
        sleeping: &'static AtomicBool,
    }

    /// The open call: its epoch (0: none) and its head.
    struct Shared {
        open: u64,
        job: JobPtr,
    }

    /// A pointer to the open call's head.
    struct JobPtr(*const Head);

    // SAFETY: the pointer is only dereferenced under the protocol above (while the call it
    // points to is open or holds a claimed block), from whichever thread.
    unsafe impl Send for JobPtr {}

    static POOL: OnceLock<Pool> = OnceLock::new();
    static BUSY: AtomicBool = AtomicBool::new(false);
    static SHARED: Mutex<Shared> = Mutex::new(Shared {
        open: 0,
        job: JobPtr(ptr::null()),
    });
    static EPOCH: AtomicU64 = AtomicU64::new(0);
    /// Blocks claimed from the pool's call and not finished yet.
    static OUTSTANDING: AtomicUsize = AtomicUsize::new(0);
    /// The caller parked in its wait, if any.
    static WAITER: Mutex<Option<Thread>> = Mutex::new(None);

    /// How long, in nanoseconds, a helper keeps spinning for the next call after one before
    /// it parks: the spin of the last call published (its engine's
    /// [`Policy::spin_ns`](super::Policy::spin_ns)).
    static SPIN_NS: AtomicU64 = AtomicU64::new(super::DEFAULT_SPIN_NS);

    /// Helpers that have started (their thread's own set-up, allocations included, done).
    static STARTED: AtomicUsize = AtomicUsize::new(0);

    /// A member is done with a claimed block (and no longer touches the call); the last
    /// helper out unparks a waiting caller.
    fn finish_block(helper: bool) {
        if OUTSTANDING.fetch_sub(1, SeqCst) == 1 && helper {
            if let Some(t) = lock(&WAITER).as_ref() {
                t.unpark();
            }
        }
    }

    /// The caller's wait for the blocks its helpers hold: spinning for `spin`, then parked
    /// (a preempted helper may then run on this core) until the last one unparks it.
    fn wait_outstanding(spin: Duration) {
        let t = Instant::now();
        let mut spins = 0u32;
        while OUTSTANDING.load(SeqCst) != 0 {
            spins += 1;
            if !spins.is_multiple_of(64) || t.elapsed() < spin {
                core::hint::spin_loop();
                continue;
            }
            // Registered before the count is read again (both under SeqCst / the lock): a
            // helper that brings the count to 0 after this sees the waiter and unparks it.
            *lock(&WAITER) = Some(std::thread::current());
            while OUTSTANDING.load(SeqCst) != 0 {
                std::thread::park();
            }
            *lock(&WAITER) = None;
            break;
        }
    }

    fn pool(helpers: usize) -> &'static Pool {
        POOL.get_or_init(|| {
            let pool = Pool {
                helpers: (0..helpers)
                    .filter_map(|i| {
                        let sleeping: &'static AtomicBool =
                            Box::leak(Box::new(AtomicBool::new(false)));
                        std::thread::Builder::new()
                            .name(format!("dualquat-team-{i}"))
                            .spawn(move || helper(sleeping))
                            .ok()
                            .map(|h| Helper {
                                thread: h.thread().clone(),
                                sleeping,
                            })
                    })
                    .collect(),
            };
            // Set-up ends when every helper runs: whatever a thread allocates as it starts
            // belongs to this first call, not to a later one.
            while STARTED.load(SeqCst) < pool.helpers.len() {
                std::thread::yield_now();
            }
            pool
        })
    }

    /// A helper's life: wait for a new epoch (spinning a while, then parked), join the
    /// open call, repeat.
    fn helper(sleeping: &'static AtomicBool) {
        let _ = std::thread::current();
        STARTED.fetch_add(1, SeqCst);
        let mut seen = EPOCH.load(SeqCst);
        loop {
            let idle = Instant::now();
            let spin = Duration::from_nanos(SPIN_NS.load(SeqCst));
            let mut spins = 0u32;
            loop {
                let e = EPOCH.load(SeqCst);
                if e != seen {
                    seen = e;
                    break;
                }
                spins += 1;
                if !spins.is_multiple_of(64) {
                    core::hint::spin_loop();
                    continue;
                }
                if idle.elapsed() < spin {
                    // Every 64 spins the core goes to whatever else is runnable on it: the
                    // caller of the call just finished, where it shares this core (the other
                    // cores busy, or the helper woken on the caller's core), waits in the
                    // run queue to run the last block or to return, and a helper that only
                    // spins would hold it there for the whole spin (the 100-Fox frame under
                    // load: ~0.25 ms a frame). With nothing else runnable this returns at
                    // once.
                    std::thread::yield_now();
                    continue;
                }
                sleeping.store(true, SeqCst);
                if EPOCH.load(SeqCst) == seen {
                    std::thread::park();
                }
                sleeping.store(false, SeqCst);
            }
            let joined = {
                let sh = lock(&SHARED);
                (sh.open != 0).then(|| {
                    // SAFETY: the call is open while the lock is held: alive.
                    let head = unsafe { &*sh.job.0 };
                    #[cfg(test)]
                    let hook = head.hook;
                    #[cfg(not(test))]
                    let hook = ();
                    (sh.open, sh.job.0, head.work, hook)
                })
            };
            if let Some((epoch, head, work, _hook)) = joined {
                #[cfg(test)]
                if let Some(h) = _hook {
                    h.late_before_claim();
                }
                // SAFETY: `work` is the call's own function; `pool_work` dereferences `head`
                // only while the call `epoch` is open or holds this helper's claim.
                unsafe { work(head, epoch) };
            }
        }
    }

    /// Runs `f` on blocks of `block` elements of `parts` (`len` elements) with the calling
    /// thread and up to `helpers` other threads; the crate's helpers then spin `spin_ns`
    /// for the next call before they park.
    pub(super) fn run<S: Split, F: Fn(S) + Sync>(
        parts: S,
        len: usize,
        block: usize,
        helpers: usize,
        spin_ns: u64,
        f: &F,
    ) -> Outcome {
        let block = block.max(1);
        // Helpers worth waking: at most one fewer than the blocks.
        let wake = len.div_ceil(block).max(1) - 1;
        let call = Call {
            head: Head {
                work: Call::<S, F>::work_erased,
                start: Instant::now(),
                panic: Mutex::new(None),
                #[cfg(test)]
                hook: tests::take_hook(),
            },
            claim: Mutex::new(Claim {
                left: len,
                rest: Some(parts),
            }),
            block,
            f,
        };
        let start = call.head.start;
        let plain = rayon::current_thread_index().is_none();
        let (mine, pooled) = if plain && BUSY.compare_exchange(false, true, SeqCst, SeqCst).is_ok()
        {
            let pool = pool(helpers);
            // From the opening to the end of the wait nothing may unwind: a helper
            // could still be running a block of `parts` or reading the call.
            let guard = AbortIfPanic;
            // Only the pool's holder bumps the epoch: this is the next one (never 0).
            let epoch = EPOCH.load(SeqCst) + 1;
            {
                let mut sh = lock(&SHARED);
                sh.open = epoch;
                sh.job = JobPtr(ptr::from_ref(&call.head));
            }
            SPIN_NS.store(spin_ns, SeqCst);
            EPOCH.store(epoch, SeqCst);
            for h in pool.helpers.iter().take(wake) {
                if h.sleeping.load(SeqCst) {
                    h.thread.unpark();
                }
            }
            // SAFETY: the call lives on this frame until the wait below has seen it
            // closed and every claimed block finished.
            let mine = unsafe { Call::<S, F>::pool_work(&call.head, epoch, false) };
            {
                // The caller's last claim closed it; closed here all the same should
                // the loop have ended otherwise.
                let mut sh = lock(&SHARED);
                if sh.open == epoch {
                    sh.open = 0;
                    sh.job = JobPtr(ptr::null());
                }
            }
            let work_ns = start.elapsed().as_nanos() as f64;
            // About two of the caller's blocks: a helper that runs finishes its last
            // block within that; one that does not is late, and the caller parks.
            let per_block = work_ns / mine.blocks.max(1) as f64;
            let spin = Duration::from_nanos((2.0 * per_block).clamp(5e3, 2e6) as u64);
            wait_outstanding(spin);
            core::mem::forget(guard);
            BUSY.store(false, SeqCst);
            (mine, true)
        } else {
            let n = helpers.min(wake);
            let call = &call;
            let mut mine = Taken::NONE;
            rayon::scope(|s| {
                for _ in 0..n {
                    s.spawn(move |_| {
                        let late = call.head.start.elapsed().as_nanos();
                        record_join(u64::try_from(late).unwrap_or(u64::MAX));
                        call.work(true);
                    });
                }
                mine = call.work(false);
            });
            (mine, false)
        };
        let wall_ns = start.elapsed().as_nanos() as f64;
        let p = lock(&call.head.panic).take();
        if let Some(p) = p {
            resume_unwind(p);
        }
        Outcome {
            wall_ns,
            mine: mine.elems,
            pooled,
        }
    }

    #[cfg(test)]
    pub(super) mod tests {
        use super::run;
        use crate::par::{kind, Chooser, Cost, Way, ARMS};
        use std::cell::Cell;
        use std::panic::{catch_unwind, panic_any, AssertUnwindSafe};
        use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering::SeqCst};
        use std::sync::Mutex;
        use std::time::{Duration, Instant};

        /// A test's hook into the helpers of one call: a helper that comes late (it waits
        /// in the hook, before its first claim, until the test releases it), or one that
        /// holds its first block (it sleeps after claiming it).
        pub(crate) struct Hook {
            late: bool,
            hold: Duration,
            entered: AtomicBool,
            claimed: AtomicBool,
            release: AtomicBool,
            left: AtomicBool,
        }

        impl Hook {
            const fn new(late: bool, hold: Duration) -> Hook {
                Hook {
                    late,
                    hold,
                    entered: AtomicBool::new(false),
                    claimed: AtomicBool::new(false),
                    release: AtomicBool::new(false),
                    left: AtomicBool::new(false),
                }
            }

            /// A helper has read the open call and not claimed yet.
            pub(crate) fn late_before_claim(&self) {
                if !self.late {
                    return;
                }
                self.entered.store(true, SeqCst);
                let t = Instant::now();
                while !self.release.load(SeqCst) && t.elapsed() < Duration::from_secs(20) {
                    std::thread::sleep(Duration::from_millis(1));
                }
                self.left.store(true, SeqCst);
            }

            /// A helper has claimed its first block and not run it yet.
            pub(crate) fn hold_after_claim(&self) {
                self.claimed.store(true, SeqCst);
                std::thread::sleep(self.hold);
            }
        }

        thread_local! {
            static NEXT: Cell<Option<&'static Hook>> = const { Cell::new(None) };
        }

        /// The hook of this thread's next team call (set by a test), taken.
        pub(crate) fn take_hook() -> Option<&'static Hook> {
            NEXT.with(Cell::take)
        }

        /// The hook tests share the one pool: one at a time.
        static HOOKED: Mutex<()> = Mutex::new(());

        /// Waits (at most 5 s) for `flag`.
        fn wait_for(flag: &AtomicBool) -> bool {
            let t = Instant::now();
            while !flag.load(SeqCst) {
                if t.elapsed() > Duration::from_secs(5) {
                    return false;
                }
                std::thread::sleep(Duration::from_millis(1));
            }
            true
        }

        /// One team call over `data` (blocks of 16): every element gets +1 and the thread
        /// that ran it is counted as the caller's or not; the first block first waits for
        /// `gate`. Retried while another test holds the pool (the call then went to
        /// `rayon::scope`, where the hook does nothing).
        fn hooked_call(
            hook: &'static Hook,
            gate: &AtomicBool,
            data: &mut [f32],
        ) -> (super::Outcome, usize) {
            let caller = std::thread::current().id();
            for _ in 0..20 {
                data.fill(0.0);
                let by_others = AtomicUsize::new(0);
                let first = AtomicBool::new(true);
                let f = |part: &mut [f32]| {
                    if first.swap(false, SeqCst) {
                        wait_for(gate);
                    }
                    if std::thread::current().id() != caller {
                        by_others.fetch_add(part.len(), SeqCst);
                    }
                    for v in part.iter_mut() {
                        *v += 1.0;
                    }
                };
                NEXT.with(|c| c.set(Some(hook)));
                let len = data.len();
                let o = run(&mut *data, len, 16, 1, 0, &f);
                NEXT.with(|c| c.set(None));
                if o.pooled {
                    return (o, by_others.load(SeqCst));
                }
                std::thread::sleep(Duration::from_millis(20));
            }
            panic!("the pool stayed taken");
        }

        /// A helper that has read the open call but comes late to its first claim never
        /// holds the caller up: the caller runs every block, returns while the helper is
        /// still held, and the helper then touches nothing of the call.
        #[test]
        fn a_late_helper_leaves_the_call_to_the_caller() {
            static HOOK: Hook = Hook::new(true, Duration::ZERO);
            let _one = HOOKED
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            let mut data = vec![0.0f32; 16 * 64];
            let (o, by_others) = hooked_call(&HOOK, &HOOK.entered, &mut data);
            // Read at once: the helper is still in the hook unless the caller waited 20 s.
            let still_held = !HOOK.left.load(SeqCst);
            HOOK.release.store(true, SeqCst);
            assert!(HOOK.entered.load(SeqCst), "the helper joined the call");
            assert!(
                still_held,
                "the caller waited for a helper that had claimed nothing"
            );
            assert_eq!(by_others, 0);
            assert_eq!(o.mine, data.len());
            assert!(data.iter().all(|&v| v == 1.0));
            assert!(wait_for(&HOOK.left));
            // The pool works on after it.
            let mut data = vec![0.0f32; 16 * 64];
            let f = |part: &mut [f32]| part.iter_mut().for_each(|v| *v += 2.0);
            let len = data.len();
            run(&mut data[..], len, 16, 1, 0, &f);
            assert!(data.iter().all(|&v| v == 2.0));
        }

        /// A helper that holds a claimed block (preempted, say) keeps the caller waiting
        /// (parked: the helper's unpark ends the wait), every element is run once, and the
        /// chooser, which had a fast serial call of the kind, then runs the next ones serially.
        #[test]
        fn a_helper_holding_a_block_is_waited_for_and_the_chooser_learns() {
            static HOOK: Hook = Hook::new(false, Duration::from_millis(50));
            let _one = HOOKED
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            let mut data = vec![0.0f32; 16 * 64];
            let (o, by_others) = hooked_call(&HOOK, &HOOK.claimed, &mut data);
            assert!(HOOK.claimed.load(SeqCst), "the helper claimed a block");
            assert!(by_others >= 16, "the helper ran its block");
            assert!(data.iter().all(|&v| v == 1.0), "every element once");
            assert_eq!(o.mine + by_others, data.len());
            assert!(o.wall_ns >= 50e6, "the caller waited for the held block");
            // A quiet split call of the same kind first (1 ms), then this one: the split
            // average is far past the fastest, and the fourth call after is a serial probe;
            // a serial call in 1 ms beats the split average, so the kind goes serial.
            let (mut c, key, len) = (Chooser::NEW, 1 << 63, data.len() as f64);
            assert_eq!(c.choose(key), Way::Split);
            c.record(key, Way::Split, 1e6 / len);
            assert_eq!(c.choose(key), Way::Split);
            c.record(key, Way::Split, o.wall_ns / len);
            assert_eq!(c.choose(key), Way::Split);
            assert_eq!(c.choose(key), Way::Serial, "the probe, four calls on");
            c.record(key, Way::Serial, 1e6 / len);
            assert_eq!(c.way(key), Some(Way::Serial));
            assert_eq!(c.choose(key), Way::Serial);
        }

        /// Drives kind `key` for `calls` calls whose split and serial times are `split` and
        /// `serial` ns an element; returns how many ran split.
        fn drive(c: &mut Chooser, key: u64, calls: usize, split: f64, serial: f64) -> usize {
            let mut splits = 0;
            for _ in 0..calls {
                let way = c.choose(key);
                let ns = match way {
                    Way::Split => {
                        splits += 1;
                        split
                    }
                    Way::Serial => serial,
                };
                c.record(key, way, ns);
            }
            splits
        }

        /// The chooser's arithmetic, every count worked out by hand from its rules: a quiet
        /// machine (split calls as fast as the fastest) never runs a serial call; split
        /// calls turned slow bring a serial probe, which keeps the split while it is still
        /// faster (the interval doubling) and turns the kind serial once it is not; while
        /// serial, split probes every 4, 8, ... 128 calls; a probe that finds the split fast
        /// again turns it back; one slow split call on a quiet machine costs one serial
        /// probe; kinds are apart and the oldest is forgotten; times that are not finite
        /// teach nothing.
        #[test]
        fn the_chooser_splits_unless_split_calls_turn_slow() {
            let (a, b) = (kind(Cost { bytes: 24, ns: 1.0 }, 1 << 20), 1 << 63 | 7);
            assert_ne!(a, kind(Cost { bytes: 24, ns: 1.0 }, 1 << 21));
            assert_ne!(a, kind(Cost { bytes: 32, ns: 1.0 }, 1 << 20));
            assert_eq!(a, kind(Cost { bytes: 24, ns: 1.0 }, (1 << 21) - 1));
            let mut c = Chooser::NEW;
            // Quiet: split twice as fast as serial, and no serial call at all.
            assert_eq!(drive(&mut c, a, 1000, 1.0, 2.0), 1000);
            assert_eq!(c.choose(b), Way::Split, "another kind knows nothing of it");
            // Busy: split calls take 4 (serial 2). The first moves the average to 1.75
            // (trouble), the next call is a serial probe, which the split average still
            // beats (0.95 x 1.75 <= 2); seven split calls later (the interval doubled to
            // 8) the average is 3.70 and the next probe turns the kind serial.
            assert_eq!(drive(&mut c, a, 10, 4.0, 2.0), 8);
            assert_eq!(c.way(a), Some(Way::Serial));
            // Serial: one split probe after 4, 8, 16, 32, 64, 128 and 128 calls, each
            // confirming serial.
            let calls = 4 + 8 + 16 + 32 + 64 + 128 + 128;
            assert_eq!(drive(&mut c, a, calls, 4.0, 2.0), 7);
            assert_eq!(c.way(a), Some(Way::Serial));
            // Quiet again: the next probe (128 calls on) finds the split fast and turns the
            // kind back; from then on, nothing but split calls.
            assert_eq!(drive(&mut c, a, 128, 1.0, 2.0), 1);
            assert_eq!(c.way(a), Some(Way::Split));
            assert_eq!(drive(&mut c, a, 100, 1.0, 2.0), 100);
            // One slow split call (3) on the quiet machine: one serial probe, which the
            // split wins; then the average falls back below the trouble line.
            assert_eq!(drive(&mut c, a, 1, 3.0, 2.0), 1);
            assert_eq!(drive(&mut c, a, 10, 1.0, 2.0), 9);
            assert_eq!(drive(&mut c, a, 100, 1.0, 2.0), 100);
            assert_eq!(c.way(a), Some(Way::Split));
            // Not finite: nothing learnt.
            let mut c = Chooser::NEW;
            c.record(a, Way::Split, f64::NAN);
            c.record(a, Way::Split, f64::INFINITY);
            assert_eq!(drive(&mut c, a, 100, 1.0, 2.0), 100);
            // More kinds than slots: the oldest is forgotten, the chooser keeps working.
            for k in 0..(2 * ARMS as u64) {
                drive(&mut c, 1 << 63 | k, 3, 1.0, 2.0);
            }
            assert_eq!(c.way(1 << 63), None);
            assert_eq!(c.way(1 << 63 | (2 * ARMS as u64 - 1)), Some(Way::Split));
        }

        /// A panic payload whose `Drop` panics.
        struct Bomb(usize);

        impl Drop for Bomb {
            fn drop(&mut self) {
                panic!("the payload of block {} was dropped", self.0);
            }
        }

        /// Every block panics with a payload whose `Drop` panics: the team keeps the first,
        /// forgets the others, returns only once every block has finished (none is still
        /// running on a worker), and re-raises the original payload.
        #[test]
        fn panicking_payloads_never_unwind_out_of_the_wait() {
            let blocks = 6;
            let mut data = vec![0.0f32; 16 * blocks];
            for (b, c) in data.chunks_mut(16).enumerate() {
                c[0] = b as f32;
            }
            let (running, done) = (AtomicUsize::new(0), AtomicUsize::new(0));
            // Each 16-float chunk counts once, whatever the parts hold.
            let f = |part: &mut [f32]| {
                running.fetch_add(1, SeqCst);
                std::thread::sleep(Duration::from_millis(20));
                for c in part.chunks_mut(16) {
                    c[1] = 1.0;
                }
                let b = part[0] as usize;
                running.fetch_sub(1, SeqCst);
                done.fetch_add(part.len() / 16, SeqCst);
                panic_any(Bomb(b));
            };
            let r = catch_unwind(AssertUnwindSafe(|| {
                run(&mut data[..], 16 * blocks, 16, 1, 0, &f)
            }));
            // Read at once: had the caller unwound early, a worker's block would still sleep.
            let (running, done) = (running.load(SeqCst), done.load(SeqCst));
            let payload = r.expect_err("the blocks panicked");
            let bomb = match payload.downcast::<Bomb>() {
                Ok(b) => b,
                Err(other) => {
                    let msg = other.downcast_ref::<String>().cloned().unwrap_or_default();
                    core::mem::forget(other);
                    panic!("not the original payload: {msg}");
                }
            };
            assert!(bomb.0 < blocks);
            core::mem::forget(bomb);
            assert_eq!((running, done), (0, blocks));
            assert!(data.chunks(16).all(|c| c[1] == 1.0));
        }
    }
}
