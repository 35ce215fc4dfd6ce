//! Multi-view tracks from pairwise matches: union-find over (view, keypoint) nodes.

use std::collections::BTreeMap;

/// Verified matches between two views: pairs of keypoint indices `(in view_a, in view_b)`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PairMatches {
    /// Index of the first view.
    pub view_a: usize,
    /// Index of the second view.
    pub view_b: usize,
    /// Keypoint index in `view_a` and in `view_b` of each match.
    pub matches: Vec<(usize, usize)>,
}

/// A track: one keypoint in each of at least two distinct views, sorted by view.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KeypointTrack {
    /// `(view, keypoint index)`, views strictly increasing.
    pub observations: Vec<(usize, usize)>,
}

/// What the track builder kept and dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct TrackStats {
    /// Connected components with at least two nodes.
    pub components: usize,
    /// Components dropped because they hold two keypoints of the same view.
    pub inconsistent: usize,
}

/// Disjoint-set forest with path halving and union by size.
#[derive(Debug)]
struct UnionFind {
    parent: Vec<usize>,
    size: Vec<usize>,
}

impl UnionFind {
    fn new(n: usize) -> Self {
        Self {
            parent: (0..n).collect(),
            size: vec![1; n],
        }
    }

    fn find(&mut self, mut x: usize) -> usize {
        while self.parent[x] != x {
            self.parent[x] = self.parent[self.parent[x]];
            x = self.parent[x];
        }
        x
    }

    fn union(&mut self, a: usize, b: usize) {
        let (mut ra, mut rb) = (self.find(a), self.find(b));
        if ra == rb {
            return;
        }
        if self.size[ra] < self.size[rb] {
            std::mem::swap(&mut ra, &mut rb);
        }
        self.parent[rb] = ra;
        self.size[ra] += self.size[rb];
    }
}

/// Errors of the track builder.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TrackError {
    /// A match names a view that does not exist.
    #[error("matches name view {view}, but there are {views} views")]
    UnknownView {
        /// The offending view index.
        view: usize,
        /// Number of views.
        views: usize,
    },
    /// A match names a keypoint that does not exist.
    #[error("match names keypoint {keypoint} of view {view}, which has {keypoints} keypoints")]
    UnknownKeypoint {
        /// View index.
        view: usize,
        /// The offending keypoint index.
        keypoint: usize,
        /// Number of keypoints in that view.
        keypoints: usize,
    },
    /// A pair matches a view with itself.
    #[error("matches pair view {view} with itself")]
    SameView {
        /// View index.
        view: usize,
    },
}

/// Joins pairwise matches into tracks and drops inconsistent ones.
///
/// # Method
/// Every keypoint of every view is a node; every match is an edge. The connected
/// components (union-find) are the candidate tracks. A component that contains two
/// different keypoints of the same view is inconsistent (some match in it is wrong, and
/// which one cannot be told from the graph alone) and is dropped whole.
///
/// # Reference
/// Moulon & Monasse, "Unordered feature tracking made fast and easy", CVMP 2012.
///
/// # Errors
/// A match naming an unknown view or keypoint, or a pair of a view with itself.
pub fn build_tracks(
    keypoints_per_view: &[usize],
    pairs: &[PairMatches],
) -> Result<(Vec<KeypointTrack>, TrackStats), TrackError> {
    let views = keypoints_per_view.len();
    let mut offsets = Vec::with_capacity(views + 1);
    offsets.push(0usize);
    for &n in keypoints_per_view {
        offsets.push(offsets.last().copied().unwrap_or(0) + n);
    }
    let node = |view: usize, keypoint: usize| -> Result<usize, TrackError> {
        if view >= views {
            return Err(TrackError::UnknownView { view, views });
        }
        if keypoint >= keypoints_per_view[view] {
            return Err(TrackError::UnknownKeypoint {
                view,
                keypoint,
                keypoints: keypoints_per_view[view],
            });
        }
        Ok(offsets[view] + keypoint)
    };
    let total = offsets[views];
    let mut forest = UnionFind::new(total);
    let mut touched = vec![false; total];
    for pair in pairs {
        if pair.view_a == pair.view_b {
            return Err(TrackError::SameView { view: pair.view_a });
        }
        for &(ka, kb) in &pair.matches {
            let (a, b) = (node(pair.view_a, ka)?, node(pair.view_b, kb)?);
            touched[a] = true;
            touched[b] = true;
            forest.union(a, b);
        }
    }
    let mut components: BTreeMap<usize, Vec<(usize, usize)>> = BTreeMap::new();
    for view in 0..views {
        for keypoint in 0..keypoints_per_view[view] {
            let id = offsets[view] + keypoint;
            if touched[id] {
                let root = forest.find(id);
                components.entry(root).or_default().push((view, keypoint));
            }
        }
    }
    let mut stats = TrackStats::default();
    let mut tracks = Vec::new();
    for (_, observations) in components {
        stats.components += 1;
        // Nodes were pushed in (view, keypoint) order, so a repeated view is adjacent.
        if observations.windows(2).any(|w| w[0].0 == w[1].0) {
            stats.inconsistent += 1;
            continue;
        }
        tracks.push(KeypointTrack { observations });
    }
    Ok((tracks, stats))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair(view_a: usize, view_b: usize, matches: &[(usize, usize)]) -> PairMatches {
        PairMatches {
            view_a,
            view_b,
            matches: matches.to_vec(),
        }
    }

    #[test]
    fn chains_of_matches_join_into_one_track() {
        let pairs = [
            pair(0, 1, &[(3, 5)]),
            pair(1, 2, &[(5, 0)]),
            pair(2, 3, &[(0, 7)]),
        ];
        let (tracks, stats) = build_tracks(&[4, 6, 1, 8], &pairs).unwrap();
        assert_eq!(stats.inconsistent, 0);
        assert_eq!(tracks.len(), 1);
        assert_eq!(tracks[0].observations, vec![(0, 3), (1, 5), (2, 0), (3, 7)]);
    }

    #[test]
    fn a_track_with_two_keypoints_in_one_view_is_dropped() {
        // 0:1 - 1:2 - 2:0 - 0:2 closes a loop onto a different keypoint of view 0.
        let pairs = [
            pair(0, 1, &[(1, 2), (0, 0)]),
            pair(1, 2, &[(2, 0), (0, 1)]),
            pair(0, 2, &[(2, 0)]),
        ];
        let (tracks, stats) = build_tracks(&[3, 3, 2], &pairs).unwrap();
        assert_eq!(stats.components, 2);
        assert_eq!(stats.inconsistent, 1);
        assert_eq!(tracks.len(), 1);
        assert_eq!(tracks[0].observations, vec![(0, 0), (1, 0), (2, 1)]);
    }

    #[test]
    fn every_track_has_distinct_sorted_views_and_uses_each_keypoint_once() {
        let pairs = [
            pair(0, 1, &[(0, 0), (1, 1), (2, 2)]),
            pair(1, 2, &[(0, 0), (1, 2)]),
            pair(0, 2, &[(0, 0), (2, 1)]),
        ];
        let (tracks, _) = build_tracks(&[3, 3, 3], &pairs).unwrap();
        let mut seen = std::collections::HashSet::new();
        for track in &tracks {
            assert!(track.observations.len() >= 2);
            assert!(track.observations.windows(2).all(|w| w[0].0 < w[1].0));
            for obs in &track.observations {
                assert!(seen.insert(*obs), "keypoint {obs:?} in two tracks");
            }
        }
    }

    #[test]
    fn unknown_views_and_keypoints_are_rejected() {
        let err = build_tracks(&[2, 2], &[pair(0, 2, &[(0, 0)])]).unwrap_err();
        assert_eq!(
            err.to_string(),
            "matches name view 2, but there are 2 views"
        );
        let err = build_tracks(&[2, 2], &[pair(0, 1, &[(0, 5)])]).unwrap_err();
        assert_eq!(
            err.to_string(),
            "match names keypoint 5 of view 1, which has 2 keypoints"
        );
        let err = build_tracks(&[2, 2], &[pair(1, 1, &[(0, 1)])]).unwrap_err();
        assert_eq!(err.to_string(), "matches pair view 1 with itself");
    }
}
