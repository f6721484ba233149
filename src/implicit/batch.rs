//! Batch queries of a surface: one query function applied to many points, in parallel on a
//! world's rayon pool (sequentially off one: never on rayon's global pool). Each result is
//! computed by the single-point function, so the output is bitwise the same for any number
//! of threads.

use rayon::prelude::*;

use crate::math::Vec3;

/// Points per parallel task: below this a batch is not worth splitting.
pub(crate) const BATCH_MIN_LEN: usize = 256;

/// `out_phi[i] = value(qs[i])`, or with `out_grad`, `(out_phi[i], out_grad[i]) =
/// value_gradient(qs[i])`. Panics when the slice lengths differ (`what` names the caller).
pub(crate) fn query_many(
    what: &str,
    qs: &[Vec3],
    out_phi: &mut [f64],
    out_grad: Option<&mut [Vec3]>,
    value: impl Fn(&Vec3) -> f64 + Sync,
    value_gradient: impl Fn(&Vec3) -> (f64, Vec3) + Sync,
) {
    assert_eq!(qs.len(), out_phi.len(), "{what}: out_phi length");
    let inline = crate::parallel::inline();
    match out_grad {
        Some(out_grad) => {
            assert_eq!(qs.len(), out_grad.len(), "{what}: out_grad length");
            let one = |((q, p), g): ((&Vec3, &mut f64), &mut Vec3)| (*p, *g) = value_gradient(q);
            if inline {
                qs.iter().zip(out_phi.iter_mut()).zip(out_grad.iter_mut()).for_each(one);
            } else {
                qs.par_iter()
                    .zip(out_phi.par_iter_mut())
                    .zip(out_grad.par_iter_mut())
                    .with_min_len(BATCH_MIN_LEN)
                    .for_each(one);
            }
        }
        None => {
            let one = |(q, p): (&Vec3, &mut f64)| *p = value(q);
            if inline {
                qs.iter().zip(out_phi.iter_mut()).for_each(one);
            } else {
                qs.par_iter().zip(out_phi.par_iter_mut()).with_min_len(BATCH_MIN_LEN).for_each(one);
            }
        }
    }
}
