// SPDX-License-Identifier: MIT OR Apache-2.0
//! Exact minimum s-t cut / maximum flow with the Boykov–Kolmogorov (BK) algorithm, and a binary
//! Ising-model (MRF) solver on template grids used for occlusion detection.
//!
//! Reference: Y. Boykov and V. Kolmogorov, "An experimental comparison of min-cut/max-flow
//! algorithms for energy minimization in vision", IEEE TPAMI 26(9):1124–1137, 2004.
//!
//! BK keeps two search trees, `S` rooted at the source and `T` rooted at the sink, whose tree arcs
//! all have positive residual capacity, and loops over three stages:
//! * growth: active nodes claim free neighbours until an arc joins `S` to `T` (an s-t path);
//! * augmentation: push the path's bottleneck; tree arcs that saturate turn their child into an
//!   orphan;
//! * adoption: every orphan looks for a new parent in its own tree whose root path is still valid
//!   (checked with the paper's timestamp/distance marks); failing that it becomes free and its
//!   children become orphans.
//!
//! The trees survive from one path to the next instead of being rebuilt, which is why BK beats
//! augmenting-path and push-relabel codes on the short-path grid graphs of vision. The node/arc
//! layout and the heuristics follow the authors' `maxflow` library (v3): arcs are stored in
//! sister pairs (`a ^ 1` is the reverse of `a`) with per-node singly linked adjacency lists, and
//! the active set is an intrusive FIFO, so a solve allocates nothing beyond what [`Graph`] owns.
//!
//! Additions that leave the flow and the reported cut unchanged: [`Graph::maxflow`] first
//! saturates all paths source -> j -> i -> sink in one cheap sweep. [`grid_min_cut`] grows only
//! the sink tree when at most half of the pixels have negative unaries (see `Graph::solve`), so
//! the large unoccluded part of the template is hardly scanned, and it keeps the grid topology
//! in the [`Graph`] so that the next call of the same shape only rewrites capacities.
//!
//! Numerics: capacities are taken as `f32` and stored as `f64` residuals. NaN and negative
//! capacities are treated as 0 and `+inf` is clamped to `f32::MAX`, so every residual stays finite
//! and no input can produce NaN. The algorithm is exact in the sense that it stops only when no
//! residual s-t path exists; the returned flow carries ordinary floating-point rounding (exact for
//! capacities that are small integers or dyadic fractions).

use std::collections::VecDeque;

/// "No arc / no node" marker; a node with `parent == NONE` is free.
const NONE: u32 = u32::MAX;
/// Parent marker: the node hangs directly off its tree's terminal.
const TERMINAL: u32 = u32::MAX - 1;
/// Parent marker: the node lost its parent and waits in the orphan queue.
const ORPHAN: u32 = u32::MAX - 2;
/// Node and arc indices must stay below the three reserved markers.
const MAX_ITEMS: usize = (u32::MAX - 3) as usize;

#[derive(Clone, Copy, Debug)]
struct Node {
    /// First outgoing arc (head of the adjacency list) or `NONE`.
    first: u32,
    /// Arc from this node to its tree parent, or `TERMINAL` / `ORPHAN` / `NONE`.
    parent: u32,
    /// Active-FIFO link: `NONE` = not active, `self` = last in the queue.
    next: u32,
    /// Time at which `dist` was last known to be a valid distance to the terminal.
    ts: u32,
    /// Distance (in arcs) to the tree's terminal; a heuristic that keeps trees shallow.
    dist: u32,
    /// Tree membership (meaningful only when `parent != NONE`).
    is_sink: bool,
    /// Net terminal residual: `> 0` from the source to this node, `< 0` from it to the sink.
    tr_cap: f64,
}

impl Node {
    const EMPTY: Node = Node {
        first: NONE,
        parent: NONE,
        next: NONE,
        ts: 0,
        dist: 0,
        is_sink: false,
        tr_cap: 0.0,
    };
}

#[derive(Clone, Copy, Debug)]
struct Arc {
    /// Node this arc points to.
    head: u32,
    /// Next arc out of the same tail node, or `NONE`.
    next: u32,
    /// Residual capacity.
    r_cap: f64,
}

#[inline(always)]
fn ix(i: u32) -> usize {
    i as usize
}

/// Capacity sanitising: NaN and negatives become 0 (`c > 0.0` is false for NaN), `+inf` is
/// clamped so sums and differences stay finite.
#[inline]
fn sanitize_cap(c: f32) -> f64 {
    if c > 0.0 {
        f64::from(c.min(f32::MAX))
    } else {
        0.0
    }
}

/// Unary sanitising for the grid model: NaN becomes 0, infinities are clamped to `±f32::MAX`.
#[inline]
fn sanitize_unary(u: f32) -> f64 {
    if u.is_nan() {
        0.0
    } else {
        f64::from(u.clamp(-f32::MAX, f32::MAX))
    }
}

/// Max-flow graph with terminal (t-link) and neighbour (n-link) capacities.
///
/// Nodes are `0..num_nodes()`; the source and the sink are implicit. Typical use: [`Graph::new`]
/// or [`Graph::clear`], then [`Graph::add_tweights`] / [`Graph::add_edge`], then
/// [`Graph::maxflow`] and [`Graph::is_source_side`]. Capacities may be added after `maxflow`
/// and `maxflow` called again: it continues from the current residual graph and returns the
/// new total flow.
///
/// Capacities: NaN or negative values are treated as 0; `+inf` is clamped to `f32::MAX`.
///
/// # Panics
/// Node indices `>= num_nodes()` and more than `u32::MAX - 3` nodes or arcs are caller bugs and
/// panic; no other input panics.
#[derive(Clone, Debug)]
pub struct Graph {
    nodes: Vec<Node>,
    arcs: Vec<Arc>,
    /// Orphans awaiting adoption. Each node is queued at most once, so `n_nodes` capacity
    /// (reserved in `clear`) means no allocation inside `maxflow`.
    orphans: VecDeque<u32>,
    queue_first: u32,
    queue_last: u32,
    time: u32,
    flow: f64,
    /// False while running sink-tree-only BK (see `solve`).
    grow_source: bool,
    /// `Some((w, h))` while nodes and arcs hold exactly the topology of `build_grid_arcs`, so the
    /// next `grid_min_cut` of that shape only resets capacities. Cleared by `clear`/`add_edge`.
    grid_shape: Option<(u32, u32)>,
}

impl Default for Graph {
    fn default() -> Self {
        Graph::new(0, 0)
    }
}

impl Graph {
    /// Creates a graph with `n_nodes` nodes and room for `n_edges_hint` edges (arc pairs).
    pub fn new(n_nodes: usize, n_edges_hint: usize) -> Self {
        let mut g = Graph {
            nodes: Vec::with_capacity(n_nodes),
            arcs: Vec::with_capacity(n_edges_hint.saturating_mul(2)),
            orphans: VecDeque::with_capacity(n_nodes),
            queue_first: NONE,
            queue_last: NONE,
            time: 0,
            flow: 0.0,
            grow_source: true,
            grid_shape: None,
        };
        g.clear(n_nodes);
        g
    }

    /// Removes all edges and capacities and resizes to `n_nodes` nodes, keeping the allocations
    /// so repeated solves of similar size do not allocate.
    pub fn clear(&mut self, n_nodes: usize) {
        assert!(n_nodes <= MAX_ITEMS, "graphcut: too many nodes");
        self.nodes.clear();
        self.nodes.resize(n_nodes, Node::EMPTY);
        self.arcs.clear();
        self.orphans.clear();
        self.orphans.reserve(n_nodes);
        self.queue_first = NONE;
        self.queue_last = NONE;
        self.time = 0;
        self.flow = 0.0;
        self.grid_shape = None;
    }

    #[cfg(test)] // the general API the brute-force tests drive; the tracker uses the grid one
    /// Number of nodes (terminals excluded).
    pub fn num_nodes(&self) -> usize {
        self.nodes.len()
    }

    #[cfg(test)] // the general API the brute-force tests drive; the tracker uses the grid one
    /// Number of stored edges (each an arc pair; edges with both capacities 0 are not stored).
    pub fn num_edges(&self) -> usize {
        self.arcs.len() / 2
    }

    /// Reserves room for `additional` more edges.
    pub fn reserve_edges(&mut self, additional: usize) {
        self.arcs.reserve(additional.saturating_mul(2));
    }

    #[cfg(test)] // the general API the brute-force tests drive; the tracker uses the grid one
    /// Flow pushed so far (the max-flow value after [`Graph::maxflow`]).
    pub fn flow(&self) -> f64 {
        self.flow
    }

    #[cfg(test)] // the general API the brute-force tests drive; the tracker uses the grid one
    /// Adds capacity from the source to `node` and from `node` to the sink (accumulates).
    ///
    /// Only the difference is kept as a t-link; the common part `min(source, sink)` is cut in
    /// every solution, so it goes straight into the flow value.
    pub fn add_tweights(&mut self, node: usize, cap_source: f32, cap_sink: f32) {
        let mut cs = sanitize_cap(cap_source);
        let mut ct = sanitize_cap(cap_sink);
        let n = &mut self.nodes[node];
        if n.tr_cap > 0.0 {
            cs += n.tr_cap;
        } else {
            ct -= n.tr_cap;
        }
        self.flow += cs.min(ct);
        n.tr_cap = cs - ct;
    }

    #[cfg(test)] // the general API the brute-force tests drive; the tracker uses the grid one
    /// Adds an edge i->j with capacity `cap` and j->i with `rev_cap`.
    ///
    /// Self-loops and edges with both capacities 0 never affect a cut and are dropped.
    pub fn add_edge(&mut self, i: usize, j: usize, cap: f32, rev_cap: f32) {
        let n = self.nodes.len();
        assert!(
            i < n && j < n,
            "graphcut: edge ({i}, {j}) out of range for {n} nodes"
        );
        let (cap, rev_cap) = (sanitize_cap(cap), sanitize_cap(rev_cap));
        if i == j || (cap == 0.0 && rev_cap == 0.0) {
            return;
        }
        assert!(self.arcs.len() + 2 <= MAX_ITEMS, "graphcut: too many edges");
        self.grid_shape = None;
        self.push_arc_pair(i as u32, j as u32, cap, rev_cap);
    }

    #[cfg(test)] // the general API the brute-force tests drive; the tracker uses the grid one
    /// Appends sister arcs i->j (even index) and j->i (odd index). Callers have sanitised the
    /// capacities and checked the arc count against `MAX_ITEMS`.
    #[inline]
    fn push_arc_pair(&mut self, i: u32, j: u32, cap: f64, rev_cap: f64) {
        let a = self.arcs.len() as u32;
        self.arcs.push(Arc {
            head: j,
            next: self.nodes[ix(i)].first,
            r_cap: cap,
        });
        self.arcs.push(Arc {
            head: i,
            next: self.nodes[ix(j)].first,
            r_cap: rev_cap,
        });
        self.nodes[ix(i)].first = a;
        self.nodes[ix(j)].first = a + 1;
    }

    /// Appends the 4-connected n-links of a `w x h` grid (capacity `lambda` both ways) to a
    /// graph whose nodes exist but have no arcs yet. Same arc pairs as `push_arc_pair` on each
    /// right/down pair in row-major order, but `first`/`next` are computed in closed form, which
    /// avoids a serial read-modify-write chain through the nodes.
    fn build_grid_arcs(&mut self, w: u32, h: u32, lambda: f64) {
        // Pairs created before (x, y): 2w - 1 per full row, then 2 per node (1 in the last row).
        let pairs_before = |x: u32, y: u32| y * (2 * w - 1) + if y + 1 < h { 2 * x } else { x };
        let right = |x: u32, y: u32| 2 * pairs_before(x, y); // (x, y) -> (x + 1, y)
        let down = |x: u32, y: u32| 2 * pairs_before(x, y) + if x + 1 < w { 2 } else { 0 };
        // Adjacency list order of every node: right, down, left, up.
        let left = |x: u32, y: u32| if x > 0 { right(x - 1, y) + 1 } else { NONE };
        let up = |x: u32, y: u32| if y > 0 { down(x, y - 1) + 1 } else { NONE };
        let after_down = |x: u32, y: u32| if x > 0 { left(x, y) } else { up(x, y) };
        let arc = |head: u32, next: u32| Arc {
            head,
            next,
            r_cap: lambda,
        };
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                let has_down = y + 1 < h;
                let after_right = if has_down {
                    down(x, y)
                } else {
                    after_down(x, y)
                };
                self.nodes[ix(i)].first = if x + 1 < w { right(x, y) } else { after_right };
                if x + 1 < w {
                    self.arcs.push(arc(i + 1, after_right));
                    self.arcs.push(arc(i, up(x + 1, y))); // left arc of (x + 1, y)
                }
                if has_down {
                    self.arcs.push(arc(i + w, after_down(x, y)));
                    self.arcs.push(arc(i, NONE)); // up arc of (x, y + 1): last in its list
                }
            }
        }
    }

    #[cfg(test)] // the general API the brute-force tests drive; the tracker uses the grid one
    /// Runs BK and returns the max-flow value (f64 accumulation is fine).
    pub fn maxflow(&mut self) -> f64 {
        self.solve(true)
    }

    /// BK main loop. With `grow_source == false` only the sink tree is ever active (the source
    /// tree is just its terminal children plus adoptions). Termination still proves optimality,
    /// because a sink tree closed under residual in-arcs separates every s-t path, and the cut
    /// reported by `is_source_side` is the same. It pays off when sink t-links are few, as for
    /// occlusion masks, since most of the grid is then never scanned.
    fn solve(&mut self, grow_source: bool) -> f64 {
        self.grow_source = grow_source;
        self.push_short_paths();
        self.init_trees();
        // Node whose growth found the last path: it is resumed first because its remaining arcs
        // are likely to give further paths (as in the reference implementation).
        let mut current = NONE;
        loop {
            let mut i = current;
            if i != NONE {
                self.nodes[ix(i)].next = NONE;
                if self.nodes[ix(i)].parent == NONE {
                    i = NONE;
                }
            }
            if i == NONE {
                i = self.next_active();
                if i == NONE {
                    break;
                }
            }
            let middle = self.grow(i);
            self.tick();
            if middle != NONE {
                // Flag as active without queueing so set_active() leaves it alone meanwhile.
                self.nodes[ix(i)].next = i;
                current = i;
                self.augment(middle);
                while let Some(o) = self.orphans.pop_front() {
                    self.process_orphan(o);
                }
            } else {
                current = NONE;
            }
        }
        self.flow
    }

    #[cfg(test)] // the general API the brute-force tests drive; the tracker uses the grid one
    /// After maxflow: true when `node` is on the source side of the minimum cut.
    ///
    /// Nodes in neither tree are reported on the source side, so the sink side is the set of
    /// nodes that can still reach the sink: the smallest sink side among all minimum cuts.
    pub fn is_source_side(&self, node: usize) -> bool {
        let n = &self.nodes[node];
        !(n.is_sink && n.parent != NONE)
    }

    /// Saturates the paths source -> j -> i -> sink in one cheap sweep before BK starts, the
    /// bulk of the flow on occlusion grids, sparing the trees most augment/adopt rounds.
    fn push_short_paths(&mut self) {
        for i in 0..self.nodes.len() {
            let mut need = -self.nodes[i].tr_cap;
            if need <= 0.0 {
                continue;
            }
            let mut a = self.nodes[i].first;
            while a != NONE {
                let Arc { head: j, next, .. } = self.arcs[ix(a)];
                let (supply, cap) = (self.nodes[ix(j)].tr_cap, self.arcs[ix(a ^ 1)].r_cap);
                if supply > 0.0 && cap > 0.0 {
                    let b = need.min(supply).min(cap);
                    self.nodes[ix(j)].tr_cap = supply - b;
                    self.arcs[ix(a ^ 1)].r_cap = cap - b;
                    self.arcs[ix(a)].r_cap += b;
                    self.flow += b;
                    need -= b;
                    if need == 0.0 {
                        break;
                    }
                }
                a = next;
            }
            self.nodes[i].tr_cap = -need;
        }
    }

    fn init_trees(&mut self) {
        self.queue_first = NONE;
        self.queue_last = NONE;
        self.orphans.clear();
        self.time = 0;
        // One pass: reset marks and queue the terminal children that may grow, in index order.
        let (mut first, mut last) = (NONE, NONE);
        for i in 0..self.nodes.len() {
            let n = &mut self.nodes[i];
            n.ts = 0;
            n.dist = 1;
            n.next = NONE;
            n.is_sink = n.tr_cap < 0.0;
            n.parent = if n.tr_cap != 0.0 { TERMINAL } else { NONE };
            if n.parent == TERMINAL && (n.is_sink || self.grow_source) {
                let i = i as u32;
                n.next = i;
                if last == NONE {
                    first = i;
                } else {
                    self.nodes[ix(last)].next = i;
                }
                last = i;
            }
        }
        self.queue_first = first;
        self.queue_last = last;
    }

    /// Advances the timestamp. On wrap-around every mark is reset: stale marks equal to the
    /// current time would otherwise certify invalid root paths.
    #[inline]
    fn tick(&mut self) {
        self.time = self.time.wrapping_add(1);
        if self.time == u32::MAX {
            for n in &mut self.nodes {
                n.ts = 0;
            }
            self.time = 1;
        }
    }

    #[inline]
    fn set_active(&mut self, i: u32) {
        let n = &self.nodes[ix(i)];
        if n.next == NONE && (n.is_sink || self.grow_source) {
            if self.queue_last != NONE {
                self.nodes[ix(self.queue_last)].next = i;
            } else {
                self.queue_first = i;
            }
            self.queue_last = i;
            self.nodes[ix(i)].next = i;
        }
    }

    /// Pops the next active node still in a tree (free nodes are skipped lazily).
    fn next_active(&mut self) -> u32 {
        loop {
            let i = self.queue_first;
            if i == NONE {
                return NONE;
            }
            let n = &mut self.nodes[ix(i)];
            if n.next == i {
                self.queue_first = NONE;
                self.queue_last = NONE;
            } else {
                self.queue_first = n.next;
            }
            n.next = NONE;
            if n.parent != NONE {
                return i;
            }
        }
    }

    #[inline]
    fn set_orphan_front(&mut self, i: u32) {
        self.nodes[ix(i)].parent = ORPHAN;
        self.orphans.push_front(i);
    }

    #[inline]
    fn set_orphan_rear(&mut self, i: u32) {
        self.nodes[ix(i)].parent = ORPHAN;
        self.orphans.push_back(i);
    }

    /// Growth stage from active node `i`. Returns the arc joining the trees, oriented from the
    /// source tree to the sink tree, or `NONE` when `i` has no more neighbours to claim.
    fn grow(&mut self, i: u32) -> u32 {
        let Node {
            first,
            ts,
            dist,
            is_sink,
            ..
        } = self.nodes[ix(i)];
        let child_dist = dist.saturating_add(1);
        let mut a = first;
        while a != NONE {
            let arc = self.arcs[ix(a)];
            // S grows along residual i->j, T along residual j->i.
            let cap = if is_sink {
                self.arcs[ix(a ^ 1)].r_cap
            } else {
                arc.r_cap
            };
            if cap > 0.0 {
                let j = arc.head;
                let nj = &mut self.nodes[ix(j)];
                if nj.parent == NONE {
                    nj.is_sink = is_sink;
                    nj.parent = a ^ 1;
                    nj.ts = ts;
                    nj.dist = child_dist;
                    self.set_active(j);
                } else if nj.is_sink != is_sink {
                    return if is_sink { a ^ 1 } else { a };
                } else if nj.ts <= ts && nj.dist > dist {
                    // Reattach j under i to shorten its root path (paper's heuristic).
                    nj.parent = a ^ 1;
                    nj.ts = ts;
                    nj.dist = child_dist;
                }
            }
            a = arc.next;
        }
        NONE
    }

    /// Augmentation stage along source root -> `middle` -> sink root.
    fn augment(&mut self, middle: u32) {
        let m = ix(middle);
        let src_start = self.arcs[m ^ 1].head;
        let sink_start = self.arcs[m].head;

        // Bottleneck. Tree arcs point child -> parent: S pushes along the sister, T along the arc.
        let mut bottleneck = self.arcs[m].r_cap;
        let mut i = src_start;
        loop {
            let a = self.nodes[ix(i)].parent;
            if a == TERMINAL {
                break;
            }
            bottleneck = bottleneck.min(self.arcs[ix(a ^ 1)].r_cap);
            i = self.arcs[ix(a)].head;
        }
        bottleneck = bottleneck.min(self.nodes[ix(i)].tr_cap);
        let mut i = sink_start;
        loop {
            let a = self.nodes[ix(i)].parent;
            if a == TERMINAL {
                break;
            }
            bottleneck = bottleneck.min(self.arcs[ix(a)].r_cap);
            i = self.arcs[ix(a)].head;
        }
        bottleneck = bottleneck.min(-self.nodes[ix(i)].tr_cap);

        // Push. `x - b` with `b <= x` is never negative in IEEE arithmetic and is exactly 0 for
        // the bottleneck, so saturation tests can compare with 0.
        self.arcs[m ^ 1].r_cap += bottleneck;
        self.arcs[m].r_cap -= bottleneck;
        let mut i = src_start;
        loop {
            let a = self.nodes[ix(i)].parent;
            if a == TERMINAL {
                break;
            }
            self.arcs[ix(a)].r_cap += bottleneck;
            let s = &mut self.arcs[ix(a ^ 1)];
            s.r_cap -= bottleneck;
            let saturated = s.r_cap == 0.0;
            let parent = self.arcs[ix(a)].head;
            if saturated {
                self.set_orphan_front(i);
            }
            i = parent;
        }
        let n = &mut self.nodes[ix(i)];
        n.tr_cap -= bottleneck;
        if n.tr_cap == 0.0 {
            self.set_orphan_front(i);
        }
        let mut i = sink_start;
        loop {
            let a = self.nodes[ix(i)].parent;
            if a == TERMINAL {
                break;
            }
            self.arcs[ix(a ^ 1)].r_cap += bottleneck;
            let s = &mut self.arcs[ix(a)];
            s.r_cap -= bottleneck;
            let saturated = s.r_cap == 0.0;
            let parent = s.head;
            if saturated {
                self.set_orphan_front(i);
            }
            i = parent;
        }
        let n = &mut self.nodes[ix(i)];
        n.tr_cap += bottleneck;
        if n.tr_cap == 0.0 {
            self.set_orphan_front(i);
        }
        self.flow += bottleneck;
    }

    /// Adoption stage for one orphan `i` (its `parent` is `ORPHAN`).
    fn process_orphan(&mut self, i: u32) {
        let Node { first, is_sink, .. } = self.nodes[ix(i)];
        let time = self.time;
        let mut best_arc = NONE;
        let mut best_dist = u32::MAX;

        let mut a0 = first;
        while a0 != NONE {
            let arc0 = self.arcs[ix(a0)];
            // A parent must be able to feed i (S) or drain i (T) through this arc.
            let cap = if is_sink {
                arc0.r_cap
            } else {
                self.arcs[ix(a0 ^ 1)].r_cap
            };
            if cap > 0.0 {
                let j = arc0.head;
                let nj = self.nodes[ix(j)];
                if nj.is_sink == is_sink && nj.parent != NONE {
                    if let Some(d) = self.root_distance(j) {
                        if d < best_dist {
                            best_dist = d;
                            best_arc = a0;
                        }
                        self.mark_path(j, d);
                    }
                }
            }
            a0 = arc0.next;
        }

        let n = &mut self.nodes[ix(i)];
        if best_arc != NONE {
            n.parent = best_arc;
            n.ts = time;
            n.dist = best_dist.saturating_add(1);
            return;
        }

        // No valid parent: i becomes free. Tree neighbours that could re-grow into it are
        // activated and its children become orphans.
        n.parent = NONE;
        let mut a0 = first;
        while a0 != NONE {
            let arc0 = self.arcs[ix(a0)];
            let j = arc0.head;
            let nj = self.nodes[ix(j)];
            if nj.is_sink == is_sink && nj.parent != NONE {
                let cap = if is_sink {
                    arc0.r_cap
                } else {
                    self.arcs[ix(a0 ^ 1)].r_cap
                };
                if cap > 0.0 {
                    self.set_active(j);
                }
                let p = nj.parent;
                if p != TERMINAL && p != ORPHAN && self.arcs[ix(p)].head == i {
                    self.set_orphan_rear(j);
                }
            }
            a0 = arc0.next;
        }
    }

    /// Distance from `j` to its terminal if its root path avoids orphans, else `None`.
    /// Nodes with `ts == time` were already verified during this adoption stage.
    fn root_distance(&mut self, mut j: u32) -> Option<u32> {
        let time = self.time;
        let mut d = 0u32;
        // Defensive bound: a root path can never be longer than the node count.
        for _ in 0..=self.nodes.len() {
            let nj = &mut self.nodes[ix(j)];
            if nj.ts == time {
                return Some(d.saturating_add(nj.dist));
            }
            d = d.saturating_add(1);
            match nj.parent {
                TERMINAL => {
                    nj.ts = time;
                    nj.dist = 1;
                    return Some(d);
                }
                ORPHAN | NONE => return None,
                a => j = self.arcs[ix(a)].head,
            }
        }
        None
    }

    /// Stamps the verified path from `j` (distance `d`) so later walks stop early.
    fn mark_path(&mut self, mut j: u32, mut d: u32) {
        let time = self.time;
        loop {
            let nj = &mut self.nodes[ix(j)];
            if nj.ts == time {
                return;
            }
            nj.ts = time;
            nj.dist = d;
            d = d.saturating_sub(1);
            let a = nj.parent;
            if a >= ORPHAN {
                // TERMINAL, ORPHAN and NONE are the top values; the stamped terminal child
                // normally ends the walk first.
                return;
            }
            j = self.arcs[ix(a)].head;
        }
    }
}

/// Checks the grid sizes; slices of the wrong length are caller bugs.
fn grid_len(width: usize, height: usize, unary_len: usize, mask_len: usize) -> usize {
    let n = width
        .checked_mul(height)
        .expect("graphcut: width * height overflows");
    assert_eq!(unary_len, n, "graphcut: unary.len() != width * height");
    assert_eq!(mask_len, n, "graphcut: mask.len() != width * height");
    n
}

/// Minimises `E(S) = sum_i unary[i] * S_i + smoothness * sum_{4-neighbour pairs (i,j)} |S_i - S_j|`
/// over binary masks S on a width x height grid stored row-major (index = y*width + x).
/// Writes the optimal mask into `mask` (true = 1), returns the minimum energy.
/// Shortcut: when every `unary[i] >= 0` the all-zero mask is optimal (energy 0) and is returned
/// without building a graph.
///
/// Construction (one node per pixel, S_i = 1 ⇔ node i on the **sink** side):
/// * `u_i >= 0`: source t-link of capacity `u_i`, cut exactly when S_i = 1.
/// * `u_i < 0`: rewrite `u_i S_i = u_i + (-u_i)(1 - S_i)`, i.e. a sink t-link of capacity `-u_i`
///   (cut when S_i = 0) plus the constant `u_i`.
/// * each 4-neighbour pair: n-links of capacity `smoothness` both ways, cut when S_i != S_j.
///
/// So E(S) = cut(S) + sum_{u_i < 0} u_i and min E = maxflow + sum_{u_i < 0} u_i. The returned
/// energy is [`grid_energy`] of the returned mask, so the two always agree.
///
/// Ties: among several optimal masks the one with the fewest ones is returned (it is the
/// intersection of all optimal masks), i.e. doubtful pixels are reported not occluded.
///
/// Inputs: NaN unaries count as 0 and infinite ones are clamped to `±f32::MAX`; NaN or negative
/// `smoothness` counts as 0 (then pixels are independent and no graph is built either). When a
/// shortcut is taken `graph` is left untouched; otherwise it holds the solved grid graph, whose
/// topology is reused by the next call of the same shape (any `clear`/`add_edge` in between
/// simply forces a rebuild).
///
/// # Panics
/// If `width * height` overflows, `unary` / `mask` do not have `width * height` elements, or
/// the grid exceeds the [`Graph`] index limit (about 10^9 pixels).
pub fn grid_min_cut(
    graph: &mut Graph,
    width: usize,
    height: usize,
    unary: &[f32],
    smoothness: f32,
    mask: &mut [bool],
) -> f64 {
    let n = grid_len(width, height, unary.len(), mask.len());
    // NaN compares false, so it counts as non-negative.
    let n_neg = unary.iter().filter(|&&u| u < 0.0).count();
    if n_neg == 0 {
        mask.fill(false);
        return 0.0;
    }
    let lambda = sanitize_cap(smoothness);
    if lambda == 0.0 {
        for (m, &u) in mask.iter_mut().zip(unary) {
            *m = u < 0.0;
        }
        return grid_energy(width, height, unary, smoothness, mask);
    }

    // n > 0 here, so width, height >= 1.
    let n_edges = (width - 1) * height + width * (height - 1);
    assert!(
        n <= MAX_ITEMS && n_edges <= MAX_ITEMS / 2,
        "graphcut: grid too large"
    );
    let shape = (width as u32, height as u32);
    // Net t-link = u_i: positive means source capacity, negative means sink capacity (see above).
    if graph.grid_shape == Some(shape) {
        // Same topology as last time: only the capacities need resetting (tree state is reset
        // by `solve`).
        for (node, &u) in graph.nodes.iter_mut().zip(unary) {
            node.tr_cap = sanitize_unary(u);
        }
        for arc in &mut graph.arcs {
            arc.r_cap = lambda;
        }
        graph.flow = 0.0;
    } else {
        graph.clear(0);
        graph.orphans.reserve(n);
        graph.reserve_edges(n_edges);
        graph.nodes.extend(unary.iter().map(|&u| Node {
            tr_cap: sanitize_unary(u),
            ..Node::EMPTY
        }));
        graph.build_grid_arcs(shape.0, shape.1, lambda);
        graph.grid_shape = Some(shape);
    }
    // Occluded pixels are usually the minority, so grow only the sink tree then.
    graph.solve(n_neg * 2 > n);
    for (m, node) in mask.iter_mut().zip(&graph.nodes) {
        *m = node.is_sink && node.parent != NONE; // = !is_source_side
    }
    grid_energy(width, height, unary, smoothness, mask)
}

/// Energy of a given mask under the same model (used by tests and callers).
///
/// Same input conventions as [`grid_min_cut`] (NaN unary or smoothness count as 0, infinities
/// are clamped), so the result is always finite.
///
/// # Panics
/// If `width * height` overflows or `unary` / `mask` do not have `width * height` elements.
pub fn grid_energy(
    width: usize,
    height: usize,
    unary: &[f32],
    smoothness: f32,
    mask: &[bool],
) -> f64 {
    let n = grid_len(width, height, unary.len(), mask.len());
    if n == 0 {
        return 0.0;
    }
    let lambda = sanitize_cap(smoothness);
    let data: f64 = unary
        .iter()
        .zip(mask)
        .filter(|&(_, &m)| m)
        .map(|(&u, _)| sanitize_unary(u))
        .sum();
    let horizontal: usize = mask
        .chunks_exact(width)
        .map(|row| row.windows(2).filter(|p| p[0] != p[1]).count())
        .sum();
    let vertical = mask
        .iter()
        .zip(&mask[width..])
        .filter(|(a, b)| a != b)
        .count();
    data + lambda * (horizontal + vertical) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    /// xorshift64: deterministic and dependency-free.
    struct Rng(u64);

    impl Rng {
        fn new(seed: u64) -> Self {
            Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
        }
        fn next_u64(&mut self) -> u64 {
            let mut x = self.0;
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            self.0 = x;
            x
        }
        /// Uniform in [0, 1).
        fn unit(&mut self) -> f32 {
            (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
        }
        fn range(&mut self, lo: f32, hi: f32) -> f32 {
            lo + (hi - lo) * self.unit()
        }
        fn below(&mut self, n: u64) -> u64 {
            self.next_u64() % n
        }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-4 * a.abs().max(b.abs()).max(1.0)
    }

    /// Independent energy on a bitmask (bit i = S_i), so grid_energy is tested too.
    struct BitGrid {
        n: usize,
        w: usize,
        hpairs: u32,
        vpairs: u32,
    }

    impl BitGrid {
        fn new(w: usize, h: usize) -> Self {
            let (mut hpairs, mut vpairs) = (0u32, 0u32);
            for y in 0..h {
                for x in 0..w {
                    let i = y * w + x;
                    if x + 1 < w {
                        hpairs |= 1 << i;
                    }
                    if y + 1 < h {
                        vpairs |= 1 << i;
                    }
                }
            }
            BitGrid {
                n: w * h,
                w,
                hpairs,
                vpairs,
            }
        }
        fn energy(&self, unary: &[f64], lambda: f64, m: u32) -> f64 {
            let mut e = 0.0;
            for (i, &u) in unary.iter().enumerate() {
                if m >> i & 1 == 1 {
                    e += u;
                }
            }
            let cuts = ((m ^ (m >> 1)) & self.hpairs).count_ones()
                + ((m ^ (m >> self.w)) & self.vpairs).count_ones();
            e + lambda * f64::from(cuts)
        }
        /// Minimum energy and every mask attaining it exactly.
        fn brute_force(&self, unary: &[f32], lambda: f32) -> (f64, Vec<u32>) {
            let u: Vec<f64> = unary.iter().map(|&x| f64::from(x)).collect();
            let mut best = f64::INFINITY;
            let mut arg = Vec::new();
            for m in 0..(1u32 << self.n) {
                let e = self.energy(&u, f64::from(lambda), m);
                if e < best {
                    best = e;
                    arg.clear();
                }
                if e == best {
                    arg.push(m);
                }
            }
            (best, arg)
        }
        fn to_bits(mask: &[bool]) -> u32 {
            mask.iter()
                .enumerate()
                .fold(0, |acc, (i, &b)| acc | (u32::from(b) << i))
        }
    }

    #[test]
    fn brute_force_small_grids() {
        let mut rng = Rng::new(1);
        let mut graph = Graph::new(0, 0);
        let mut checked = 0;
        for h in 1..=4 {
            for w in 1..=4 {
                let grid = BitGrid::new(w, h);
                let n = w * h;
                let mut mask = vec![false; n];
                for trial in 0..200 {
                    let unary: Vec<f32> = (0..n)
                        .map(|_| match trial % 3 {
                            0 => rng.range(-1.0, 1.0),
                            // Mostly positive, as in occlusion detection.
                            1 => {
                                if rng.below(4) == 0 {
                                    rng.range(-2.0, 0.0)
                                } else {
                                    rng.range(0.0, 1.0)
                                }
                            }
                            _ => rng.range(-3.0, 2.0),
                        })
                        .collect();
                    let lambda = match trial % 10 {
                        0 => 0.0,
                        1 => 1.0,
                        _ => rng.range(0.0, 2.0),
                    };
                    let (best, _) = grid.brute_force(&unary, lambda);
                    let e = grid_min_cut(&mut graph, w, h, &unary, lambda, &mut mask);
                    let e_mask = grid_energy(w, h, &unary, lambda, &mask);
                    let u64s: Vec<f64> = unary.iter().map(|&x| f64::from(x)).collect();
                    let e_bits = grid.energy(&u64s, f64::from(lambda), BitGrid::to_bits(&mask));
                    assert!(close(e, best), "{w}x{h} trial {trial}: {e} vs brute {best}");
                    assert!(close(e_mask, best), "{w}x{h} trial {trial}: mask energy");
                    assert!(close(e_bits, e_mask), "{w}x{h}: grid_energy disagrees");
                    checked += 1;
                }
            }
        }
        assert_eq!(checked, 16 * 200);
    }

    #[test]
    fn ties_return_the_smallest_optimal_mask() {
        // Integer unaries and dyadic smoothness make every energy exact, so ties are real.
        let mut rng = Rng::new(2);
        let mut graph = Graph::new(0, 0);
        for &(w, h) in &[(2, 2), (3, 3), (2, 3), (4, 3), (4, 4), (1, 4)] {
            let grid = BitGrid::new(w, h);
            let mut mask = vec![false; w * h];
            for trial in 0..300 {
                let unary: Vec<f32> = (0..w * h).map(|_| rng.below(7) as f32 - 3.0).collect();
                let lambda = [0.0, 0.5, 1.0, 1.5, 2.0][trial % 5];
                let (best, optima) = grid.brute_force(&unary, lambda);
                let e = grid_min_cut(&mut graph, w, h, &unary, lambda, &mut mask);
                assert_eq!(e, best, "{w}x{h} trial {trial}");
                let bits = BitGrid::to_bits(&mask);
                assert!(optima.contains(&bits));
                assert!(optima.iter().all(|&m| bits & !m == 0), "not minimal");
            }
        }
    }

    #[test]
    fn nonnegative_unary_gives_empty_mask() {
        let mut graph = Graph::new(0, 0);
        let mut rng = Rng::new(3);
        for &(w, h) in &[(1, 1), (5, 3), (32, 32)] {
            let mut unary: Vec<f32> = (0..w * h).map(|_| rng.range(0.0, 1.0)).collect();
            unary[0] = 0.0;
            if w * h > 2 {
                unary[1] = f32::NAN; // counts as 0
                unary[2] = f32::INFINITY;
            }
            let mut mask = vec![true; w * h];
            let e = grid_min_cut(&mut graph, w, h, &unary, 0.7, &mut mask);
            assert_eq!(e, 0.0);
            assert!(mask.iter().all(|&m| !m));
            assert_eq!(graph.num_nodes(), 0, "shortcut must not build a graph");
        }
    }

    /// (node, source capacity, sink capacity)
    type TLink = (usize, f64, f64);
    /// (i, j, capacity i->j, capacity j->i)
    type Edge = (usize, usize, f64, f64);

    /// Cut capacity of the partition reported by `g`, from the original capacities.
    fn cut_capacity(g: &Graph, tlinks: &[TLink], edges: &[Edge]) -> f64 {
        let mut c = 0.0;
        for &(i, cs, ct) in tlinks {
            c += if g.is_source_side(i) { ct } else { cs };
        }
        for &(i, j, cap, rev) in edges {
            match (g.is_source_side(i), g.is_source_side(j)) {
                (true, false) => c += cap,
                (false, true) => c += rev,
                _ => {}
            }
        }
        c
    }

    /// Minimum over all 2^n source sets of the cut capacity (max-flow by duality).
    fn brute_min_cut(n: usize, tlinks: &[TLink], edges: &[Edge]) -> f64 {
        let mut best = f64::INFINITY;
        for src in 0..(1u32 << n) {
            let s = |i: usize| src >> i & 1 == 1;
            let mut c = 0.0;
            for &(i, cs, ct) in tlinks {
                c += if s(i) { ct } else { cs };
            }
            for &(i, j, cap, rev) in edges {
                match (s(i), s(j)) {
                    (true, false) => c += cap,
                    (false, true) => c += rev,
                    _ => {}
                }
            }
            best = best.min(c);
        }
        best
    }

    #[test]
    fn textbook_network() {
        // CLRS (3rd ed.) Figure 26.1: max flow 23; min cut {s, v1, v2, v4} | {v3, t}.
        let (v1, v2, v3, v4) = (0, 1, 2, 3);
        let tlinks = [
            (v1, 16.0, 0.0),
            (v2, 13.0, 0.0),
            (v3, 0.0, 20.0),
            (v4, 0.0, 4.0),
        ];
        let edges = [
            (v2, v1, 4.0, 0.0),
            (v1, v3, 12.0, 0.0),
            (v3, v2, 9.0, 0.0),
            (v2, v4, 14.0, 0.0),
            (v4, v3, 7.0, 0.0),
        ];
        let mut g = Graph::new(4, edges.len());
        for &(i, cs, ct) in &tlinks {
            g.add_tweights(i, cs as f32, ct as f32);
        }
        for &(i, j, c, r) in &edges {
            g.add_edge(i, j, c as f32, r as f32);
        }
        assert_eq!(g.maxflow(), 23.0);
        assert_eq!(cut_capacity(&g, &tlinks, &edges), 23.0);
        let sides: Vec<bool> = (0..4).map(|i| g.is_source_side(i)).collect();
        assert_eq!(sides, [true, true, false, true]);
        // A second call finds no further path.
        assert_eq!(g.maxflow(), 23.0);

        // Same network with a node carrying both t-links: the common part is pre-paid.
        let mut g = Graph::new(2, 1);
        g.add_tweights(0, 5.0, 2.0);
        g.add_tweights(0, 1.0, 1.0); // accumulates: source 6, sink 3
        g.add_tweights(1, 0.0, 4.0);
        g.add_edge(0, 1, 2.5, 0.0);
        // Paths: 0->t 3, 0->1->t 2.5: total 5.5.
        assert_eq!(g.maxflow(), 5.5);
    }

    fn random_network(rng: &mut Rng, n: usize, integer: bool) -> (Vec<TLink>, Vec<Edge>) {
        let cap = |rng: &mut Rng| -> f64 {
            if rng.below(4) == 0 {
                0.0
            } else if integer {
                rng.below(10) as f64
            } else {
                f64::from(rng.range(0.0, 3.0))
            }
        };
        let tlinks = (0..n).map(|i| (i, cap(rng), cap(rng))).collect();
        let n_edges = rng.below(3 * n as u64 + 1) as usize;
        let edges = (0..n_edges)
            .map(|_| {
                let i = rng.below(n as u64) as usize;
                let j = rng.below(n as u64) as usize;
                (i, j, cap(rng), cap(rng))
            })
            .collect();
        (tlinks, edges)
    }

    fn build(g: &mut Graph, tlinks: &[TLink], edges: &[Edge]) {
        for &(i, cs, ct) in tlinks {
            g.add_tweights(i, cs as f32, ct as f32);
        }
        for &(i, j, c, r) in edges {
            g.add_edge(i, j, c as f32, r as f32);
        }
    }

    #[test]
    fn random_networks_match_brute_force_cuts() {
        let mut rng = Rng::new(4);
        let mut g = Graph::new(0, 0);
        for trial in 0..3000 {
            let n = 1 + rng.below(9) as usize;
            let integer = trial % 2 == 0;
            let (tlinks, mut edges) = random_network(&mut rng, n, integer);
            g.clear(n);
            build(&mut g, &tlinks, &edges);
            let flow = g.maxflow();
            // Self-loops are dropped by add_edge and never cut.
            edges.retain(|e| e.0 != e.1);
            let best = brute_min_cut(n, &tlinks, &edges);
            let cut = cut_capacity(&g, &tlinks, &edges);
            if integer {
                assert_eq!(flow, best, "trial {trial}");
                assert_eq!(cut, flow, "trial {trial}");
            } else {
                assert!(close(flow, best), "trial {trial}: {flow} vs {best}");
                assert!(close(cut, flow), "trial {trial}: cut {cut} vs flow {flow}");
            }
        }
    }

    #[test]
    fn capacity_added_after_maxflow() {
        let mut rng = Rng::new(5);
        let mut g = Graph::new(0, 0);
        for trial in 0..500 {
            let n = 2 + rng.below(7) as usize;
            let (t1, e1) = random_network(&mut rng, n, true);
            let (t2, e2) = random_network(&mut rng, n, true);
            g.clear(n);
            build(&mut g, &t1, &e1);
            g.maxflow();
            build(&mut g, &t2, &e2);
            let flow = g.maxflow();
            let tlinks: Vec<_> = t1.iter().chain(&t2).copied().collect();
            let edges: Vec<_> = e1
                .iter()
                .chain(&e2)
                .filter(|e| e.0 != e.1)
                .copied()
                .collect();
            assert_eq!(flow, brute_min_cut(n, &tlinks, &edges), "trial {trial}");
            assert_eq!(cut_capacity(&g, &tlinks, &edges), flow, "trial {trial}");
        }
    }

    /// Plain Edmonds–Karp as an independent reference for larger grids.
    fn edmonds_karp(n: usize, s: usize, t: usize, edges: &[(usize, usize, f64)]) -> f64 {
        let (mut to, mut cap) = (Vec::new(), Vec::new());
        let mut adj = vec![Vec::new(); n];
        for &(u, v, c) in edges {
            adj[u].push(to.len());
            to.push(v);
            cap.push(c);
            adj[v].push(to.len());
            to.push(u);
            cap.push(0.0);
        }
        let mut flow = 0.0;
        loop {
            let mut pred = vec![usize::MAX; n];
            let mut seen = vec![false; n];
            let mut queue = VecDeque::from([s]);
            seen[s] = true;
            while let Some(u) = queue.pop_front() {
                for &a in &adj[u] {
                    if !seen[to[a]] && cap[a] > 0.0 {
                        seen[to[a]] = true;
                        pred[to[a]] = a;
                        queue.push_back(to[a]);
                    }
                }
            }
            if !seen[t] {
                return flow;
            }
            let mut b = f64::INFINITY;
            let mut v = t;
            while v != s {
                b = b.min(cap[pred[v]]);
                v = to[pred[v] ^ 1];
            }
            let mut v = t;
            while v != s {
                cap[pred[v]] -= b;
                cap[pred[v] ^ 1] += b;
                v = to[pred[v] ^ 1];
            }
            flow += b;
        }
    }

    #[test]
    fn larger_grids_match_edmonds_karp() {
        let mut rng = Rng::new(6);
        let mut graph = Graph::new(0, 0);
        for trial in 0..40 {
            let (w, h) = [(12, 12), (32, 32), (7, 19), (32, 8)][trial % 4];
            let integer = trial % 2 == 0;
            // Every third problem is mostly negative, which runs bidirectional BK.
            let mostly_negative = trial % 3 == 0;
            let unary: Vec<f32> = (0..w * h)
                .map(|_| match (integer, mostly_negative) {
                    (true, false) => rng.below(9) as f32 - 3.0,
                    (true, true) => rng.below(9) as f32 - 5.0,
                    (false, false) => rng.range(-0.6, 1.0),
                    (false, true) => rng.range(-1.0, 0.5),
                })
                .collect();
            let lambda = if integer { 1.0 } else { rng.range(0.05, 1.0) };
            let (s, t) = (w * h, w * h + 1);
            let mut edges = Vec::new();
            let mut constant = 0.0;
            for (i, &u) in unary.iter().enumerate() {
                let u = f64::from(u);
                if u > 0.0 {
                    edges.push((s, i, u));
                } else if u < 0.0 {
                    edges.push((i, t, -u));
                    constant += u;
                }
                let l = f64::from(lambda);
                if (i % w) + 1 < w {
                    edges.extend([(i, i + 1, l), (i + 1, i, l)]);
                }
                if i + w < w * h {
                    edges.extend([(i, i + w, l), (i + w, i, l)]);
                }
            }
            let reference = edmonds_karp(w * h + 2, s, t, &edges) + constant;
            let mut mask = vec![false; w * h];
            let e = grid_min_cut(&mut graph, w, h, &unary, lambda, &mut mask);
            if integer {
                assert_eq!(e, reference, "trial {trial}");
            } else {
                assert!(close(e, reference), "trial {trial}: {e} vs {reference}");
            }
            assert!(
                close(graph.flow() + constant, e),
                "flow + constant != energy"
            );
        }
    }

    #[test]
    fn clear_reuses_graph_like_fresh() {
        let mut rng = Rng::new(7);
        let mut reused = Graph::new(3, 1);
        for trial in 0..300 {
            let n = 1 + rng.below(8) as usize;
            let (tlinks, edges) = random_network(&mut rng, n, trial % 2 == 0);
            reused.clear(n);
            build(&mut reused, &tlinks, &edges);
            let mut fresh = Graph::new(n, edges.len());
            build(&mut fresh, &tlinks, &edges);
            assert_eq!(reused.maxflow(), fresh.maxflow());
            for i in 0..n {
                assert_eq!(reused.is_source_side(i), fresh.is_source_side(i));
            }
        }

        // Grid reuse across sizes, then no reallocation at the steady 32x32 size.
        let mut graph = Graph::new(0, 0);
        for trial in 0..60 {
            let (w, h) = if trial < 20 {
                [(5, 7), (32, 32), (3, 1), (16, 16)][trial % 4]
            } else {
                (32, 32)
            };
            let unary: Vec<f32> = (0..w * h)
                .map(|_| {
                    if rng.below(10) == 0 {
                        rng.range(-1.0, 0.0)
                    } else {
                        rng.range(0.0, 1.0)
                    }
                })
                .collect();
            let lambda = rng.range(0.1, 1.0);
            let (mut m1, mut m2) = (vec![false; w * h], vec![false; w * h]);
            let e1 = grid_min_cut(&mut graph, w, h, &unary, lambda, &mut m1);
            let e2 = grid_min_cut(&mut Graph::new(0, 0), w, h, &unary, lambda, &mut m2);
            assert_eq!(e1, e2);
            assert_eq!(m1, m2);
            if trial == 20 {
                assert_eq!(graph.num_nodes(), 1024);
            }
        }
        let caps = (
            graph.nodes.capacity(),
            graph.arcs.capacity(),
            graph.orphans.capacity(),
        );
        for _ in 0..50 {
            let unary: Vec<f32> = (0..1024).map(|_| rng.range(-0.3, 1.0)).collect();
            let mut mask = vec![false; 1024];
            grid_min_cut(&mut graph, 32, 32, &unary, 0.4, &mut mask);
            let now = (
                graph.nodes.capacity(),
                graph.arcs.capacity(),
                graph.orphans.capacity(),
            );
            assert_eq!(now, caps, "steady-state solve reallocated");
        }
    }

    #[test]
    fn grid_cache_is_invalidated_by_other_uses() {
        let mut rng = Rng::new(9);
        let mut graph = Graph::new(0, 0);
        let random_unary = |rng: &mut Rng, n: usize| -> Vec<f32> {
            (0..n).map(|_| rng.range(-1.0, 1.0)).collect()
        };
        let check = |graph: &mut Graph, w: usize, h: usize, unary: &[f32]| {
            let (mut m1, mut m2) = (vec![false; w * h], vec![false; w * h]);
            let mut fresh = Graph::new(0, 0);
            let e1 = grid_min_cut(graph, w, h, unary, 0.6, &mut m1);
            let e2 = grid_min_cut(&mut fresh, w, h, unary, 0.6, &mut m2);
            assert_eq!((e1, m1), (e2, m2));
            // The flow also sees stale extra arcs even when the mask does not change.
            assert_eq!(graph.flow(), fresh.flow());
        };
        for _ in 0..20 {
            let mut u = random_unary(&mut rng, 16);
            // Corners 0 and 15 on opposite sides, so a stale 0-15 edge would carry flow.
            u[0] = -3.0;
            u[15] = 3.0;
            check(&mut graph, 4, 4, &u);
            check(&mut graph, 2, 8, &u); // same node count, other shape
            check(&mut graph, 4, 4, &u);
            // General use in between: clear + edges, or edges added to the grid graph.
            graph.clear(16);
            graph.add_edge(0, 5, 1.0, 2.0);
            graph.add_tweights(3, 1.0, 0.0);
            graph.maxflow();
            check(&mut graph, 4, 4, &u);
            graph.add_edge(0, 15, 3.0, 3.0);
            graph.add_tweights(7, 0.0, 2.0);
            check(&mut graph, 4, 4, &u);
            graph.add_tweights(2, 5.0, 0.0); // t-links are always rewritten
            check(&mut graph, 4, 4, &u);
        }
    }

    #[test]
    fn grid_topology_is_4_connected() {
        for &(w, h) in &[(1, 1), (1, 5), (6, 1), (2, 2), (3, 4), (5, 3), (32, 32)] {
            let mut g = Graph::new(0, 0);
            g.nodes.resize(w * h, Node::EMPTY);
            g.build_grid_arcs(w as u32, h as u32, 0.25);
            assert_eq!(g.num_edges(), (w - 1) * h + w * (h - 1));
            for i in 0..w * h {
                let (x, y) = (i % w, i / w);
                let mut expected = Vec::new();
                if x + 1 < w {
                    expected.push(i + 1);
                }
                if y + 1 < h {
                    expected.push(i + w);
                }
                if x > 0 {
                    expected.push(i - 1);
                }
                if y > 0 {
                    expected.push(i - w);
                }
                let mut got = Vec::new();
                let mut a = g.nodes[i].first;
                while a != NONE {
                    let arc = g.arcs[ix(a)];
                    assert_eq!(ix(g.arcs[ix(a ^ 1)].head), i, "sister must point back");
                    assert_eq!(arc.r_cap, 0.25);
                    got.push(ix(arc.head));
                    a = arc.next;
                }
                assert_eq!(got, expected, "{w}x{h} node {i}");
            }
        }
    }

    #[test]
    fn sink_tree_only_matches_bidirectional() {
        let mut rng = Rng::new(10);
        for trial in 0..2000 {
            let n = 1 + rng.below(12) as usize;
            let (tlinks, edges) = random_network(&mut rng, n, trial % 2 == 0);
            let mut a = Graph::new(n, edges.len());
            build(&mut a, &tlinks, &edges);
            let mut b = a.clone();
            let (fa, fb) = (a.solve(true), b.solve(false));
            if trial % 2 == 0 {
                assert_eq!(fa, fb, "trial {trial}");
            } else {
                assert!(close(fa, fb), "trial {trial}");
            }
            for i in 0..n {
                assert_eq!(a.is_source_side(i), b.is_source_side(i), "trial {trial}");
            }
        }
    }

    #[test]
    fn planted_occlusion_block_is_recovered() {
        let (w, h) = (32, 32);
        let mut rng = Rng::new(8);
        let in_block = |x: usize, y: usize| (10..18).contains(&x) && (12..20).contains(&y);
        let mut unary: Vec<f32> = (0..w * h)
            .map(|i| {
                if in_block(i % w, i / w) {
                    rng.range(-1.5, -0.5)
                } else {
                    rng.range(0.2, 1.0)
                }
            })
            .collect();
        // Isolated noise (including a corner pixel) and one noisy pair, all away from the block.
        let noise = [
            (2, 2),
            (28, 3),
            (5, 27),
            (25, 25),
            (0, 16),
            (31, 31),
            (20, 5),
            (21, 5),
        ];
        for &(x, y) in &noise {
            unary[y * w + x] = -0.8;
        }
        let truth: Vec<bool> = (0..w * h).map(|i| in_block(i % w, i / w)).collect();
        let mut graph = Graph::new(w * h, 2 * w * h);
        let mut mask = vec![false; w * h];

        let e = grid_min_cut(&mut graph, w, h, &unary, 0.5, &mut mask);
        assert_eq!(mask, truth);
        assert!(e <= grid_energy(w, h, &unary, 0.5, &truth) + 1e-9);

        // Without smoothing the noise survives; with moderate smoothing it is removed.
        let e0 = grid_min_cut(&mut graph, w, h, &unary, 0.0, &mut mask);
        assert_eq!(mask.iter().filter(|&&m| m).count(), 64 + noise.len());
        assert!(e0 < e);
        for lambda in [0.45, 0.5, 0.8, 1.2] {
            grid_min_cut(&mut graph, w, h, &unary, lambda, &mut mask);
            assert_eq!(mask, truth, "lambda {lambda}");
        }
    }

    #[test]
    fn invalid_capacities_act_as_zero() {
        let bad = [f32::NAN, -1.0, f32::NEG_INFINITY, -0.0];
        for &b in &bad {
            let mut g = Graph::new(3, 3);
            g.add_tweights(0, 4.0, b);
            g.add_tweights(2, b, 3.0);
            g.add_tweights(1, b, b);
            g.add_edge(0, 1, 2.0, b);
            g.add_edge(1, 2, 1.0, b);
            g.add_edge(0, 2, b, b);
            assert_eq!(g.num_edges(), 2);
            assert_eq!(g.maxflow(), 1.0);
        }
        // +inf is clamped: finite flow, no NaN.
        let mut g = Graph::new(2, 1);
        g.add_tweights(0, f32::INFINITY, 0.0);
        g.add_tweights(1, 0.0, f32::INFINITY);
        g.add_edge(0, 1, f32::INFINITY, 0.0);
        assert_eq!(g.maxflow(), f64::from(f32::MAX));

        // Grid: NaN unary acts as 0, NaN / negative smoothness as 0; energies stay finite.
        let unary = [-1.0, f32::NAN, f32::NEG_INFINITY, 0.5, f32::INFINITY, -0.2];
        let mut graph = Graph::new(0, 0);
        let mut mask = [false; 6];
        for lambda in [f32::NAN, -3.0, 0.0, 0.1, 10.0, f32::INFINITY] {
            let e = grid_min_cut(&mut graph, 3, 2, &unary, lambda, &mut mask);
            assert!(e.is_finite());
            assert_eq!(e, grid_energy(3, 2, &unary, lambda, &mask));
            if lambda < 100.0 {
                assert!(mask[2], "-inf unary is always taken");
                assert!(!mask[4], "+inf unary is never taken");
            }
        }
    }

    #[test]
    fn degenerate_sizes() {
        let mut graph = Graph::new(0, 0);
        assert_eq!(graph.maxflow(), 0.0);
        let mut empty: [bool; 0] = [];
        assert_eq!(grid_min_cut(&mut graph, 0, 0, &[], 1.0, &mut empty), 0.0);
        assert_eq!(grid_min_cut(&mut graph, 0, 7, &[], 1.0, &mut empty), 0.0);
        assert_eq!(grid_energy(5, 0, &[], 1.0, &empty), 0.0);
        let mut one = [false];
        assert_eq!(grid_min_cut(&mut graph, 1, 1, &[-2.0], 1.0, &mut one), -2.0);
        assert!(one[0]);
        let mut g = Graph::new(1, 0);
        g.add_edge(0, 0, 5.0, 5.0); // self-loop, dropped
        g.add_tweights(0, 1.0, 1.0);
        assert_eq!(g.num_edges(), 0);
        assert_eq!(g.maxflow(), 1.0);
    }
}
