//! Lamé parameters of an isotropic linear-elastic material.

/// Lamé parameters (Pa): shear modulus `mu` and first parameter `lambda`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lame {
    pub mu: f64,
    pub lambda: f64,
}

impl Lame {
    /// From Young's modulus E (Pa) and Poisson ratio nu (dimensionless, -1 < nu < 1/2):
    /// `mu = E / (2 (1 + nu))`, `lambda = E nu / ((1 + nu) (1 - 2 nu))`.
    ///
    /// Both denominators are written out with explicit parentheses: the reference code of the
    /// paper divided by `(1 + nu) * 1 - 2 nu` (a precedence slip); the tests pin the values.
    /// `nu = 1/2` gives `lambda = inf` (incompressible); the caller validates the range.
    pub fn from_young_poisson(youngs_modulus: f64, poisson_ratio: f64) -> Lame {
        let e = youngs_modulus;
        let nu = poisson_ratio;
        let mu = e / (2.0 * (1.0 + nu));
        let lambda = e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
        Lame { mu, lambda }
    }

    /// The inverse map: (Young's modulus, Poisson ratio).
    pub fn young_poisson(&self) -> (f64, f64) {
        let (mu, lambda) = (self.mu, self.lambda);
        let e = mu * (3.0 * lambda + 2.0 * mu) / (lambda + mu);
        let nu = lambda / (2.0 * (lambda + mu));
        (e, nu)
    }

    /// Bulk modulus `K = lambda + 2 mu / 3`.
    pub fn bulk_modulus(&self) -> f64 {
        self.lambda + 2.0 * self.mu / 3.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-14 * b.abs().max(1.0)
    }

    #[test]
    fn hand_computed_values() {
        // E = 1e6, nu = 0.4: mu = 1e6 / 2.8 = 357142.857..., lambda = 0.4e6 / (1.4 * 0.2) = 1428571.428...
        let l = Lame::from_young_poisson(1e6, 0.4);
        assert!(close(l.mu, 357_142.857_142_857_1), "{l:?}");
        assert!(close(l.lambda, 1_428_571.428_571_428_5), "{l:?}");
        // nu = 0: mu = E / 2, lambda = 0 exactly.
        let l = Lame::from_young_poisson(2.0e5, 0.0);
        assert_eq!(l.mu, 1.0e5);
        assert_eq!(l.lambda, 0.0);
        // nu = 0.25: mu = E / 2.5, lambda = 0.25 E / (1.25 * 0.5) = 0.4 E (= mu: the "Poisson solid").
        let l = Lame::from_young_poisson(1.0, 0.25);
        assert!(close(l.mu, 0.4) && close(l.lambda, 0.4), "{l:?}");
        // nu = 0.3, E = 210e9 (steel): mu = 80.769e9, lambda = 121.154e9.
        let l = Lame::from_young_poisson(210e9, 0.3);
        assert!(close(l.mu, 210e9 / 2.6), "{l:?}");
        assert!(close(l.lambda, 63e9 / 0.52), "{l:?}");
        // nu = -0.5 (auxetic): mu = E, lambda = -0.5 E / (0.5 * 2) = -0.5 E.
        let l = Lame::from_young_poisson(3.0, -0.5);
        assert!(close(l.mu, 3.0) && close(l.lambda, -1.5), "{l:?}");
    }

    #[test]
    fn precedence_bug_would_be_caught() {
        // The buggy denominator (1 + nu) * 1 - 2 nu = 1 - nu differs from (1 + nu)(1 - 2 nu) for nu != 0.
        let nu: f64 = 0.4;
        let buggy = 1e6 * nu / ((1.0 + nu) * 1.0 - 2.0 * nu);
        let l = Lame::from_young_poisson(1e6, nu);
        assert!((l.lambda - buggy).abs() > 0.5 * l.lambda);
    }

    #[test]
    fn round_trip() {
        for &(e, nu) in &[(1e6, 0.4), (5e4, 0.0), (1.0, 0.49), (7e9, -0.3)] {
            let (e2, nu2) = Lame::from_young_poisson(e, nu).young_poisson();
            assert!((e2 - e).abs() <= 1e-12 * e && (nu2 - nu).abs() <= 1e-12, "{e} {nu}");
        }
    }
}
