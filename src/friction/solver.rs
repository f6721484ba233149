//! The Gauss–Seidel projections and the staggered loop over a compact, colour-ordered copy
//! of the Delassus operator.

use rayon::prelude::*;

use super::delassus::Delassus;
use super::local::{disc_minimiser, half_line_minimiser, polygon_minimiser, Polygon, Sym2};
use super::{ConeKind, FrictionResult, FrictionSettings};
use crate::error::{Error, Result};
use crate::math::Mat3;

/// Contacts of one colour are updated in parallel only when there are at least this many
/// (below it a rayon task costs more than the work). The result does not depend on it.
const PARALLEL_MIN: usize = 512;

/// A friction problem `(W, b, mu)` prepared for repeated solves: the Delassus operator is
/// copied once into a compact block-row form, reordered so that contacts of one colour of
/// a greedy graph colouring of its block pattern are contiguous. Build it once per
/// contact set and call [`FrictionProblem::solve_tangential`] or
/// [`FrictionProblem::solve_staggered`] as often as needed (e.g. per friction iteration).
#[derive(Clone, Debug)]
pub struct FrictionProblem {
    m: usize,
    /// Solver order -> caller's contact index.
    perm: Vec<u32>,
    /// Contacts `colour_ptr[k]..colour_ptr[k + 1]` (solver order) have colour `k`.
    colour_ptr: Vec<usize>,
    /// Off-diagonal blocks of each row (solver order), split by parts.
    row_ptr: Vec<usize>,
    cols: Vec<u32>,
    /// `W_{T_i T_j}`, row-major `[t1t1, t1t2, t2t1, t2t2]`.
    tt: Vec<[f64; 4]>,
    /// `W_{T_i N_j}`.
    tn: Vec<[f64; 2]>,
    /// `W_{N_i T_j}`.
    nt: Vec<[f64; 2]>,
    /// `W_{N_i N_j}`.
    nn: Vec<f64>,
    /// Diagonal blocks, symmetrised: `W_{T_i T_i}`, `W_{T_i N_i} = W_{N_i T_i}^T`, `W_{N_i N_i}`.
    d_tt: Vec<Sym2>,
    d_tn: Vec<[f64; 2]>,
    d_nn: Vec<f64>,
    /// Proximal weight of the block updates (1e-12 of the mean diagonal): keeps every
    /// local problem strictly convex, and does not move the fixed point.
    eps: f64,
    b_n: Vec<f64>,
    b_t: Vec<[f64; 2]>,
    mu: Vec<f64>,
}

#[derive(Clone, Copy)]
enum Cone<'a> {
    Disc,
    Polygon(&'a Polygon),
}

impl Cone<'_> {
    #[inline]
    fn minimise(&self, a: &Sym2, c: [f64; 2], radius: f64) -> [f64; 2] {
        match self {
            Cone::Disc => disc_minimiser(a, c, radius),
            Cone::Polygon(p) => polygon_minimiser(a, c, radius, p),
        }
    }
    /// Euclidean projection onto the cone's section of circumradius `radius`.
    #[inline]
    fn project(&self, y: [f64; 2], radius: f64) -> [f64; 2] {
        match self {
            // closed form: scale radially onto the disc
            Cone::Disc => {
                let n = (y[0] * y[0] + y[1] * y[1]).sqrt();
                if n <= radius {
                    y
                } else {
                    let s = radius.max(0.0) / n;
                    [y[0] * s, y[1] * s]
                }
            }
            Cone::Polygon(_) => self.minimise(&Sym2 { a: 1.0, b: 0.0, c: 1.0 }, [-y[0], -y[1]], radius),
        }
    }
}

/// Sweep statistics of one projection.
struct Sweeps {
    count: usize,
    converged: bool,
    change: f64,
}

impl FrictionProblem {
    /// Prepares `(W, b, mu)`: `b` has length `3m` (per contact normal, t1, t2: the relative
    /// velocity with zero contact impulse), `mu` length `m` (>= 0).
    pub fn new<D: Delassus + ?Sized>(w: &D, b: &[f64], mu: &[f64]) -> Result<FrictionProblem> {
        let m = w.contact_count();
        if b.len() != 3 * m {
            return Err(Error::invalid_argument(format!("friction: b has length {}, expected 3 x {m}", b.len())));
        }
        if mu.len() != m {
            return Err(Error::invalid_argument(format!("friction: mu has length {}, expected {m}", mu.len())));
        }
        if let Some(i) = b.iter().position(|x| !x.is_finite()) {
            return Err(Error::invalid_argument(format!("friction: b[{i}] = {} is not finite", b[i])));
        }
        if let Some(i) = mu.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
            return Err(Error::invalid_argument(format!("friction: mu[{i}] = {} must be finite and >= 0", mu[i])));
        }
        // Pass 1: the block pattern (column indices only), checked for range and repeats.
        let mut pptr = Vec::with_capacity(m + 1);
        pptr.push(0usize);
        let mut pcols: Vec<u32> = Vec::new();
        let mut bad: Option<String> = None;
        let mut mark = vec![usize::MAX; m];
        for i in 0..m {
            w.row_blocks(i, &mut |j, _| {
                if j >= m {
                    bad.get_or_insert_with(|| format!("friction: W row {i} has a block in column {j} >= {m}"));
                } else if mark[j] == i {
                    bad.get_or_insert_with(|| format!("friction: W row {i} repeats column {j}"));
                } else {
                    mark[j] = i;
                    pcols.push(j as u32);
                }
            });
            pptr.push(pcols.len());
        }
        if let Some(msg) = bad {
            return Err(Error::invalid_argument(msg));
        }
        // Greedy colouring in the caller's order: no two coupled contacts share a colour.
        let mut colour = vec![u32::MAX; m];
        let mut seen = Vec::<usize>::new(); // seen[c] == i + 1: colour c is taken by a neighbour of i
        for i in 0..m {
            for &j in &pcols[pptr[i]..pptr[i + 1]] {
                let cj = colour[j as usize];
                if cj != u32::MAX {
                    seen[cj as usize] = i + 1;
                }
            }
            let c = (0..seen.len()).find(|&c| seen[c] != i + 1).unwrap_or_else(|| {
                seen.push(0);
                seen.len() - 1
            });
            colour[i] = c as u32;
        }
        let colours = seen.len();
        let mut perm: Vec<u32> = (0..m as u32).collect();
        perm.sort_by_key(|&i| (colour[i as usize], i));
        let mut inv = vec![0u32; m];
        for (k, &i) in perm.iter().enumerate() {
            inv[i as usize] = k as u32;
        }
        let mut colour_ptr = vec![0usize; colours + 1];
        for &c in &colour {
            colour_ptr[c as usize + 1] += 1;
        }
        for k in 0..colours {
            colour_ptr[k + 1] += colour_ptr[k];
        }
        // Compact rows in solver order (blocks in the caller's column order within a row).
        let nnz = pcols.len();
        let mut row_ptr = Vec::with_capacity(m + 1);
        row_ptr.push(0);
        let mut cols = Vec::with_capacity(nnz);
        let (mut tt, mut tn, mut nt, mut nn) =
            (Vec::with_capacity(nnz), Vec::with_capacity(nnz), Vec::with_capacity(nnz), Vec::with_capacity(nnz));
        let (mut d_tt, mut d_tn, mut d_nn) = (Vec::with_capacity(m), Vec::with_capacity(m), Vec::with_capacity(m));
        let mut trace_sum = 0.0;
        for &orig in &perm {
            let i = orig as usize;
            let mut diag = Mat3::zeros();
            let mut finite = true;
            let mut count = 0usize;
            // Pass 2: the values, straight into the compact rows.
            w.row_blocks(i, &mut |j, blk| {
                finite &= blk.iter().all(|x| x.is_finite());
                count += 1;
                if j == i {
                    diag = *blk;
                    return;
                }
                cols.push(inv[j]);
                tt.push([blk[(1, 1)], blk[(1, 2)], blk[(2, 1)], blk[(2, 2)]]);
                tn.push([blk[(1, 0)], blk[(2, 0)]]);
                nt.push([blk[(0, 1)], blk[(0, 2)]]);
                nn.push(blk[(0, 0)]);
            });
            if !finite {
                return Err(Error::invalid_argument(format!("friction: W row {i} is not finite")));
            }
            if count != pptr[i + 1] - pptr[i] {
                return Err(Error::invalid_argument(format!("friction: W row {i} changed between two reads")));
            }
            row_ptr.push(cols.len());
            // Symmetrised diagonal block parts.
            d_tt.push(Sym2 { a: diag[(1, 1)], b: 0.5 * (diag[(1, 2)] + diag[(2, 1)]), c: diag[(2, 2)] });
            d_tn.push([0.5 * (diag[(1, 0)] + diag[(0, 1)]), 0.5 * (diag[(2, 0)] + diag[(0, 2)])]);
            d_nn.push(diag[(0, 0)]);
            trace_sum += diag.trace();
        }
        let eps = if m > 0 { 1e-12 * trace_sum / (3 * m) as f64 } else { 0.0 };
        let eps = if eps.is_finite() && eps > 0.0 { eps } else { 0.0 };
        let b_n = perm.iter().map(|&i| b[3 * i as usize]).collect();
        let b_t = perm.iter().map(|&i| [b[3 * i as usize + 1], b[3 * i as usize + 2]]).collect();
        let mu = perm.iter().map(|&i| mu[i as usize]).collect();
        Ok(FrictionProblem { m, perm, colour_ptr, row_ptr, cols, tt, tn, nt, nn, d_tt, d_tn, d_nn, eps, b_n, b_t, mu })
    }

    /// The number of contacts.
    pub fn contact_count(&self) -> usize {
        self.m
    }

    /// The number of colours of the contact coupling graph (Gauss–Seidel phases per sweep).
    pub fn colour_count(&self) -> usize {
        self.colour_ptr.len() - 1
    }

    /// Tangential projection for fixed normal impulses: `r` (length `3m`, per contact
    /// `(r_N, r_T1, r_T2)`) gives the normal impulses (negative ones count as 0) and the
    /// initial tangential guess (a warm start; it is first scaled into the cone). Returns
    /// the impulses with the same normal parts and the friction impulses.
    pub fn solve_tangential(&self, r: &[f64], settings: &FrictionSettings) -> Result<FrictionResult> {
        let poly = self.check(r, settings)?;
        let cone = match &poly {
            Some(p) => Cone::Polygon(p),
            None => Cone::Disc,
        };
        let (rn, mut rt) = self.gather(r, cone);
        let s = self.tangential_sweeps(&rn, &mut rt, cone, settings.max_sweeps, settings.sweep_tolerance);
        let residual = self.residual(&rn, &rt, cone, false);
        Ok(FrictionResult {
            impulses: self.scatter(&rn, &rt),
            iterations: 1,
            sweeps: s.count,
            converged: s.converged,
            change: s.change,
            residual,
        })
    }

    /// Staggered projections (Kaufman et al. 2008) from `r` (length `3m`): alternately the
    /// tangential projection for the current normal impulses and the normal projection
    /// `min 1/2 r_N^T W_NN r_N + r_N^T (b_N + W_NT r_T)`, `r_N >= 0`, for the current friction,
    /// until the W-norm of the change of `r` over one round is at most
    /// `settings.tolerance` times the W-norm of `r`. A last tangential projection makes the
    /// result lie in the cone of its own normal impulses.
    pub fn solve_staggered(&self, r: &[f64], settings: &FrictionSettings) -> Result<FrictionResult> {
        let poly = self.check(r, settings)?;
        let cone = match &poly {
            Some(p) => Cone::Polygon(p),
            None => Cone::Disc,
        };
        let (mut rn, mut rt) = self.gather(r, cone);
        let mut sweeps = 0;
        let mut iterations = 0;
        let mut converged = false;
        let mut change = f64::INFINITY;
        let mut inner_ok = true;
        while iterations < settings.max_iterations {
            iterations += 1;
            let (rn0, rt0) = (rn.clone(), rt.clone());
            // Inexact early projections: a tenth of the last round's change is enough
            // while the rounds still move (never looser than 1e-2, never tighter than asked).
            let inner = settings.sweep_tolerance.max((0.1 * change).min(1e-2));
            let s = self.tangential_sweeps(&rn, &mut rt, cone, settings.max_sweeps, inner);
            sweeps += s.count;
            let s2 = self.normal_sweeps(&mut rn, &rt, settings.max_sweeps, inner);
            sweeps += s2.count;
            inner_ok = s.converged && s2.converged;
            change = self.relative_w_change(&rn0, &rt0, &rn, &rt);
            if change <= settings.tolerance && inner <= settings.sweep_tolerance.max(0.1 * settings.tolerance) {
                converged = inner_ok;
                break;
            }
        }
        let s = self.tangential_sweeps(&rn, &mut rt, cone, settings.max_sweeps, settings.sweep_tolerance);
        sweeps += s.count;
        let residual = self.residual(&rn, &rt, cone, true);
        Ok(FrictionResult {
            impulses: self.scatter(&rn, &rt),
            iterations,
            sweeps,
            converged: converged && inner_ok && s.converged,
            change,
            residual,
        })
    }

    fn check(&self, r: &[f64], s: &FrictionSettings) -> Result<Option<Polygon>> {
        if r.len() != 3 * self.m {
            return Err(Error::invalid_argument(format!(
                "friction: r has length {}, expected 3 x {}",
                r.len(),
                self.m
            )));
        }
        if let Some(i) = r.iter().position(|x| !x.is_finite()) {
            return Err(Error::invalid_argument(format!("friction: r[{i}] = {} is not finite", r[i])));
        }
        if !(s.tolerance >= 0.0 && s.sweep_tolerance >= 0.0) || s.max_sweeps == 0 {
            return Err(Error::invalid_argument("friction: tolerances must be >= 0 and max_sweeps >= 1"));
        }
        match s.cone {
            ConeKind::Polar => Ok(None),
            ConeKind::Pyramid(k) if k >= 3 => Ok(Some(Polygon::new(k))),
            ConeKind::Pyramid(k) => {
                Err(Error::invalid_argument(format!("friction: a pyramid needs >= 3 sides, got {k}")))
            }
        }
    }

    /// Caller's `r` into solver order; normal impulses clamped to >= 0, friction into the cone.
    fn gather(&self, r: &[f64], cone: Cone) -> (Vec<f64>, Vec<[f64; 2]>) {
        let rn: Vec<f64> = self.perm.iter().map(|&i| r[3 * i as usize].max(0.0)).collect();
        let rt = self
            .perm
            .iter()
            .zip(&rn)
            .zip(&self.mu)
            .map(|((&i, &n), &mu)| {
                let i = i as usize;
                // the warm start, projected into the cone (a disc keeps its direction)
                cone.project([r[3 * i + 1], r[3 * i + 2]], mu * n)
            })
            .collect();
        (rn, rt)
    }

    fn scatter(&self, rn: &[f64], rt: &[[f64; 2]]) -> Vec<f64> {
        let mut out = vec![0.0; 3 * self.m];
        for (k, &i) in self.perm.iter().enumerate() {
            let i = i as usize;
            out[3 * i] = rn[k];
            out[3 * i + 1] = rt[k][0];
            out[3 * i + 2] = rt[k][1];
        }
        out
    }

    /// Runs `f(i)` for the contacts `s..e` (one colour) into `out`, in parallel when large.
    #[inline]
    fn map_colour<T: Send>(s: usize, e: usize, out: &mut Vec<T>, f: impl Fn(usize) -> T + Sync + Send) {
        if e - s >= PARALLEL_MIN && !crate::parallel::inline() {
            // A few pieces per thread: each piece is cheap, and waking threads is not.
            let piece = ((e - s) / (4 * rayon::current_num_threads())).max(PARALLEL_MIN / 2);
            (s..e).into_par_iter().with_min_len(piece).map(f).collect_into_vec(out);
        } else {
            out.clear();
            out.extend((s..e).map(f));
        }
    }

    /// Block Gauss–Seidel sweeps of the tangential projection, colour by colour.
    fn tangential_sweeps(&self, rn: &[f64], rt: &mut [[f64; 2]], cone: Cone, max_sweeps: usize, tol: f64) -> Sweeps {
        let m = self.m;
        // Fixed part of the linear term: b_T + W_TN r_N.
        let mut c_fixed = Vec::with_capacity(m);
        Self::map_colour(0, m, &mut c_fixed, |i| {
            let mut c = self.b_t[i];
            c[0] += self.d_tn[i][0] * rn[i];
            c[1] += self.d_tn[i][1] * rn[i];
            for k in self.row_ptr[i]..self.row_ptr[i + 1] {
                let x = rn[self.cols[k] as usize];
                c[0] += self.tn[k][0] * x;
                c[1] += self.tn[k][1] * x;
            }
            c
        });
        let radius: Vec<f64> = rn.iter().zip(&self.mu).map(|(n, mu)| mu * n).collect();
        let eps = self.eps;
        let mut upd: Vec<[f64; 2]> = Vec::new();
        let mut last = Sweeps { count: 0, converged: false, change: f64::INFINITY };
        for sweep in 1..=max_sweeps {
            let mut ch = 0.0;
            let mut nr = 0.0;
            for col in 0..self.colour_count() {
                let (s, e) = (self.colour_ptr[col], self.colour_ptr[col + 1]);
                {
                    let rt_ro: &[[f64; 2]] = rt;
                    Self::map_colour(s, e, &mut upd, |i| {
                        let mut c = c_fixed[i];
                        for k in self.row_ptr[i]..self.row_ptr[i + 1] {
                            let x = rt_ro[self.cols[k] as usize];
                            let t = &self.tt[k];
                            c[0] += t[0] * x[0] + t[1] * x[1];
                            c[1] += t[2] * x[0] + t[3] * x[1];
                        }
                        let xi = rt_ro[i];
                        c[0] -= eps * xi[0];
                        c[1] -= eps * xi[1];
                        cone.minimise(&self.d_tt[i].shifted(eps), c, radius[i])
                    });
                }
                for (o, i) in (s..e).enumerate() {
                    let x = upd[o];
                    let d = [x[0] - rt[i][0], x[1] - rt[i][1]];
                    let a = &self.d_tt[i];
                    ch += a.quad(d, d);
                    nr += a.quad(x, x);
                    rt[i] = x;
                }
            }
            last = Sweeps { count: sweep, converged: false, change: relative(ch, nr) };
            if ch <= tol * tol * nr {
                last.converged = true;
                break;
            }
        }
        last
    }

    /// Projected Gauss–Seidel sweeps of the normal projection, colour by colour.
    fn normal_sweeps(&self, rn: &mut [f64], rt: &[[f64; 2]], max_sweeps: usize, tol: f64) -> Sweeps {
        let m = self.m;
        let mut c_fixed = Vec::with_capacity(m);
        Self::map_colour(0, m, &mut c_fixed, |i| {
            let mut c = self.b_n[i] + self.d_tn[i][0] * rt[i][0] + self.d_tn[i][1] * rt[i][1];
            for k in self.row_ptr[i]..self.row_ptr[i + 1] {
                let x = rt[self.cols[k] as usize];
                c += self.nt[k][0] * x[0] + self.nt[k][1] * x[1];
            }
            c
        });
        let eps = self.eps;
        let mut upd: Vec<f64> = Vec::new();
        let mut last = Sweeps { count: 0, converged: false, change: f64::INFINITY };
        for sweep in 1..=max_sweeps {
            let mut ch = 0.0;
            let mut nr = 0.0;
            for col in 0..self.colour_count() {
                let (s, e) = (self.colour_ptr[col], self.colour_ptr[col + 1]);
                {
                    let rn_ro: &[f64] = rn;
                    Self::map_colour(s, e, &mut upd, |i| {
                        let mut c = c_fixed[i];
                        for k in self.row_ptr[i]..self.row_ptr[i + 1] {
                            c += self.nn[k] * rn_ro[self.cols[k] as usize];
                        }
                        c -= eps * rn_ro[i];
                        half_line_minimiser(self.d_nn[i] + eps, c).unwrap_or(rn_ro[i])
                    });
                }
                for (o, i) in (s..e).enumerate() {
                    let d = upd[o] - rn[i];
                    ch += self.d_nn[i] * d * d;
                    nr += self.d_nn[i] * upd[o] * upd[o];
                    rn[i] = upd[o];
                }
            }
            last = Sweeps { count: sweep, converged: false, change: relative(ch, nr) };
            if ch <= tol * tol * nr {
                last.converged = true;
                break;
            }
        }
        last
    }

    /// `v = W r + b` per contact (solver order).
    fn velocity(&self, rn: &[f64], rt: &[[f64; 2]], with_b: bool) -> Vec<[f64; 3]> {
        let mut v = Vec::with_capacity(self.m);
        Self::map_colour(0, self.m, &mut v, |i| {
            let (n, t) = (rn[i], rt[i]);
            let a = &self.d_tt[i];
            let mut o = [
                self.d_nn[i] * n + self.d_tn[i][0] * t[0] + self.d_tn[i][1] * t[1],
                self.d_tn[i][0] * n + a.a * t[0] + a.b * t[1],
                self.d_tn[i][1] * n + a.b * t[0] + a.c * t[1],
            ];
            for k in self.row_ptr[i]..self.row_ptr[i + 1] {
                let j = self.cols[k] as usize;
                let (n, t) = (rn[j], rt[j]);
                let (tt, tn, nt) = (&self.tt[k], &self.tn[k], &self.nt[k]);
                o[0] += self.nn[k] * n + nt[0] * t[0] + nt[1] * t[1];
                o[1] += tn[0] * n + tt[0] * t[0] + tt[1] * t[1];
                o[2] += tn[1] * n + tt[2] * t[0] + tt[3] * t[1];
            }
            if with_b {
                o[0] += self.b_n[i];
                o[1] += self.b_t[i][0];
                o[2] += self.b_t[i][1];
            }
            o
        });
        v
    }

    /// `|r - r0|_W / |r|_W`, summed in a fixed order.
    fn relative_w_change(&self, rn0: &[f64], rt0: &[[f64; 2]], rn: &[f64], rt: &[[f64; 2]]) -> f64 {
        let dn: Vec<f64> = rn.iter().zip(rn0).map(|(a, b)| a - b).collect();
        let dt: Vec<[f64; 2]> = rt.iter().zip(rt0).map(|(a, b)| [a[0] - b[0], a[1] - b[1]]).collect();
        let wd = self.velocity(&dn, &dt, false);
        let wr = self.velocity(rn, rt, false);
        let mut ch = 0.0;
        let mut nr = 0.0;
        for i in 0..self.m {
            ch += dn[i] * wd[i][0] + dt[i][0] * wd[i][1] + dt[i][1] * wd[i][2];
            nr += rn[i] * wr[i][0] + rt[i][0] * wr[i][1] + rt[i][1] * wr[i][2];
        }
        relative(ch.max(0.0), nr.max(0.0))
    }

    /// Relative natural residual of the Cartesian KKT conditions: per contact
    /// `|r_T - P(r_T - v_T / L)|` (`L` the largest eigenvalue of `W_TT,ii`, `P` the projection
    /// on the cone section) and, when `normal`, `|r_N - max(0, r_N - v_N / W_NN,ii)|`; the
    /// largest over contacts divided by the largest `|r_i|`.
    fn residual(&self, rn: &[f64], rt: &[[f64; 2]], cone: Cone, normal: bool) -> f64 {
        let v = self.velocity(rn, rt, true);
        let mut e_max = 0.0f64;
        let mut r_max = 0.0f64;
        for i in 0..self.m {
            let l = self.d_tt[i].max_eig() + self.eps;
            let mut e2 = 0.0;
            if l > 0.0 {
                let y = [rt[i][0] - v[i][1] / l, rt[i][1] - v[i][2] / l];
                let p = cone.project(y, self.mu[i] * rn[i]);
                e2 += (rt[i][0] - p[0]).powi(2) + (rt[i][1] - p[1]).powi(2);
            }
            if normal && self.d_nn[i] > 0.0 {
                let p = (rn[i] - v[i][0] / self.d_nn[i]).max(0.0);
                e2 += (rn[i] - p).powi(2);
            }
            e_max = e_max.max(e2.sqrt());
            r_max = r_max.max((rn[i] * rn[i] + rt[i][0] * rt[i][0] + rt[i][1] * rt[i][1]).sqrt());
        }
        if e_max == 0.0 {
            0.0
        } else {
            e_max / r_max.max(f64::MIN_POSITIVE)
        }
    }
}

#[inline]
fn relative(change2: f64, norm2: f64) -> f64 {
    if change2 == 0.0 {
        0.0
    } else {
        (change2 / norm2).sqrt()
    }
}
