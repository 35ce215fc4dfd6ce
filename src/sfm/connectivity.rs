//! Connectivity of a camera graph: which cameras no path of edges links to camera 0.

use std::collections::VecDeque;

/// Cameras that no path of edges connects to camera 0, in increasing order: a breadth-first
/// search from camera 0 over the edges taken both ways (endpoints from `cameras` on are
/// ignored).
pub fn unreached_from_first(
    cameras: usize,
    edges: impl Iterator<Item = (usize, usize)> + Clone,
) -> Vec<usize> {
    let mut reached = vec![false; cameras];
    if cameras == 0 {
        return Vec::new();
    }
    reached[0] = true;
    let mut queue = VecDeque::from([0]);
    while let Some(camera) = queue.pop_front() {
        for (a, b) in edges.clone() {
            let other = if a == camera {
                b
            } else if b == camera {
                a
            } else {
                continue;
            };
            if other < cameras && !reached[other] {
                reached[other] = true;
                queue.push_back(other);
            }
        }
    }
    (0..cameras).filter(|&c| !reached[c]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reachability_follows_edges_in_both_directions() {
        let edges = [(1, 2), (2, 0), (3, 4)];
        assert_eq!(unreached_from_first(5, edges.iter().copied()), vec![3, 4]);
        assert!(unreached_from_first(3, edges.iter().copied()).is_empty());
    }
}
