//! Greedy colouring of stencils so that stencils of one colour share no node: their
//! contributions can be scattered in parallel, and every matrix entry receives its terms
//! in the same order whatever the thread count (bitwise reproducible assembly).

/// Colours stencils (each a list of node indices, `u32::MAX` entries ignored).
/// Returns the stencil indices of each colour, ascending within a colour.
pub fn color_stencils<'a>(node_count: usize, stencils: impl Iterator<Item = &'a [u32]>) -> Vec<Vec<u32>> {
    // Bit k of used[n]: colour k already touches node n (128 colours per word; more
    // words are added if a mesh ever needs them).
    let mut used: Vec<Vec<u128>> = vec![vec![0u128]; node_count];
    let mut colors: Vec<Vec<u32>> = Vec::new();
    for (e, s) in stencils.enumerate() {
        let mut word = 0usize;
        let color = loop {
            let mut taken = 0u128;
            for &n in s.iter().filter(|&&n| n != u32::MAX) {
                taken |= used[n as usize].get(word).copied().unwrap_or(0);
            }
            if taken != u128::MAX {
                break word * 128 + (!taken).trailing_zeros() as usize;
            }
            word += 1;
        };
        for &n in s.iter().filter(|&&n| n != u32::MAX) {
            let w = &mut used[n as usize];
            if w.len() <= color / 128 {
                w.resize(color / 128 + 1, 0);
            }
            w[color / 128] |= 1u128 << (color % 128);
        }
        if colors.len() <= color {
            colors.resize(color + 1, Vec::new());
        }
        colors[color].push(e as u32);
    }
    colors
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stencils_of_one_color_share_no_node() {
        let (p, t) =
            crate::mesh::generate::box_tets(Default::default(), crate::math::Vec3::new(1.0, 1.0, 1.0), [3, 3, 3]);
        let colors = color_stencils(p.len(), t.iter().map(|t| &t[..]));
        let mut seen = 0;
        for c in &colors {
            let mut mark = vec![false; p.len()];
            for &e in c {
                for &n in &t[e as usize] {
                    assert!(!mark[n as usize]);
                    mark[n as usize] = true;
                }
                seen += 1;
            }
        }
        assert_eq!(seen, t.len());
        assert!(colors.len() < 64, "{} colours", colors.len());
    }
}
