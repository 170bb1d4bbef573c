//! Reading a path back from a search tree.

/// The nodes from `last` back to the root of a tree, `last` first, following
/// `parent` (`None` at the root). Every tree planner reads its path with it.
pub fn to_root(last: usize, parent: impl Fn(usize) -> Option<usize>) -> Vec<usize> {
    let mut out = vec![last];
    let mut i = last;
    while let Some(p) = parent(i) {
        out.push(p);
        i = p;
    }
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn walks_to_the_root() {
        let parents = [None, Some(0), Some(1), Some(0)];
        assert_eq!(super::to_root(2, |i| parents[i]), [2, 1, 0]);
        assert_eq!(super::to_root(3, |i| parents[i]), [3, 0]);
        assert_eq!(super::to_root(0, |i| parents[i]), [0]);
    }
}
