//! The state layout: which unknown (and which equation: the system is square, row i belongs to
//! the block of unknown i) sits where in the state vector. This is the only module that knows
//! offsets; everything else asks it through typed blocks.
//!
//! Order (theory.md §3.6, general assembly): element blocks `[u, θ, F, M, P, H]` (18 each), node
//! blocks (6 each: `[û, θ̂]` of a free node, the support reactions `[F^r, M^r]` of a clamped one),
//! then the blocks that components declare in turn (the inflow states of each lifting element,
//! then any added component's states).
//!
//! Each unknown carries a column scale (physical value = scale × stored value) and each equation
//! a row scale (stored residual = scale × physical residual), theory.md §3.8.

use std::ops::Range;

/// What a block of unknowns belongs to.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum BlockKind {
    /// Unknowns `[u, θ, F, M, P, H]` of beam element `e`.
    Element(usize),
    /// Displacement and rotation `[û, θ̂]` of free node `j`.
    FreeNode(usize),
    /// Support reactions `[F^r, M^r]` (a-components) of clamped node `j`.
    ClampedNode(usize),
    /// Peters inflow states λ of lifting element `e`.
    Inflow(usize),
    /// States of another component: its name and the names of its unknowns.
    Other {
        /// Name of the component that declared the block.
        owner: String,
        /// Name of each unknown of the block, in order.
        unknowns: Vec<String>,
    },
}

/// One contiguous block of unknowns.
#[derive(Debug, Clone, PartialEq)]
pub struct Block {
    /// What the block belongs to.
    pub kind: BlockKind,
    /// Indices of its unknowns (and equations) in the state vector.
    pub range: Range<usize>,
}

/// The unknowns of beam element `e` (global indices of the first component of each 3-vector).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ElementBlock {
    offset: usize,
}

impl ElementBlock {
    /// A block at `offset`, for unit tests of components.
    #[cfg(test)]
    pub(crate) fn for_tests(offset: usize) -> Self {
        Self { offset }
    }

    /// Number of unknowns of an element.
    pub const LEN: usize = 18;
    /// First unknown; the block is `[u, θ, F, M, P, H]` and so are its 18 equations (the 12
    /// compatibility equations of the element ends, then the 6 kinematic ones).
    pub fn start(&self) -> usize {
        self.offset
    }
    /// First of the displacement u (a, m); row: start-node displacement compatibility f_F^-,
    /// eqs. (3.4), (3.9).
    pub fn u(&self) -> usize {
        self.offset
    }
    /// First of the rotation parameters θ (a); row: start-node rotation compatibility f_M^-,
    /// eqs. (3.5), (3.9).
    pub fn theta(&self) -> usize {
        self.offset + 3
    }
    /// First of the internal force F (B, N), stored as F / s_F; row: end-node displacement
    /// compatibility f_F^+.
    pub fn force(&self) -> usize {
        self.offset + 6
    }
    /// First of the internal moment M (B, N m), stored as M / s_F; row: end-node rotation
    /// compatibility f_M^+.
    pub fn moment(&self) -> usize {
        self.offset + 9
    }
    /// First of the linear momentum P per length (B, kg/s); row: velocity kinematics f_P,
    /// eq. (3.6).
    pub fn p(&self) -> usize {
        self.offset + 12
    }
    /// First of the angular momentum H per length (B, kg m/s); row: angular-velocity kinematics
    /// f_H, eq. (3.7).
    pub fn h(&self) -> usize {
        self.offset + 15
    }
    /// Global index of local unknown `i` (0..18) of the element.
    pub fn index(&self, i: usize) -> usize {
        debug_assert!(i < Self::LEN);
        self.offset + i
    }
    /// Indices of the element's 18 unknowns (and equations).
    pub fn range(&self) -> Range<usize> {
        self.offset..self.offset + Self::LEN
    }
}

/// The 6 unknowns of a node and its 6 equilibrium equations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NodeBlock {
    /// `[û, θ̂]` (a) of a free node or joint.
    Free {
        /// Index of the first unknown, û1.
        offset: usize,
    },
    /// Support reactions `[F^r, M^r]` (a) of a clamped node (its û, θ̂ are the prescribed zeros).
    Clamped {
        /// Index of the first unknown, F^r1.
        offset: usize,
    },
}

impl NodeBlock {
    /// A free node's block at `offset`, for unit tests of components.
    #[cfg(test)]
    pub(crate) fn for_tests(offset: usize) -> Self {
        Self::Free { offset }
    }

    /// Number of unknowns (and equations) of a node.
    pub const LEN: usize = 6;
    /// First unknown and first equilibrium equation (forces, then moments).
    pub fn start(&self) -> usize {
        match *self {
            Self::Free { offset } | Self::Clamped { offset } => offset,
        }
    }
    /// True for a clamped node (reaction unknowns), false for a free one.
    pub fn is_clamped(&self) -> bool {
        matches!(self, Self::Clamped { .. })
    }
    /// First of the displacement unknowns û, if the node is free.
    pub fn displacement(&self) -> Option<usize> {
        match *self {
            Self::Free { offset } => Some(offset),
            Self::Clamped { .. } => None,
        }
    }
    /// First of the rotation unknowns θ̂, if the node is free.
    pub fn rotation(&self) -> Option<usize> {
        self.displacement().map(|o| o + 3)
    }
    /// First of the reaction unknowns `[F^r, M^r]`, if the node is clamped.
    pub fn reactions(&self) -> Option<usize> {
        match *self {
            Self::Clamped { offset } => Some(offset),
            Self::Free { .. } => None,
        }
    }
    /// Indices of the node's 6 unknowns (and equilibrium equations (3.8)).
    pub fn range(&self) -> Range<usize> {
        self.start()..self.start() + Self::LEN
    }
}

/// The complete layout of a system.
#[derive(Debug, Clone, PartialEq)]
pub struct StateLayout {
    blocks: Vec<Block>,
    elements: Vec<ElementBlock>,
    nodes: Vec<NodeBlock>,
    /// Index into `blocks` of the inflow block of each element, if it has one.
    inflow: Vec<Option<usize>>,
    col_scale: Vec<f64>,
    row_scale: Vec<f64>,
}

/// Builds a [`StateLayout`] block by block: the system declares the beam's element and node
/// blocks, then each component declares its own.
#[derive(Debug, Clone)]
pub struct LayoutBuilder {
    layout: StateLayout,
    force_scale: f64,
}

impl LayoutBuilder {
    /// Start a layout with `elements` element blocks and node blocks for the nodes whose clamped
    /// flags are given. `force_scale` is s_F of theory.md §3.8; element lengths set the row
    /// weights of the kinematic equations.
    pub(crate) fn new(element_lengths: &[f64], clamped: &[bool], force_scale: f64) -> Self {
        let mut b = Self {
            layout: StateLayout {
                blocks: Vec::new(),
                elements: Vec::new(),
                nodes: Vec::new(),
                inflow: vec![None; element_lengths.len()],
                col_scale: Vec::new(),
                row_scale: Vec::new(),
            },
            force_scale,
        };
        for (e, &length) in element_lengths.iter().enumerate() {
            // u, θ, P, H in their units; F, M as x = X / s_F. The kinematic rows f_P, f_H carry
            // the element length of their weak form (they are integrals over the element), so
            // that every residual block shrinks with the mesh alike and the line search's norm is
            // not dominated by them on fine meshes.
            let mut cols = [1.0; 18];
            cols[6..12].fill(force_scale);
            let mut rows = [1.0; 18];
            rows[12..18].fill(0.5 * length);
            let r = b.push(BlockKind::Element(e), &cols, &rows);
            b.layout.elements.push(ElementBlock { offset: r.start });
        }
        for (j, &is_clamped) in clamped.iter().enumerate() {
            // Equilibrium rows in units of s_F; reactions carried as x = X / s_F.
            let cols = [if is_clamped { force_scale } else { 1.0 }; 6];
            let rows = [1.0 / force_scale; 6];
            let kind = if is_clamped {
                BlockKind::ClampedNode(j)
            } else {
                BlockKind::FreeNode(j)
            };
            let offset = b.push(kind, &cols, &rows).start;
            b.layout.nodes.push(if is_clamped {
                NodeBlock::Clamped { offset }
            } else {
                NodeBlock::Free { offset }
            });
        }
        b
    }

    fn push(&mut self, kind: BlockKind, col_scale: &[f64], row_scale: &[f64]) -> Range<usize> {
        debug_assert_eq!(col_scale.len(), row_scale.len());
        let start = self.layout.col_scale.len();
        let range = start..start + col_scale.len();
        self.layout.col_scale.extend_from_slice(col_scale);
        self.layout.row_scale.extend_from_slice(row_scale);
        self.layout.blocks.push(Block {
            kind,
            range: range.clone(),
        });
        range
    }

    /// Declare the `n` inflow states (and equations) of lifting element `e`, unscaled.
    pub(crate) fn add_inflow(&mut self, e: usize, n: usize) -> Range<usize> {
        let ones = vec![1.0; n];
        let r = self.push(BlockKind::Inflow(e), &ones, &ones);
        self.layout.inflow[e] = Some(self.layout.blocks.len() - 1);
        r
    }

    /// Declare a block of states owned by a component, one equation per state. `col_scale[i]`
    /// is the physical size of a unit stored value of unknown i, `row_scale[i]` the weight of its
    /// equation (see [`StateLayout::column_scale`]); use 1 for quantities of order one and
    /// [`LayoutBuilder::force_scale`] for forces (with its inverse on force-balance rows).
    pub fn add_states(
        &mut self,
        owner: impl Into<String>,
        unknowns: &[&str],
        col_scale: &[f64],
        row_scale: &[f64],
    ) -> Range<usize> {
        assert!(
            unknowns.len() == col_scale.len() && unknowns.len() == row_scale.len(),
            "one scale per unknown"
        );
        self.push(
            BlockKind::Other {
                owner: owner.into(),
                unknowns: unknowns.iter().map(|s| s.to_string()).collect(),
            },
            col_scale,
            row_scale,
        )
    }

    /// The force scale s_F of theory.md §3.8.
    pub fn force_scale(&self) -> f64 {
        self.force_scale
    }

    /// The layout declared so far (element and node blocks are always there).
    pub fn layout(&self) -> &StateLayout {
        &self.layout
    }

    pub(crate) fn finish(self) -> StateLayout {
        self.layout
    }
}

impl StateLayout {
    /// Number of unknowns (= number of equations).
    pub fn len(&self) -> usize {
        self.col_scale.len()
    }

    /// True if there are no unknowns (never for a built system).
    pub fn is_empty(&self) -> bool {
        self.col_scale.is_empty()
    }

    /// Every block, in the order of the state vector.
    pub fn blocks(&self) -> &[Block] {
        &self.blocks
    }

    /// Number of beam elements.
    pub fn n_elements(&self) -> usize {
        self.elements.len()
    }

    /// Number of nodes (free and clamped).
    pub fn n_nodes(&self) -> usize {
        self.nodes.len()
    }

    /// The unknowns of element `e`.
    pub fn element(&self, e: usize) -> ElementBlock {
        self.elements[e]
    }

    /// The unknowns of node `j`.
    pub fn node(&self, j: usize) -> NodeBlock {
        self.nodes[j]
    }

    /// The inflow states of element `e`, if it is a lifting element.
    pub fn inflow(&self, e: usize) -> Option<Range<usize>> {
        self.inflow[e].map(|b| self.blocks[b].range.clone())
    }

    /// Total number of inflow states.
    pub fn n_inflow(&self) -> usize {
        (0..self.n_elements())
            .filter_map(|e| self.inflow(e))
            .map(|r| r.len())
            .sum()
    }

    /// Column scales: physical unknown i = `column_scale()[i]` × stored unknown i.
    pub fn column_scale(&self) -> &[f64] {
        &self.col_scale
    }

    /// Row scales: stored residual i = `row_scale()[i]` × physical residual i.
    pub fn row_scale(&self) -> &[f64] {
        &self.row_scale
    }

    /// The block that holds unknown `i`.
    pub fn block_of(&self, i: usize) -> Option<&Block> {
        let k = self.blocks.partition_point(|b| b.range.end <= i);
        self.blocks.get(k).filter(|b| b.range.contains(&i))
    }

    /// Human-readable name of unknown `i`, e.g. "element 3 theta2" or "node 0 F^r1".
    pub fn unknown_name(&self, i: usize) -> String {
        const EL: [&str; 6] = ["u", "theta", "F", "M", "P", "H"];
        let Some(b) = self.block_of(i) else {
            return format!(
                "unknown {i} (outside the layout of {} unknowns)",
                self.len()
            );
        };
        let k = i - b.range.start;
        match &b.kind {
            BlockKind::Element(e) => format!("element {e} {}{}", EL[k / 3], k % 3 + 1),
            BlockKind::FreeNode(j) => {
                format!("node {j} {}{}", ["u^", "theta^"][k / 3], k % 3 + 1)
            }
            BlockKind::ClampedNode(j) => {
                format!("node {j} {}{}", ["F^r", "M^r"][k / 3], k % 3 + 1)
            }
            BlockKind::Inflow(e) => format!("element {e} lambda{}", k + 1),
            BlockKind::Other { owner, unknowns } => format!("{owner} {}", unknowns[k]),
        }
    }

    /// Indices of every rotation-parameter unknown (element θ and free-node θ̂).
    pub fn rotation_indices(&self) -> impl Iterator<Item = usize> + '_ {
        self.rotation_sets().flat_map(|o| o..o + 3)
    }

    /// First index of every set of three rotation parameters (element θ, then free-node θ̂).
    pub fn rotation_sets(&self) -> impl Iterator<Item = usize> + '_ {
        let el = self.elements.iter().map(|b| b.theta());
        let nodes = self.nodes.iter().filter_map(|b| b.rotation());
        el.chain(nodes)
    }

    /// Indices of the element displacements and rotations `[u, θ]`, element by element (the
    /// entries of a mode that describe the deformation, e.g. for the MAC).
    pub fn element_motion_indices(&self) -> impl Iterator<Item = usize> + '_ {
        self.elements.iter().flat_map(|b| b.u()..b.u() + 6)
    }

    /// Copy the entries of `v` (a vector of layout `from`) into a zero vector of this layout,
    /// block by block for every block both layouts have (e.g. an in-vacuo mode into the layout
    /// with airloads, whose inflow states start at zero).
    pub fn embed<T: Copy + Default>(&self, from: &StateLayout, v: &[T]) -> Vec<T> {
        let mut out = vec![T::default(); self.len()];
        for b in &from.blocks {
            if let Some(t) = self.find(&b.kind).filter(|t| t.len() == b.range.len()) {
                out[t].copy_from_slice(&v[b.range.clone()]);
            }
        }
        out
    }

    /// The range of the block of this kind, if the layout has one: direct look-ups for the
    /// element, node and inflow blocks, a search only among the other blocks.
    fn find(&self, kind: &BlockKind) -> Option<Range<usize>> {
        let node = |j: usize, clamped: bool| {
            self.nodes
                .get(j)
                .filter(|n| n.is_clamped() == clamped)
                .map(|n| n.range())
        };
        match *kind {
            BlockKind::Element(e) => self.elements.get(e).map(|b| b.range()),
            BlockKind::FreeNode(j) => node(j, false),
            BlockKind::ClampedNode(j) => node(j, true),
            BlockKind::Inflow(e) => self
                .inflow
                .get(e)
                .copied()
                .flatten()
                .map(|b| self.blocks[b].range.clone()),
            BlockKind::Other { .. } => self
                .blocks
                .iter()
                .find(|t| t.kind == *kind)
                .map(|t| t.range.clone()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_offsets_and_embedding() {
        // Two elements, a clamped root, two free nodes, 2 inflow states on element 1, one added state.
        let mut b = LayoutBuilder::new(&[1.0, 2.0], &[true, false, false], 4.0);
        let inflow = b.add_inflow(1, 2);
        let spring = b.add_states("spring", &["F"], &[4.0], &[0.25]);
        let l = b.finish();
        assert_eq!(l.len(), 2 * 18 + 3 * 6 + 2 + 1);
        assert_eq!(inflow, 54..56);
        assert_eq!(spring, 56..57);
        assert_eq!(l.element(1).theta(), 21);
        assert_eq!(l.node(0).reactions(), Some(36));
        assert_eq!(l.node(2).rotation(), Some(51));
        assert_eq!(l.unknown_name(22), "element 1 theta2");
        assert_eq!(l.unknown_name(38), "node 0 F^r3");
        assert_eq!(l.unknown_name(42), "node 1 u^1");
        assert_eq!(l.unknown_name(55), "element 1 lambda2");
        assert_eq!(l.unknown_name(56), "spring F");
        assert!(l.unknown_name(57).contains("outside"));
        // Scales: forces and reactions by s_F, kinematic rows by half the element length.
        assert_eq!(l.column_scale()[24], 4.0);
        assert_eq!(l.row_scale()[18 + 12], 1.0);
        assert_eq!(l.row_scale()[12], 0.5);
        assert_eq!(l.row_scale()[36], 0.25);
        assert_eq!(l.rotation_indices().count(), 2 * 3 + 2 * 3);
        // Embedding a vector of the layout without inflow: structure copied, the rest zero.
        let plain = LayoutBuilder::new(&[1.0, 2.0], &[true, false, false], 4.0).finish();
        let v: Vec<f64> = (0..plain.len()).map(|i| i as f64 + 1.0).collect();
        let w = l.embed(&plain, &v);
        assert_eq!(&w[..54], &v[..]);
        assert!(w[54..].iter().all(|&x| x == 0.0));
        // And back: the inflow and added states are dropped (a steady state with airloads handed to
        // the in-vacuo system).
        assert_eq!(plain.embed(&l, &w), v);
    }
}
