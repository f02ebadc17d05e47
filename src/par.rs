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
//! after the last block was claimed find nothing and leave). Because every element goes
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

/// Blocks per team member at most (for balance when a member is slow).
const BLOCKS_PER_THREAD: usize = 8;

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
            team::run(parts, len, block, threads - 1, policy.spin_ns(), f);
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
    use super::{record_join, Split};
    use std::any::Any;
    use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
    use std::ptr;
    use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicU64, AtomicUsize, Ordering::SeqCst};
    use std::sync::{Mutex, OnceLock, PoisonError};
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

    /// The blocks not yet claimed: the rest of the parts, cut one block off at each claim
    /// (so no list of parts is made).
    struct Claim<S> {
        /// Elements in `rest`.
        left: usize,
        /// The unclaimed elements (`None` once every block is claimed).
        rest: Option<S>,
    }

    /// The type-independent part of a call, first in [`Call`] so a helper reaches it (and
    /// the call's `work`) through a thin pointer.
    struct Head {
        /// `work` of the [`Call`] this head starts.
        work: unsafe fn(*const Head, bool),
        /// When the caller started the team (helpers measure how late they join).
        start: Instant,
        /// The first block's panic payload. Later ones are forgotten, not dropped: a
        /// payload's `Drop` may panic itself, and nothing may unwind out of the team before
        /// the wait.
        panic: Mutex<Option<Payload>>,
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
        /// Claims and runs blocks until none is left; a helper (`leave_last`) stops before
        /// the last block and leaves it to the caller, so a helper that joins late (its
        /// caches cold, or its core shared) never holds the caller up by more than a block
        /// of its own.
        fn work(&self, leave_last: bool) {
            loop {
                let part = {
                    let mut c = self.claim.lock().unwrap_or_else(PoisonError::into_inner);
                    let take = self.block.min(c.left);
                    if leave_last && take >= c.left {
                        return;
                    }
                    let Some(rest) = c.rest.take() else {
                        return;
                    };
                    if take < c.left {
                        let (a, b) = rest.split_at(take);
                        c.rest = Some(b);
                        c.left -= take;
                        a
                    } else {
                        c.left = 0;
                        rest
                    }
                };
                if let Err(p) = catch_unwind(AssertUnwindSafe(|| (self.f)(part))) {
                    keep_panic(&self.head, p);
                }
            }
        }

        /// [`work`](Self::work) through the head's pointer.
        ///
        /// # Safety
        /// `head` points to the `head` of a live `Call<S, F>` of these types.
        unsafe fn work_erased(head: *const Head, leave_last: bool) {
            // SAFETY: `Call` is `repr(C)` with `head` first, so the pointer to the head is
            // a pointer to the call; the caller guarantees it is live and of these types.
            let call = unsafe { &*head.cast::<Self>() };
            call.work(leave_last);
        }
    }

    /// Keeps `p` when it is the first payload; forgets it otherwise (never drops one here:
    /// its `Drop` could panic). Storing cannot panic, so the lock is never poisoned by this; a
    /// poisoned lock is used all the same.
    fn keep_panic(head: &Head, p: Payload) {
        let mut slot = head.panic.lock().unwrap_or_else(PoisonError::into_inner);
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
    /// The protocol: a caller takes the pool (`BUSY`), publishes its call's head in `JOB`,
    /// bumps `EPOCH` and unparks the helpers that sleep. A helper that sees a new epoch counts
    /// itself in `ACTIVE`, then reads `JOB` and, if it is not null, claims blocks. The caller
    /// claims blocks until none is left, sets `JOB` to null and waits until `ACTIVE` is 0:
    /// every helper that read the pointer was counted before it read it (all `SeqCst`), so
    /// the call (on the caller's stack) outlives every use of it, and every block claimed by
    /// a helper is finished.
    struct Pool {
        helpers: Vec<Helper>,
    }

    struct Helper {
        thread: Thread,
        sleeping: &'static AtomicBool,
    }

    static POOL: OnceLock<Pool> = OnceLock::new();
    static BUSY: AtomicBool = AtomicBool::new(false);
    static JOB: AtomicPtr<Head> = AtomicPtr::new(ptr::null_mut());
    static EPOCH: AtomicU64 = AtomicU64::new(0);
    static ACTIVE: AtomicUsize = AtomicUsize::new(0);

    /// How long, in nanoseconds, a helper keeps spinning for the next call after one before
    /// it parks: the spin of the last call published (its engine's
    /// [`Policy::spin_ns`](super::Policy::spin_ns)).
    static SPIN_NS: AtomicU64 = AtomicU64::new(super::DEFAULT_SPIN_NS);

    /// Helpers that have started (their thread's own set-up, allocations included, done).
    static STARTED: AtomicUsize = AtomicUsize::new(0);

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
    /// published call, repeat.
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
                if !spins.is_multiple_of(64) || idle.elapsed() < spin {
                    core::hint::spin_loop();
                    continue;
                }
                sleeping.store(true, SeqCst);
                if EPOCH.load(SeqCst) == seen {
                    std::thread::park();
                }
                sleeping.store(false, SeqCst);
            }
            ACTIVE.fetch_add(1, SeqCst);
            let head = JOB.load(SeqCst);
            if !head.is_null() {
                // SAFETY: read while counted in ACTIVE: the caller does not return before
                // ACTIVE is 0 after nulling JOB, so the call is alive until this helper
                // uncounts itself below; `work` is the call's own function.
                unsafe {
                    let late = (*head).start.elapsed().as_nanos();
                    record_join(u64::try_from(late).unwrap_or(u64::MAX));
                    ((*head).work)(head, true);
                }
            }
            ACTIVE.fetch_sub(1, SeqCst);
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
    ) {
        let block = block.max(1);
        // Helpers worth waking: at most one fewer than the blocks.
        let wake = len.div_ceil(block).max(1) - 1;
        let call = Call {
            head: Head {
                work: Call::<S, F>::work_erased,
                start: Instant::now(),
                panic: Mutex::new(None),
            },
            claim: Mutex::new(Claim {
                left: len,
                rest: Some(parts),
            }),
            block,
            f,
        };
        let plain = rayon::current_thread_index().is_none();
        if plain && BUSY.compare_exchange(false, true, SeqCst, SeqCst).is_ok() {
            let pool = pool(helpers);
            // From the publication to the end of the wait nothing may unwind: a helper
            // could still be running a block of `parts` or reading the call.
            let guard = AbortIfPanic;
            JOB.store(ptr::from_ref(&call.head).cast_mut(), SeqCst);
            SPIN_NS.store(spin_ns, SeqCst);
            EPOCH.fetch_add(1, SeqCst);
            for h in pool.helpers.iter().take(wake) {
                if h.sleeping.load(SeqCst) {
                    h.thread.unpark();
                }
            }
            call.work(false);
            JOB.store(ptr::null_mut(), SeqCst);
            let mut spins = 0u32;
            while ACTIVE.load(SeqCst) != 0 {
                if spins < 256 {
                    core::hint::spin_loop();
                    spins += 1;
                } else {
                    std::thread::yield_now();
                }
            }
            core::mem::forget(guard);
            BUSY.store(false, SeqCst);
        } else {
            let n = helpers.min(wake);
            let call = &call;
            rayon::scope(|s| {
                for _ in 0..n {
                    s.spawn(move |_| {
                        let late = call.head.start.elapsed().as_nanos();
                        record_join(u64::try_from(late).unwrap_or(u64::MAX));
                        call.work(true);
                    });
                }
                call.work(false);
            });
        }
        let p = call
            .head
            .panic
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .take();
        if let Some(p) = p {
            resume_unwind(p);
        }
    }

    #[cfg(test)]
    mod tests {
        use super::run;
        use std::panic::{catch_unwind, panic_any, AssertUnwindSafe};
        use std::sync::atomic::{AtomicUsize, Ordering::SeqCst};
        use std::time::Duration;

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
