//! Which triangles of a surface a query sees: all of them, or all but a list. A point of a
//! self-contact pair ignores the part of its own body's surface that was near it at rest
//! (`contact::exclusion`); every query of the smooth and polygonal potentials that such a
//! point makes takes its filter.

/// The triangles a query sees (triangle indices of the surface's mesh).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TriangleFilter<'a> {
    /// Every triangle (a pair of two bodies).
    #[default]
    All,
    /// Every triangle but these (sorted ascending, each once).
    Except(&'a [u32]),
}

impl TriangleFilter<'_> {
    /// Whether triangle t is seen.
    #[inline]
    pub fn keeps(self, t: u32) -> bool {
        match self {
            TriangleFilter::All => true,
            TriangleFilter::Except(list) => list.binary_search(&t).is_err(),
        }
    }

    /// Whether every triangle is seen.
    #[inline]
    pub fn is_all(self) -> bool {
        matches!(self, TriangleFilter::All) || matches!(self, TriangleFilter::Except(l) if l.is_empty())
    }
}

#[cfg(test)]
mod tests {
    use super::TriangleFilter;

    #[test]
    fn except_hides_exactly_its_list() {
        let list = [2, 5, 9];
        let f = TriangleFilter::Except(&list);
        let kept: Vec<u32> = (0..12).filter(|&t| f.keeps(t)).collect();
        assert_eq!(kept, vec![0, 1, 3, 4, 6, 7, 8, 10, 11]);
        assert!((0..12).all(|t| TriangleFilter::All.keeps(t)));
        assert!(TriangleFilter::Except(&[]).is_all() && !f.is_all());
    }
}
