//! [`VrIndex`]: from a value reference to the variable's position in the model's table, in
//! one indexed load per access.
//!
//! Every `fmi2Get*` / `fmi2Set*` value goes through this lookup, so it is the FMI boundary's
//! hottest path after the model itself. A binary search over the sorted value references was
//! about a third of the cylinder's get path (six dependent compares per value for 50
//! variables); a table indexed by the value reference is one bounds check and one load.
//!
//! Value references are chosen by the model author, and nothing in FMI 2.0 keeps them small:
//! a table numbered in the millions would make a direct table of megabytes per instance. So the
//! direct table is used only while it stays small ([`VrIndex::DENSE_LIMIT`] entries, or a few
//! per variable); a sparser numbering keeps the sorted table and its binary search. Both give
//! the same answer for every value reference (the tests check them against each other).

use crate::variable::Variable;

/// Marks a value reference that names no variable in the direct table.
const NONE: u32 = u32::MAX;

/// The value-reference index of one variable table.
#[derive(Clone, Debug)]
pub enum VrIndex {
    /// `slots[vr]` is the position of the variable with value reference `vr`, or [`NONE`].
    Direct(Vec<u32>),
    /// (value reference, position), sorted by value reference.
    Sorted(Vec<(u32, usize)>),
}

impl VrIndex {
    /// A direct table is used up to this many entries (16 KiB), or 8 per variable if more.
    pub const DENSE_LIMIT: usize = 4096;

    /// The index of `vars` (value references are unique in a checked table; should one repeat,
    /// the first variable with it is found, as [`crate::variable::check_table`] reports).
    pub fn new(vars: &[Variable]) -> Self {
        let span = vars.iter().map(|v| v.vr as usize + 1).max().unwrap_or(0);
        if span <= Self::DENSE_LIMIT.max(8 * vars.len()) && vars.len() < NONE as usize {
            let mut slots = vec![NONE; span];
            for (i, v) in vars.iter().enumerate().rev() {
                slots[v.vr as usize] = i as u32;
            }
            Self::Direct(slots)
        } else {
            let mut sorted: Vec<(u32, usize)> =
                vars.iter().enumerate().map(|(i, v)| (v.vr, i)).collect();
            // Stable, so that of equal value references the first variable is found first.
            sorted.sort_by_key(|&(r, _)| r);
            sorted.dedup_by_key(|&mut (r, _)| r);
            Self::Sorted(sorted)
        }
    }

    /// The position of the variable with value reference `vr`, if there is one.
    #[inline]
    pub fn position(&self, vr: u32) -> Option<usize> {
        match self {
            Self::Direct(slots) => match slots.get(vr as usize) {
                Some(&i) if i != NONE => Some(i as usize),
                _ => None,
            },
            Self::Sorted(sorted) => sorted
                .binary_search_by_key(&vr, |&(r, _)| r)
                .ok()
                .map(|k| sorted[k].1),
        }
    }

    /// Whether this index is the direct table.
    pub fn is_direct(&self) -> bool {
        matches!(self, Self::Direct(_))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::variable::{Causality, VarType};

    fn table(vrs: &[u32]) -> Vec<Variable> {
        vrs.iter()
            .map(|&vr| Variable::new("v", vr, VarType::Real, Causality::Output))
            .collect()
    }

    /// The reference answer: the first variable with value reference `vr`, by a linear scan.
    fn scan(vars: &[Variable], vr: u32) -> Option<usize> {
        vars.iter().position(|v| v.vr == vr)
    }

    fn probes(vars: &[Variable]) -> Vec<u32> {
        let mut p: Vec<u32> = (0..300).collect();
        for v in vars {
            p.extend([v.vr.wrapping_sub(1), v.vr, v.vr.wrapping_add(1)]);
        }
        p.extend([4095, 4096, 4097, u32::MAX - 1, u32::MAX]);
        p
    }

    #[test]
    fn a_small_numbering_gets_the_direct_table_and_finds_what_a_scan_finds() {
        // The cylinder's shape: groups of value references with gaps between them.
        let vars = table(&[0, 1, 2, 19, 30, 33, 40, 100, 104, 200, 214, 222, 230, 7]);
        let index = VrIndex::new(&vars);
        assert!(index.is_direct(), "231 entries for 14 variables");
        for vr in probes(&vars) {
            assert_eq!(index.position(vr), scan(&vars, vr), "vr {vr}");
        }
    }

    #[test]
    fn a_sparse_numbering_keeps_the_sorted_table_and_finds_what_a_scan_finds() {
        let vars = table(&[5, 4_000_000_000, 17, 1 << 20, u32::MAX - 1, 3]);
        let index = VrIndex::new(&vars);
        assert!(!index.is_direct(), "a direct table would have 2^32 entries");
        for vr in probes(&vars) {
            assert_eq!(index.position(vr), scan(&vars, vr), "vr {vr}");
        }
    }

    #[test]
    fn both_tables_give_the_first_of_repeated_value_references() {
        let vrs = [9, 3, 9, 3, 12];
        for vars in [table(&vrs), table(&[&vrs[..], &[1 << 30]].concat())] {
            let index = VrIndex::new(&vars);
            for vr in probes(&vars) {
                assert_eq!(index.position(vr), scan(&vars, vr), "vr {vr}");
            }
        }
    }

    #[test]
    fn an_empty_table_finds_nothing() {
        let index = VrIndex::new(&[]);
        assert_eq!(index.position(0), None);
        assert_eq!(index.position(u32::MAX), None);
    }
}
