//! Floquet multipliers of a monodromy matrix, with the trivial multiplier of an
//! autonomous flow's period map identified by the flow direction and excluded.

use nalgebra::{Complex, DMatrix, DVector};

/// The eigenvalues of a monodromy matrix and what they say about stability.
#[derive(Clone, Debug, PartialEq)]
pub struct Multipliers {
    /// All eigenvalues of the monodromy matrix, sorted by decreasing modulus.
    pub all: Vec<Complex<f64>>,
    /// The nontrivial ones (all of them, unless a trivial one was identified), sorted by
    /// decreasing modulus.
    pub nontrivial: Vec<Complex<f64>>,
    /// The trivial multiplier (the eigenvalue along the flow direction, ideally 1) of an
    /// autonomous flow's period map; `None` for return maps and non-autonomous flows.
    pub trivial: Option<f64>,
    /// `|M f - f| / |f|` for the flow direction `f` (how well `f` is an eigenvector with
    /// eigenvalue 1: the finite differences' accuracy), when a trivial one was sought.
    pub trivial_defect: Option<f64>,
    /// Largest nontrivial `|mu|`.
    pub max_modulus: f64,
    /// Every nontrivial `|mu| < 1`.
    pub stable: bool,
}

fn sorted(mut v: Vec<Complex<f64>>) -> Vec<Complex<f64>> {
    v.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
    v
}

/// Multipliers of `mono`. With `flow_dir` (the vector field at the orbit's start, for an
/// autonomous flow's period map), the matrix is written in an orthonormal basis whose
/// first vector is `f/|f|`: there its first column is `(1, 0, ..., 0)` exactly when
/// `M f = f`, so the nontrivial multipliers are the eigenvalues of the trailing
/// `(n-1) x (n-1)` block, and the trivial one is its `(0, 0)` entry.
pub fn multipliers(mono: &DMatrix<f64>, flow_dir: Option<&[f64]>) -> Multipliers {
    let n = mono.nrows();
    let all = sorted(eigenvalues(mono));
    let (nontrivial, trivial, trivial_defect) = match flow_dir {
        Some(f) if n >= 1 && f.iter().any(|v| *v != 0.0) => {
            let fv = DVector::from_column_slice(f);
            let defect = (mono * &fv - &fv).norm() / fv.norm();
            let q = orthonormal_with_first(&fv);
            let b = q.transpose() * mono * &q;
            let block = b.view((1, 1), (n - 1, n - 1)).into_owned();
            (sorted(eigenvalues(&block)), Some(b[(0, 0)]), Some(defect))
        }
        _ => (all.clone(), None, None),
    };
    let max_modulus = nontrivial.iter().map(|z| z.norm()).fold(0.0, f64::max);
    Multipliers {
        stable: max_modulus < 1.0,
        all,
        nontrivial,
        trivial,
        trivial_defect,
        max_modulus,
    }
}

/// Eigenvalues (complex) of a square matrix; closed form for 1x1 and 2x2, nalgebra's
/// Schur decomposition above.
pub fn eigenvalues(m: &DMatrix<f64>) -> Vec<Complex<f64>> {
    match m.nrows() {
        0 => Vec::new(),
        1 => vec![Complex::new(m[(0, 0)], 0.0)],
        2 => {
            let (a, b, c, d) = (m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]);
            let tr = 0.5 * (a + d);
            let disc = 0.25 * (a - d) * (a - d) + b * c;
            if disc >= 0.0 {
                let s = disc.sqrt();
                vec![Complex::new(tr + s, 0.0), Complex::new(tr - s, 0.0)]
            } else {
                let s = (-disc).sqrt();
                vec![Complex::new(tr, s), Complex::new(tr, -s)]
            }
        }
        _ => m.clone().complex_eigenvalues().iter().copied().collect(),
    }
}

/// An orthonormal basis (columns) whose first vector is `v / |v|` (Gram-Schmidt over the
/// unit vectors).
fn orthonormal_with_first(v: &DVector<f64>) -> DMatrix<f64> {
    let n = v.len();
    let mut cols = vec![v.normalize()];
    for j in 0..n {
        if cols.len() == n {
            break;
        }
        let mut e = DVector::zeros(n);
        e[j] = 1.0;
        for _ in 0..2 {
            for c in &cols {
                let p = c.dot(&e);
                e -= c * p;
            }
        }
        let len = e.norm();
        if len > 1e-6 {
            cols.push(e / len);
        }
    }
    DMatrix::from_columns(&cols)
}
