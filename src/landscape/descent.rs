//! Greedy descent on the k-nearest-neighbour graph of the samples (paper §3.5, step 4).

use rayon::prelude::*;

use crate::so3::Neighbours;

/// Ordering key of a sample: its value (NaN read as +∞), then its index, so that plateaus of
/// exactly equal values drain towards the smallest index and every descent terminates.
#[inline]
fn key(values: &[f64], i: usize) -> (f64, usize) {
    let v = values.get(i).copied().unwrap_or(f64::INFINITY);
    (if v.is_nan() { f64::INFINITY } else { v }, i)
}

#[inline]
fn less(a: (f64, usize), b: (f64, usize)) -> bool {
    a.0 < b.0 || (a.0 == b.0 && a.1 < b.1)
}

/// The result of greedy descent: for every sample its next step and its terminal sample
/// (a local minimum of the graph), plus the terminal samples and their basin sizes.
///
/// From sample i the descent moves to the neighbour j with the smallest value (exact ties:
/// smallest index), provided (d_j, j) < (d_i, i) lexicographically; it stops when no neighbour
/// is smaller. Because the key strictly decreases along a path, there are no cycles. Terminals
/// are found by parallel pointer jumping, so the result does not depend on the thread count.
#[derive(Debug, Clone, PartialEq)]
pub struct Descent {
    /// One descent step per sample (`next[i] == i` for a terminal sample).
    pub next: Vec<u32>,
    /// The terminal sample every sample descends to.
    pub terminal: Vec<u32>,
    /// The terminal samples (local minima of the graph), by increasing index.
    pub minima: Vec<u32>,
    /// `basin[m]` = number of samples that descend to `minima[m]` (itself included).
    pub basin: Vec<u32>,
}

impl Descent {
    /// Runs the descent on `values` over the graph `neighbours` (built on the same samples).
    ///
    /// Neighbour indices outside `values` are ignored; samples without a neighbour list are
    /// terminal.
    pub fn run(values: &[f64], neighbours: &Neighbours) -> Descent {
        let n = values.len().min(u32::MAX as usize);
        let values = &values[..n];
        let next: Vec<u32> = (0..n)
            .into_par_iter()
            .with_min_len(4096)
            .map(|i| {
                let mut best = key(values, i);
                for &j in neighbours.neighbours(i) {
                    let j = j as usize;
                    if j >= n {
                        continue;
                    }
                    let kj = key(values, j);
                    if less(kj, best) {
                        best = kj;
                    }
                }
                best.1 as u32
            })
            .collect();

        // Pointer jumping: after round r every pointer has advanced 2^r steps (or reached a root).
        let mut terminal = next.clone();
        loop {
            let jumped: Vec<u32> = terminal
                .par_iter()
                .with_min_len(4096)
                .map(|&t| terminal[t as usize])
                .collect();
            let changed = jumped
                .par_iter()
                .zip(terminal.par_iter())
                .any(|(a, b)| a != b);
            terminal = jumped;
            if !changed {
                break;
            }
        }

        let minima: Vec<u32> = next
            .par_iter()
            .enumerate()
            .filter(|&(i, &t)| t as usize == i)
            .map(|(i, _)| i as u32)
            .collect();
        let mut counts = vec![0u32; n];
        for &t in &terminal {
            counts[t as usize] += 1;
        }
        let basin = minima.iter().map(|&m| counts[m as usize]).collect();
        Descent {
            next,
            terminal,
            minima,
            basin,
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.next.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.next.is_empty()
    }

    /// The descent path from sample `start` to its terminal (both included); empty when
    /// `start` is out of range.
    pub fn path(&self, start: usize) -> Vec<u32> {
        let mut out = Vec::new();
        let Some(&first) = self.next.get(start) else {
            return out;
        };
        let mut i = start as u32;
        out.push(i);
        let mut j = first;
        while j != i {
            out.push(j);
            i = j;
            j = self.next[i as usize];
        }
        out
    }
}
