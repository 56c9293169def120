//! A min-priority queue of grid vertices with lazy deletion (§13): removing or re-keying a
//! vertex only updates its stored key; stale heap entries are dropped when they surface.

use super::costmap::Cost;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// A D* Lite key `[k1, k2]` in exact cost ticks, compared lexicographically.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Key(pub Cost, pub Cost);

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
            .cmp(&self.key)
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

    #[test]
    fn pops_in_key_order_and_skips_removed_and_rekeyed_entries() {
        let mut q = LazyQueue::new(5);
        q.insert(0, Key(30, 0));
        q.insert(1, Key(10, 20));
        q.insert(2, Key(10, 10));
        q.insert(3, Key(5, 0));
        q.remove(3);
        q.insert(0, Key(1, 0));
        assert_eq!(q.pop(), Some((Key(1, 0), 0)));
        assert_eq!(q.pop(), Some((Key(10, 10), 2)));
        assert_eq!(q.pop(), Some((Key(10, 20), 1)));
        assert_eq!(q.pop(), None);
        assert_eq!(q.top(), None);
    }
}
