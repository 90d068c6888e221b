//! The priority queue of the priority flood: a radix heap (Ahuja, Mehlhorn, Orlin & Tarjan
//! 1990) on 64-bit keys.
//!
//! A flood is a *monotone* queue: every key pushed is at least the last key popped (a node is
//! pushed only when it is higher than the node being expanded). A radix heap exploits that:
//! bucket `b` holds the keys whose highest bit differing from the last popped key is bit
//! `b - 1` (bucket 0: equal keys). Pushing is an append; popping takes from bucket 0 or, when it
//! is empty, moves the smallest non-empty bucket down around its minimum. Each entry moves at
//! most 64 times, in practice a few, and the buckets are plain vectors: far fewer cache misses
//! than a binary heap of the same entries. Keys pushed below the last popped key are a logic
//! error of the caller; they are still popped (a debug assertion catches them in tests).
//! Equal keys come out last in, first out; the order is a pure function of the pushes.

/// A monotone min-priority queue of `(key, node)`.
#[derive(Debug)]
pub(crate) struct RadixHeap {
    last: u64,
    len: usize,
    buckets: Vec<Vec<(u64, u32)>>,
}

impl RadixHeap {
    /// An empty queue.
    pub(crate) fn new() -> Self {
        RadixHeap {
            last: 0,
            len: 0,
            buckets: (0..65).map(|_| Vec::new()).collect(),
        }
    }

    #[inline(always)]
    fn bucket(last: u64, key: u64) -> usize {
        (64 - (key ^ last).leading_zeros()) as usize
    }

    /// Add `node` with `key` (at least the last key popped).
    #[inline]
    pub(crate) fn push(&mut self, key: u64, node: u32) {
        debug_assert!(key >= self.last);
        let b = Self::bucket(self.last, key.max(self.last));
        self.buckets[b].push((key, node));
        self.len += 1;
    }

    /// The entry of smallest key, or `None` when empty.
    #[inline]
    pub(crate) fn pop(&mut self) -> Option<(u64, u32)> {
        if self.buckets[0].is_empty() {
            if self.len == 0 {
                return None;
            }
            let i = (1..65).find(|&i| !self.buckets[i].is_empty())?;
            let mut items = std::mem::take(&mut self.buckets[i]);
            self.last = items.iter().map(|e| e.0).min()?;
            for &(key, node) in &items {
                let b = Self::bucket(self.last, key);
                self.buckets[b].push((key, node));
            }
            items.clear();
            self.buckets[i] = items; // keep the allocation; nothing moved into bucket i
        }
        self.len -= 1;
        self.buckets[0].pop()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pops_in_key_order_under_monotone_pushes() {
        let mut q = RadixHeap::new();
        let mut s: u64 = 12345;
        let mut next = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
            s >> 40
        };
        for i in 0..500 {
            q.push(next(), i);
        }
        let mut last = 0;
        let mut popped = 0;
        while let Some((k, _)) = q.pop() {
            assert!(k >= last);
            last = k;
            popped += 1;
            // Monotone pushes interleaved with pops.
            if popped < 2000 {
                q.push(last + next() % 1000, popped);
            }
        }
        assert_eq!(popped, 500 + 1999);
        assert!(q.pop().is_none());
    }
}
