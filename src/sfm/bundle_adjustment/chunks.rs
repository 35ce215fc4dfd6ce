//! Fixed chunks of the points or the observations, run on rayon's pool and summed in chunk
//! order.

use std::ops::Range;

use rayon::prelude::*;

/// Points per task of the linearisation and the elimination, and observations per task of
/// the cost. The tasks' partial sums are added in task order, so a result does not depend
/// on the number of threads. Work of one chunk (up to 512 points, up to 2048 observations
/// for the cost) runs on the calling thread without entering rayon's pool: a problem of
/// 3 cameras x 20 points is adjusted on one thread.
pub(super) const POINT_CHUNK: usize = 512;
pub(super) const OBSERVATION_CHUNK: usize = 2048;

/// The consecutive ranges of `chunk` items of `0..len`.
pub(super) fn chunk_ranges(len: usize, chunk: usize) -> impl Iterator<Item = Range<usize>> {
    (0..len)
        .step_by(chunk)
        .map(move |start| start..(start + chunk).min(len))
}

/// The ranges of points of the linearisation's and the elimination's tasks: at least one,
/// so that every buffer of a task is written.
pub(super) fn point_ranges(len: usize) -> Vec<Range<usize>> {
    let mut ranges: Vec<Range<usize>> = chunk_ranges(len, POINT_CHUNK).collect();
    if ranges.is_empty() {
        ranges.push(0..0);
    }
    ranges
}

/// `f` of each task, in order; on rayon's pool when there are several.
pub(super) fn run_tasks<C: Send, T: Send>(tasks: Vec<C>, f: impl Fn(C) -> T + Sync) -> Vec<T> {
    if tasks.len() <= 1 {
        tasks.into_iter().map(f).collect()
    } else {
        tasks.into_par_iter().map(&f).collect()
    }
}

/// `f` of each consecutive range of `chunk` items of `0..len`, in order; on rayon's pool
/// when there are several.
pub(super) fn in_chunks<T: Send>(
    len: usize,
    chunk: usize,
    f: impl Fn(Range<usize>) -> T + Sync,
) -> Vec<T> {
    run_tasks(chunk_ranges(len, chunk).collect(), f)
}

/// `slice` cut into consecutive pieces of the given lengths.
pub(super) fn split_into<T>(
    mut slice: &mut [T],
    lengths: impl Iterator<Item = usize>,
) -> Vec<&mut [T]> {
    lengths
        .map(|length| {
            let (head, tail) = std::mem::take(&mut slice).split_at_mut(length);
            slice = tail;
            head
        })
        .collect()
}
