//! The order of gets and sets at a communication point, from the variable-level
//! dependency graph.
//!
//! Nodes are the outputs and connected inputs of every FMU. Edges run from an output to
//! the inputs it is connected to, and inside an FMU from an input to every output that
//! depends on it directly (the modelDescription's `<Outputs>` dependencies, or its
//! `<InitialUnknowns>` during initialization; an undeclared list means "all inputs").
//! Levels of that graph give batches: all outputs of one FMU at one level are read with
//! one `fmi2Get…`, all its inputs at one level set with one `fmi2Set…`. A strongly
//! connected part of the graph is an algebraic loop: its batches are repeated until its
//! outputs settle (fixed-point iteration) — see [`Step::Loop`].

use std::collections::BTreeMap;

use crate::access::Ty;

/// A node: an output (`input` false) or an input of FMU `slave`, by its position in that
/// FMU's list of outputs or inputs of its type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Node {
    pub slave: usize,
    pub input: bool,
    pub ty: Ty,
    pub index: usize,
}

/// One operation of an exchange: read outputs, or set inputs, of one FMU and type.
#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    Batch {
        slave: usize,
        input: bool,
        ty: Ty,
        indices: Vec<usize>,
    },
    /// An algebraic loop: `body` is repeated until the outputs it reads settle.
    Loop { body: Vec<Step>, nodes: Vec<Node> },
}

/// The graph's edges: `edges[n]` lists the nodes `n` feeds.
pub struct Graph {
    pub nodes: Vec<Node>,
    pub edges: Vec<Vec<usize>>,
}

impl Graph {
    pub fn new(nodes: Vec<Node>) -> Self {
        let edges = vec![Vec::new(); nodes.len()];
        Graph { nodes, edges }
    }

    pub fn position(&self, node: &Node) -> Option<usize> {
        self.nodes.iter().position(|n| n == node)
    }

    pub fn edge(&mut self, from: usize, to: usize) {
        if !self.edges[from].contains(&to) {
            self.edges[from].push(to);
        }
    }

    /// Strongly connected components (Tarjan), each a list of node positions.
    fn components(&self) -> Vec<Vec<usize>> {
        struct Tarjan<'a> {
            g: &'a Graph,
            index: Vec<Option<usize>>,
            low: Vec<usize>,
            on_stack: Vec<bool>,
            stack: Vec<usize>,
            next: usize,
            out: Vec<Vec<usize>>,
        }
        impl Tarjan<'_> {
            fn visit(&mut self, v: usize) {
                self.index[v] = Some(self.next);
                self.low[v] = self.next;
                self.next += 1;
                self.stack.push(v);
                self.on_stack[v] = true;
                for k in 0..self.g.edges[v].len() {
                    let w = self.g.edges[v][k];
                    match self.index[w] {
                        None => {
                            self.visit(w);
                            self.low[v] = self.low[v].min(self.low[w]);
                        }
                        Some(i) if self.on_stack[w] => self.low[v] = self.low[v].min(i),
                        _ => {}
                    }
                }
                if Some(self.low[v]) == self.index[v] {
                    let mut part = Vec::new();
                    while let Some(w) = self.stack.pop() {
                        self.on_stack[w] = false;
                        part.push(w);
                        if w == v {
                            break;
                        }
                    }
                    part.sort_unstable();
                    self.out.push(part);
                }
            }
        }
        let n = self.nodes.len();
        let mut t = Tarjan {
            g: self,
            index: vec![None; n],
            low: vec![0; n],
            on_stack: vec![false; n],
            stack: Vec::new(),
            next: 0,
            out: Vec::new(),
        };
        for v in 0..n {
            if t.index[v].is_none() {
                t.visit(v);
            }
        }
        t.out
    }

    /// The exchange in batches, in dependency order. Loops (a component of more than one
    /// node, or a node feeding itself) become [`Step::Loop`]s.
    pub fn schedule(&self) -> Vec<Step> {
        let parts = self.components();
        let mut part_of = vec![0; self.nodes.len()];
        for (p, members) in parts.iter().enumerate() {
            for &m in members {
                part_of[m] = p;
            }
        }
        // Levels of the condensed graph: longest path from a source.
        let mut level = vec![0usize; parts.len()];
        // Tarjan emits components in reverse topological order.
        for p in (0..parts.len()).rev() {
            for &m in &parts[p] {
                for &w in &self.edges[m] {
                    let q = part_of[w];
                    if q != p {
                        level[q] = level[q].max(level[p] + 1);
                    }
                }
            }
        }
        let looping =
            |p: usize| parts[p].len() > 1 || self.edges[parts[p][0]].contains(&parts[p][0]);
        // Group plain nodes by (level, slave, kind, type); each loop is one step at its level.
        let mut steps: BTreeMap<(usize, usize, usize, bool, Ty), Step> = BTreeMap::new();
        for (p, members) in parts.iter().enumerate() {
            if looping(p) {
                let nodes: Vec<Node> = members.iter().map(|&m| self.nodes[m]).collect();
                let mut body = batches(&nodes);
                // Inputs first (from the current guesses), then the outputs they move.
                body.sort_by_key(|s| match s {
                    Step::Batch { input, .. } => !*input,
                    Step::Loop { .. } => true,
                });
                steps.insert(
                    (level[p], 1, p, false, Ty::Real),
                    Step::Loop { body, nodes },
                );
                continue;
            }
            let n = self.nodes[members[0]];
            let key = (level[p], 0, n.slave, n.input, n.ty);
            match steps.entry(key).or_insert_with(|| Step::Batch {
                slave: n.slave,
                input: n.input,
                ty: n.ty,
                indices: Vec::new(),
            }) {
                Step::Batch { indices, .. } => indices.push(n.index),
                Step::Loop { .. } => unreachable!("loops have their own keys"),
            }
        }
        let mut out: Vec<Step> = steps.into_values().collect();
        for s in &mut out {
            if let Step::Batch { indices, .. } = s {
                indices.sort_unstable();
            }
        }
        out
    }
}

/// The nodes as one batch per (slave, kind, type), in a fixed order.
pub fn batches(nodes: &[Node]) -> Vec<Step> {
    let mut groups: BTreeMap<(usize, bool, Ty), Vec<usize>> = BTreeMap::new();
    for n in nodes {
        groups
            .entry((n.slave, n.input, n.ty))
            .or_default()
            .push(n.index);
    }
    groups
        .into_iter()
        .map(|((slave, input, ty), mut indices)| {
            indices.sort_unstable();
            Step::Batch {
                slave,
                input,
                ty,
                indices,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn out(slave: usize, index: usize) -> Node {
        Node {
            slave,
            input: false,
            ty: Ty::Real,
            index,
        }
    }
    fn inp(slave: usize, index: usize) -> Node {
        Node {
            slave,
            input: true,
            ty: Ty::Real,
            index,
        }
    }

    /// A.y1 (no feed-through) → B.u → B.y (feed-through) → A.u2 → A.y2 (feed-through on
    /// u2): acyclic between variables although A and B feed each other.
    #[test]
    fn orders_by_variables_not_by_fmus() {
        let nodes = vec![out(0, 0), inp(1, 0), out(1, 0), inp(0, 0), out(0, 1)];
        let mut g = Graph::new(nodes);
        for (a, b) in [(0, 1), (1, 2), (2, 3), (3, 4)] {
            g.edge(a, b);
        }
        let s = g.schedule();
        assert_eq!(s.len(), 5, "{s:?}");
        assert!(s.iter().all(|s| matches!(s, Step::Batch { .. })));
        assert_eq!(
            s[0],
            Step::Batch {
                slave: 0,
                input: false,
                ty: Ty::Real,
                indices: vec![0]
            }
        );
        assert_eq!(
            s[4],
            Step::Batch {
                slave: 0,
                input: false,
                ty: Ty::Real,
                indices: vec![1]
            }
        );
    }

    #[test]
    fn a_cycle_and_a_self_loop_are_loops() {
        // A.y → B.u → B.y → A.u → A.y (both feed-through): one loop of four nodes.
        let mut g = Graph::new(vec![out(0, 0), inp(1, 0), out(1, 0), inp(0, 0)]);
        for (a, b) in [(0, 1), (1, 2), (2, 3), (3, 0)] {
            g.edge(a, b);
        }
        let s = g.schedule();
        assert_eq!(s.len(), 1);
        let Step::Loop { body, nodes } = &s[0] else {
            panic!("{s:?}")
        };
        assert_eq!(nodes.len(), 4);
        assert!(matches!(body[0], Step::Batch { input: true, .. }));
        // A.y → A.u with A.y depending on A.u.
        let mut g = Graph::new(vec![out(0, 0), inp(0, 0)]);
        g.edge(0, 1);
        g.edge(1, 0);
        assert!(matches!(g.schedule()[0], Step::Loop { .. }));
    }

    #[test]
    fn same_level_nodes_of_one_fmu_share_a_batch() {
        // Two outputs of A feed two inputs of B.
        let mut g = Graph::new(vec![out(0, 0), out(0, 1), inp(1, 0), inp(1, 1)]);
        g.edge(0, 2);
        g.edge(1, 3);
        let s = g.schedule();
        assert_eq!(
            s,
            vec![
                Step::Batch {
                    slave: 0,
                    input: false,
                    ty: Ty::Real,
                    indices: vec![0, 1]
                },
                Step::Batch {
                    slave: 1,
                    input: true,
                    ty: Ty::Real,
                    indices: vec![0, 1]
                },
            ]
        );
    }
}
