//! A min-priority queue of grid vertices with lazy deletion (§13): removing or re-keying a
//! vertex only updates its stored key; stale heap entries are dropped when they surface.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// A D* Lite key `[k1, k2]`, compared lexicographically with a total order on f64.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Key(pub f64, pub f64);

impl Key {
    fn total_cmp(&self, other: &Key) -> Ordering {
        self.0.total_cmp(&other.0).then(self.1.total_cmp(&other.1))
    }

    /// Whether `self` sorts strictly before `other`.
    pub fn less(&self, other: &Key) -> bool {
        self.total_cmp(other) == Ordering::Less
    }

    /// Whether `self` sorts before `other`, or ties with it up to a rounding tolerance `eps`
    /// (relative to the key's size). Sums of edge costs and the direct heuristic round
    /// differently, so an exact tie in the maths can come out either way in floating point.
    pub fn not_after(&self, other: &Key, eps: f64) -> bool {
        let tol = |a: f64, b: f64| eps * (1.0 + a.abs().max(b.abs()).min(f64::MAX));
        if self.0 < other.0 - tol(self.0, other.0) {
            return true;
        }
        let first_ties = self.0 == other.0 || (self.0 - other.0).abs() <= tol(self.0, other.0);
        first_ties && (self.1 == other.1 || self.1 <= other.1 + tol(self.1, other.1))
    }
}

#[derive(Debug, Clone, Copy)]
struct Entry {
    key: Key,
    vertex: usize,
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    /// Reversed, so `BinaryHeap` (a max-heap) pops the smallest key; ties by vertex index so the
    /// order is deterministic.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .key
            .total_cmp(&self.key)
            .then(other.vertex.cmp(&self.vertex))
    }
}

/// The open list over vertices `0..n`.
#[derive(Debug, Clone)]
pub struct LazyQueue {
    heap: BinaryHeap<Entry>,
    current: Vec<Option<Key>>,
}

impl LazyQueue {
    pub fn new(vertices: usize) -> Self {
        Self {
            heap: BinaryHeap::new(),
            current: vec![None; vertices],
        }
    }

    /// Inserts `v` with `key`, or re-keys it if it is already queued.
    pub fn insert(&mut self, v: usize, key: Key) {
        self.current[v] = Some(key);
        self.heap.push(Entry { key, vertex: v });
    }

    /// Removes `v` if it is queued.
    pub fn remove(&mut self, v: usize) {
        self.current[v] = None;
    }

    /// Drops stale entries from the top of the heap.
    fn discard_stale(&mut self) {
        while let Some(top) = self.heap.peek() {
            if self.current[top.vertex] == Some(top.key) {
                return;
            }
            self.heap.pop();
        }
    }

    /// The smallest key and its vertex, or `None` when empty.
    pub fn top(&mut self) -> Option<(Key, usize)> {
        self.discard_stale();
        self.heap.peek().map(|e| (e.key, e.vertex))
    }

    /// Removes and returns the vertex with the smallest key.
    pub fn pop(&mut self) -> Option<(Key, usize)> {
        let top = self.top()?;
        self.heap.pop();
        self.remove(top.1);
        Some(top)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const INF: Key = Key(f64::INFINITY, f64::INFINITY);

    #[test]
    fn pops_in_key_order_and_skips_removed_and_rekeyed_entries() {
        let mut q = LazyQueue::new(5);
        q.insert(0, Key(3.0, 0.0));
        q.insert(1, Key(1.0, 2.0));
        q.insert(2, Key(1.0, 1.0));
        q.insert(3, Key(0.5, 0.0));
        q.remove(3);
        q.insert(0, Key(0.1, 0.0));
        assert_eq!(q.pop(), Some((Key(0.1, 0.0), 0)));
        assert_eq!(q.pop(), Some((Key(1.0, 1.0), 2)));
        assert_eq!(q.pop(), Some((Key(1.0, 2.0), 1)));
        assert_eq!(q.pop(), None);
        assert_eq!(q.top(), None);
    }

    #[test]
    fn near_ties_count_as_not_after() {
        let eps = 1e-9;
        assert!(Key(1.0 + 1e-12, 0.5).not_after(&Key(1.0, 0.6), eps));
        assert!(Key(1.0, 0.6).not_after(&Key(1.0, 0.6), eps));
        assert!(!Key(1.0, 0.7).not_after(&Key(1.0, 0.6), eps));
        assert!(!Key(1.1, 0.0).not_after(&Key(1.0, 0.6), eps));
        assert!(Key(0.9, 9.0).not_after(&Key(1.0, 0.6), eps));
        assert!(Key(3.0, 1.0).not_after(&INF, eps));
        assert!(!INF.not_after(&Key(3.0, 1.0), eps));
    }

    #[test]
    fn infinite_keys_sort_last() {
        assert!(Key(5.0, f64::INFINITY).less(&INF));
        assert!(!INF.less(&INF));
        assert!(Key(1.0, 1.0).less(&Key(1.0, 2.0)));
    }
}
