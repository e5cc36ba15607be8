//! Obstacles seen by the cameras, tested the visual way: a roadmap node is
//! blocked when its stored arm silhouette overlaps the (dilated) obstacle
//! silhouette in *both* views. No CAD model of the obstacle is needed.
//!
//! Assumptions, and why the test is conservative:
//! - If the arm and the obstacle share a point in space, that point projects
//!   into both silhouettes in each view, so overlap in both views is
//!   *necessary* for a collision. It is not sufficient: the arm may pass in
//!   front of or behind the obstacle in one view and beside it in the other
//!   and still be blocked. The test never misses a collision at a node whose
//!   silhouette is exact; it may refuse free nodes.
//! - Both cameras see the whole workspace: a contact outside either view
//!   cannot be detected.
//! - Silhouettes are downscaled (220x165 cells) and thresholded, and
//!   configurations between nodes are judged by their nearest stored
//!   silhouette. The dilation margin (`plan.obstacle_margin_cells`) must
//!   cover both losses: the cells thresholding drops at the silhouettes'
//!   edges, and how far the arm's image moves between neighbouring nodes.
//! - The obstacle silhouette is the obstacle alone: the scene's foreground
//!   with the arm absent (or its silhouette removed), taken by the same
//!   cameras the roadmap's silhouettes were.

use std::cell::Cell;

use super::kdtree::KdTree;
use super::mask::PackedMask;
use crate::learn::Silhouettes;

/// One view's dilated obstacle and the words it occupies.
#[derive(Debug, Clone)]
struct View {
    mask: PackedMask,
    words: Option<(usize, usize)>,
}

/// An obstacle's silhouettes in both views, dilated by the margin.
#[derive(Debug, Clone)]
pub struct VisualObstacle {
    views: [View; 2],
}

impl VisualObstacle {
    /// From the obstacle's silhouette in each view (same cell grid as the
    /// roadmap's node silhouettes), dilated by `margin_cells`.
    pub fn new(masks: [PackedMask; 2], margin_cells: u32) -> Self {
        let views = masks.map(|m| {
            let mask = m.dilate(margin_cells);
            let words = mask.occupied_words();
            View { mask, words }
        });
        Self { views }
    }

    /// Cell grid `(width, height)` of each view.
    pub fn size(&self) -> [(u32, u32); 2] {
        [0, 1].map(|c| (self.views[c].mask.width(), self.views[c].mask.height()))
    }

    /// The dilated obstacle silhouettes.
    pub fn masks(&self) -> [&PackedMask; 2] {
        [&self.views[0].mask, &self.views[1].mask]
    }

    /// Whether the obstacle is absent from either view (then it blocks nothing).
    pub fn is_empty(&self) -> bool {
        self.views.iter().any(|v| v.words.is_none())
    }

    /// Whether an arm with silhouettes `sil` (the words of one image per
    /// view, on the obstacle's cell grid) is blocked.
    pub fn blocks(&self, sil: [&[u64]; 2]) -> bool {
        self.views.iter().zip(sil).all(|(v, s)| match v.words {
            None => false,
            Some((first, last)) => v.mask.words()[first..=last]
                .iter()
                .zip(&s[first..=last])
                .any(|(a, b)| a & b != 0),
        })
    }
}

/// The node whose silhouettes best explain a foreground seen in both views
/// (`foreground[cam]` on the silhouettes' grid): most silhouette cells
/// inside the foreground, fewest outside (score `2 |S ∩ F| - |S|` summed
/// over the views). An obstacle in the scene only adds foreground, so this
/// finds the arm where a regression on the whole image may not.
pub fn explaining_node(silhouettes: &Silhouettes, foreground: [&PackedMask; 2]) -> Option<usize> {
    let score = |k: usize| -> i64 {
        (0..2)
            .map(|cam| {
                silhouettes
                    .image(k, cam)
                    .iter()
                    .zip(foreground[cam].words())
                    .map(|(s, f)| 2 * (s & f).count_ones() as i64 - s.count_ones() as i64)
                    .sum::<i64>()
            })
            .sum()
    };
    (0..silhouettes.len()).max_by_key(|&k| (score(k), std::cmp::Reverse(k)))
}

/// Which roadmap nodes an obstacle blocks, and how far (weighted joint
/// space) each node is from the nearest blocked one, to skip sampling moves
/// that cannot come near the obstacle.
pub(super) struct VisualBlock {
    pub blocked: Vec<bool>,
    blocked_tree: KdTree,
    /// Memoised distance from each node to the nearest blocked node (NaN: not yet known).
    clearance: Vec<Cell<f64>>,
}

impl VisualBlock {
    /// Blocks the nodes whose silhouettes `obstacle` blocks; `scaled` holds
    /// the nodes' weighted coordinates, `dim` per node.
    pub fn new(
        obstacle: &VisualObstacle,
        silhouettes: &Silhouettes,
        scaled: &[f64],
        dim: usize,
    ) -> Self {
        let blocked: Vec<bool> = if obstacle.is_empty() {
            vec![false; silhouettes.len()]
        } else {
            (0..silhouettes.len())
                .map(|k| obstacle.blocks([silhouettes.image(k, 0), silhouettes.image(k, 1)]))
                .collect()
        };
        let ids: Vec<u32> = (0..blocked.len() as u32)
            .filter(|&i| blocked[i as usize])
            .collect();
        let pts: Vec<f64> = ids
            .iter()
            .flat_map(|&i| &scaled[i as usize * dim..(i as usize + 1) * dim])
            .copied()
            .collect();
        Self {
            clearance: vec![Cell::new(f64::NAN); blocked.len()],
            blocked_tree: KdTree::with_ids(&pts, dim, ids),
            blocked,
        }
    }

    pub fn any(&self) -> bool {
        !self.blocked_tree.is_empty()
    }

    /// Distance from weighted point `p` to the nearest blocked node.
    pub fn clearance_of(&self, p: &[f64]) -> f64 {
        self.blocked_tree
            .nearest(p, |_, _| true)
            .map_or(f64::INFINITY, |(_, d2)| d2.sqrt())
    }

    /// [`VisualBlock::clearance_of`] node `i` at `p`, memoised.
    pub fn node_clearance(&self, i: u32, p: &[f64]) -> f64 {
        let c = &self.clearance[i as usize];
        if c.get().is_nan() {
            c.set(self.clearance_of(p));
        }
        c.get()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(x0: u32, y0: u32, side: u32) -> PackedMask {
        PackedMask::from_fn(220, 165, |x, y| {
            x >= x0 && x < x0 + side && y >= y0 && y < y0 + side
        })
        .unwrap()
    }

    fn pair(a: PackedMask, b: PackedMask) -> Vec<u64> {
        [a, b].iter().flat_map(|m| m.words().to_vec()).collect()
    }

    fn silhouettes(words: Vec<u64>) -> Silhouettes {
        Silhouettes {
            width: 220,
            height: 165,
            words,
        }
    }

    fn blocks(obstacle: &VisualObstacle, a: PackedMask, b: PackedMask) -> bool {
        let sil = silhouettes(pair(a, b));
        obstacle.blocks([sil.image(0, 0), sil.image(0, 1)])
    }

    #[test]
    fn blocked_only_when_both_views_overlap_after_dilation() {
        let obstacle = VisualObstacle::new([square(100, 100, 10), square(50, 20, 10)], 2);
        // Overlap in view 0 only.
        assert!(!blocks(&obstacle, square(105, 105, 3), square(150, 150, 3)));
        // Overlap in both.
        assert!(blocks(&obstacle, square(105, 105, 3), square(55, 25, 3)));
        // Two cells beside the obstacle in both views: inside the margin.
        assert!(blocks(&obstacle, square(111, 100, 2), square(61, 20, 2)));
        // Three cells beside: outside it.
        assert!(!blocks(&obstacle, square(113, 100, 2), square(63, 20, 2)));
        let empty = VisualObstacle::new([square(0, 0, 0), square(50, 20, 10)], 2);
        assert!(empty.is_empty());
        assert!(!blocks(&empty, square(0, 0, 220), square(0, 0, 220)));
    }

    #[test]
    fn the_explaining_node_ignores_foreground_the_arm_cannot_cover() {
        let sils = silhouettes(
            [
                pair(square(10, 10, 20), square(10, 10, 20)),
                pair(square(60, 60, 10), square(60, 60, 10)),
                pair(square(60, 60, 30), square(60, 60, 30)),
            ]
            .concat(),
        );
        // The arm of node 1 and a big obstacle beside it.
        let fg = [0, 1].map(|_| {
            PackedMask::from_fn(220, 165, |x, y| {
                (60..70).contains(&x) && (60..70).contains(&y) || (120..200).contains(&x)
            })
            .unwrap()
        });
        assert_eq!(explaining_node(&sils, [&fg[0], &fg[1]]), Some(1));
        assert_eq!(
            explaining_node(&silhouettes(Vec::new()), [&fg[0], &fg[1]]),
            None
        );
    }

    #[test]
    fn clearance_is_the_distance_to_the_nearest_blocked_node() {
        let obstacle = VisualObstacle::new([square(0, 0, 5), square(0, 0, 5)], 0);
        let hit = pair(square(0, 0, 2), square(0, 0, 2));
        let miss = pair(square(100, 100, 2), square(100, 100, 2));
        let sils = silhouettes([miss.clone(), hit.clone(), miss, hit].concat());
        let scaled = [0.0, 0.0, 3.0, 4.0, 10.0, 0.0, 10.0, 1.0];
        let vb = VisualBlock::new(&obstacle, &sils, &scaled, 2);
        assert_eq!(vb.blocked, vec![false, true, false, true]);
        assert!(vb.any());
        assert_eq!(vb.node_clearance(0, &scaled[0..2]), 5.0);
        assert_eq!(vb.node_clearance(2, &scaled[4..6]), 1.0);
        assert_eq!(vb.clearance_of(&[3.0, 4.0]), 0.0);
    }
}
