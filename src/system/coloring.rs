//! Greedy colouring of stencils so that stencils of one colour share no node: their
//! contributions can be scattered in parallel, and every matrix entry receives its terms
//! in the same order whatever the thread count (bitwise reproducible assembly).

/// Colours stencils (each a list of node indices, `u32::MAX` entries ignored).
/// Returns the stencil indices of each colour, ascending within a colour.
pub fn color_stencils<'a>(node_count: usize, stencils: impl Iterator<Item = &'a [u32]>) -> Vec<Vec<u32>> {
    try_color_stencils(node_count, stencils)
        .unwrap_or_else(|_| std::alloc::handle_alloc_error(std::alloc::Layout::new::<u128>()))
}

/// [`color_stencils`], with `OutOfMemory` when its tables do not fit. (The words past the
/// first 128 colours of a node, which no mesh here needs, still grow infallibly.)
pub fn try_color_stencils<'a>(
    node_count: usize,
    stencils: impl Iterator<Item = &'a [u32]>,
) -> crate::error::Result<Vec<Vec<u32>>> {
    // Bit k of used[n]: colour k already touches node n, the first 128 colours in one
    // flat word per node; more words per node in `more` if a mesh ever needs them.
    let mut used = crate::alloc::filled(node_count, 0u128, "the element colouring")?;
    let mut more: Vec<Vec<u128>> = Vec::new();
    let word_of = |used: &[u128], more: &[Vec<u128>], n: usize, word: usize| {
        if word == 0 {
            used[n]
        } else {
            more.get(n).and_then(|w| w.get(word - 1)).copied().unwrap_or(0)
        }
    };
    let mut color_of: Vec<u32> = Vec::new();
    for s in stencils {
        let mut word = 0usize;
        let color = loop {
            let mut taken = 0u128;
            for &n in s.iter().filter(|&&n| n != u32::MAX) {
                taken |= word_of(&used, &more, n as usize, word);
            }
            if taken != u128::MAX {
                break word * 128 + (!taken).trailing_zeros() as usize;
            }
            word += 1;
        };
        for &n in s.iter().filter(|&&n| n != u32::MAX) {
            let bit = 1u128 << (color % 128);
            if color < 128 {
                used[n as usize] |= bit;
            } else {
                if more.len() < node_count {
                    more.resize(node_count, Vec::new());
                }
                let w = &mut more[n as usize];
                if w.len() < color / 128 {
                    w.resize(color / 128, 0);
                }
                w[color / 128 - 1] |= bit;
            }
        }
        if color_of.len() == color_of.capacity() {
            let room = 2 * color_of.len().max(64);
            crate::alloc::reserve(&mut color_of, room, "the element colouring")?;
        }
        color_of.push(color as u32);
    }
    // the stencils of each colour, ascending: counted first, so each list is allocated once
    let ncolors = color_of.iter().map(|&c| c as usize + 1).max().unwrap_or(0);
    let mut count = crate::alloc::filled(ncolors, 0usize, "the element colouring")?;
    color_of.iter().for_each(|&c| count[c as usize] += 1);
    let mut colors = crate::alloc::vec_with_capacity(ncolors, "the element colouring")?;
    for &n in &count {
        colors.push(crate::alloc::vec_with_capacity(n, "the element colouring")?);
    }
    for (e, &c) in color_of.iter().enumerate() {
        colors[c as usize].push(e as u32);
    }
    Ok(colors)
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
