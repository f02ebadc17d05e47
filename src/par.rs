//! Splitting batch calls across cores with rayon (feature `parallel`): plumbing only, no
//! maths.
//!
//! [`for_each`] cuts a batch into chunks whose boundaries are multiples of
//! [`LANES`](crate::batch::LANES) elements (so only the last chunk has a partial vector),
//! never smaller than [`MIN_TASK`] elements, and hands each chunk to one call of the kernel:
//! never a closure per element. Without the `parallel` feature, or below
//! [`MIN_TASK`] × 2 elements, it calls the kernel once on the whole batch. Because every
//! element goes through the same operations wherever a chunk boundary falls, parallel output
//! is bit-identical to serial output.

/// The smallest chunk worth a task: below about 16 K elements a task's start-up costs more
/// than it saves.
pub const MIN_TASK: usize = 16 * 1024;

/// Chunks per thread when the batch is large: a few, so a slow core does not hold up the
/// call.
pub const TASKS_PER_THREAD: usize = 4;

/// Something that can be cut at an element index into two disjoint parts that can go to
/// different threads: a slice, an array or a pair of them.
pub trait Split: Sized + Send {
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

/// A flat buffer of `x, y, z` triples, split at a point index (three floats a point).
#[derive(Debug)]
pub struct Triples<S>(pub S);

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
pub struct Strided<'a> {
    /// The floats, from the first element's `x` to the last one's `z`.
    pub buf: &'a mut [f32],
    /// Floats from one element to the next (at least 3).
    pub stride: usize,
}

impl Split for Strided<'_> {
    #[inline]
    fn split_at(self, mid: usize) -> (Self, Self) {
        let at = (mid * self.stride).min(self.buf.len());
        let (a, b) = self.buf.split_at_mut(at);
        let stride = self.stride;
        (Strided { buf: a, stride }, Strided { buf: b, stride })
    }
}

/// The chunk size [`for_each`] stops splitting at, for `len` elements.
#[must_use]
pub fn grain(len: usize) -> usize {
    grain_with(len, MIN_TASK)
}

fn grain_with(len: usize, min_task: usize) -> usize {
    #[cfg(feature = "parallel")]
    let threads = rayon::current_num_threads().max(1);
    #[cfg(not(feature = "parallel"))]
    let threads = 1;
    min_task.max(len.div_ceil(threads * TASKS_PER_THREAD))
}

/// Calls `f` on chunks of `parts` (which holds `len` elements) that together cover it once:
/// in parallel when `parallel` is set, the `parallel` feature is on and `len` is at least
/// `2 * MIN_TASK`; as one call otherwise.
pub fn for_each<S: Split, F: Fn(S) + Sync>(parts: S, len: usize, parallel: bool, f: &F) {
    for_each_min(parts, len, parallel, MIN_TASK, f);
}

/// [`for_each`] with the smallest task given in elements (rounded up to
/// [`LANES`](crate::batch::LANES)): for workloads that cost far more than a memory pass per
/// element (ScLERP: about 15 ns), where a smaller batch already pays for a task.
pub fn for_each_min<S: Split, F: Fn(S) + Sync>(
    parts: S,
    len: usize,
    parallel: bool,
    min_task: usize,
    f: &F,
) {
    let min_task = min_task.max(1).div_ceil(crate::batch::LANES) * crate::batch::LANES;
    #[cfg(feature = "parallel")]
    if parallel && len >= 2 * min_task && rayon::current_num_threads() > 1 {
        split(parts, len, grain_with(len, min_task), f);
        return;
    }
    let _ = (len, parallel, min_task);
    f(parts);
}

#[cfg(feature = "parallel")]
fn split<S: Split, F: Fn(S) + Sync>(parts: S, len: usize, grain: usize, f: &F) {
    use crate::batch::LANES;
    if len <= grain || len < 2 * LANES {
        f(parts);
        return;
    }
    let mid = (len / 2).div_ceil(LANES) * LANES;
    let (a, b) = parts.split_at(mid);
    rayon::join(|| split(a, mid, grain, f), || split(b, len - mid, grain, f));
}
