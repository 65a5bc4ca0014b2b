//! Would a smaller KKT system factorise faster? (issue "fast, reproducible solves", item 4.)
//!
//! Builds the NLP of a criterion at N intervals (Hermite–Simpson, the shipped standard model),
//! forms the structure of Ipopt's KKT matrix `[[H + Σ, Jᵀ], [J, −δ]]` (every diagonal entry
//! present) and counts the fill of its sparse LDLᵀ factor — nonzeros of L and the flops
//! Σ_j c_j² (c_j the nonzeros of column j) — with faer's symbolic Cholesky (simplicial, AMD
//! ordering). It does the same for the KKT systems the formulation would have after
//! eliminating variables by substitution, each paired with the row that defines it:
//!
//! - **joint moments τ**: the six rows `τ_j − Σ_m r_mj F_m − M_pass,j = 0` per point define τ,
//!   which then appears in the equations of motion through its definition;
//! - **midpoint excitations u_m**: the Hermite–Simpson rows `u(m) − (u(k) + u(k+1))/2 = 0`
//!   define every midpoint excitation from its two nodes;
//! - both.
//!
//! Substituting a variable c defined by row r (linear in c) gives every other row that uses c
//! the columns of r, and every Hessian entry of c the columns of r (a clique over r's columns
//! when c has any Hessian entry); the entries of r's own curvature are already in the
//! Hessian's pattern. This is the structure the eliminated formulation would have; its values
//! are not needed for the count. MUMPS orders with SCOTCH in the solves, not with AMD, so the
//! figures are a like-for-like comparison of the structures, not MUMPS's own flop counts.
//!
//! ```text
//! cargo bench --bench kkt_fill                      # ACT and ENERGY at N = 100
//! cargo bench --bench kkt_fill -- --nodes 50 --criteria TRACKING
//! ```

use faer::Side;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymbolicCholeskyRaw, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMat, Triplet};
use pedalopt::commands::load_system;
use pedalopt::criteria::CriterionConfig;
use pedalopt::nlp::CollocationNlp;
use pedalopt::ocp::{PedalingDae, rows};
use pedalopt::solve::{GuessSource, SolveSettings, build_nlp};
use pedalopt::solver::NlpProblem;
use pedalopt::transcription::Scheme;
use std::collections::BTreeSet;
use std::path::Path;

/// The NLP's structure: `n` variables, the Jacobian rows (column sets) and the Hessian's
/// lower-triangle entries.
#[derive(Clone)]
struct Structure {
    n: usize,
    rows: Vec<BTreeSet<usize>>,
    hessian: BTreeSet<(usize, usize)>,
    /// Eliminated variables (columns) and rows.
    gone_cols: BTreeSet<usize>,
    gone_rows: BTreeSet<usize>,
}

impl Structure {
    fn of(nlp: &CollocationNlp<PedalingDae>) -> Structure {
        let n = nlp.num_variables();
        let mut rows = vec![BTreeSet::new(); nlp.num_constraints()];
        for (r, c) in nlp.jacobian_structure() {
            rows[r].insert(c);
        }
        let hessian = nlp
            .hessian_structure()
            .expect("criterion with an exact Hessian")
            .into_iter()
            .map(|(r, c)| (r.max(c), r.min(c)))
            .collect();
        Structure {
            n,
            rows,
            hessian,
            gone_cols: BTreeSet::new(),
            gone_rows: BTreeSet::new(),
        }
    }

    /// Substitute variable `c` by its definition, row `r` (see the module docs).
    fn eliminate(&mut self, c: usize, r: usize) {
        assert!(
            self.rows[r].contains(&c),
            "row {r} does not define column {c}"
        );
        let others: Vec<usize> = self.rows[r].iter().copied().filter(|&j| j != c).collect();
        for (i, row) in self.rows.iter_mut().enumerate() {
            if i != r && row.remove(&c) {
                row.extend(others.iter().copied());
            }
        }
        let partners: Vec<usize> = self
            .hessian
            .iter()
            .filter_map(|&(a, b)| {
                if a == c {
                    Some(b)
                } else if b == c {
                    Some(a)
                } else {
                    None
                }
            })
            .collect();
        if !partners.is_empty() {
            self.hessian.retain(|&(a, b)| a != c && b != c);
            let mut touched: Vec<usize> = others.clone();
            touched.extend(partners.into_iter().filter(|&k| k != c));
            for &a in &touched {
                for &b in &others {
                    self.hessian.insert((a.max(b), a.min(b)));
                }
            }
        }
        self.rows[r].clear();
        self.gone_cols.insert(c);
        self.gone_rows.insert(r);
    }

    /// (order of the KKT matrix, nonzeros of its lower triangle, nonzeros of L and flops:
    /// the lowest and the median over [`PERMUTATIONS`] orderings).
    fn fill(&self) -> (usize, usize, [f64; 2], [f64; 2]) {
        let mut col_index = vec![usize::MAX; self.n];
        let mut k = 0;
        for (j, slot) in col_index.iter_mut().enumerate() {
            if !self.gone_cols.contains(&j) {
                *slot = k;
                k += 1;
            }
        }
        let n_primal = k;
        let mut entries = BTreeSet::new();
        for &(a, b) in &self.hessian {
            entries.insert((col_index[a], col_index[b]));
        }
        for j in 0..n_primal {
            entries.insert((j, j));
        }
        let mut row_index = n_primal;
        for (i, row) in self.rows.iter().enumerate() {
            if self.gone_rows.contains(&i) {
                continue;
            }
            for &c in row {
                entries.insert((row_index, col_index[c]));
            }
            entries.insert((row_index, row_index));
            row_index += 1;
        }
        let order = row_index;
        let mut nnz = Vec::new();
        let mut flops = Vec::new();
        for k in 0..PERMUTATIONS {
            // AMD breaks ties by the input order, and on these matrices its result moves by
            // tens of per cent with it: each ordering starts from a different symmetric
            // permutation of the matrix (the first: the NLP's own order), and the table gives
            // the lowest and the median.
            let perm = permutation(order, k as u64);
            let triplets: Vec<Triplet<usize, usize, f64>> = entries
                .iter()
                .map(|&(r, c)| {
                    let (a, b) = (perm[r], perm[c]);
                    Triplet::new(a.max(b), a.min(b), 1.0)
                })
                .collect();
            let lower = SparseColMat::<usize, f64>::try_new_from_triplets(order, order, &triplets)
                .expect("KKT structure");
            let symbolic = factorize_symbolic_cholesky(
                lower.symbolic(),
                Side::Lower,
                SymmetricOrdering::Amd,
                CholeskySymbolicParams {
                    supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL,
                    ..Default::default()
                },
            )
            .expect("symbolic factorisation");
            let f: f64 = match symbolic.raw() {
                SymbolicCholeskyRaw::Simplicial(s) => s
                    .col_ptr()
                    .windows(2)
                    .map(|w| ((w[1] - w[0]) as f64).powi(2))
                    .sum(),
                SymbolicCholeskyRaw::Supernodal(_) => unreachable!("forced simplicial"),
            };
            nnz.push(symbolic.len_val() as f64);
            flops.push(f);
        }
        (
            order,
            entries.len(),
            low_and_median(nnz),
            low_and_median(flops),
        )
    }
}

/// Orderings tried per structure (see [`Structure::fill`]).
const PERMUTATIONS: usize = 8;

/// A permutation of 0..n: the identity for `seed` 0, else a seeded Fisher–Yates shuffle
/// (64-bit LCG, Knuth's constants).
fn permutation(n: usize, seed: u64) -> Vec<usize> {
    let mut p: Vec<usize> = (0..n).collect();
    if seed == 0 {
        return p;
    }
    let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    for i in (1..n).rev() {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        let j = ((state >> 33) as usize) % (i + 1);
        p.swap(i, j);
    }
    p
}

fn low_and_median(mut v: Vec<f64>) -> [f64; 2] {
    v.sort_by(f64::total_cmp);
    [v[0], v[v.len() / 2]]
}

fn arg(name: &str) -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1).cloned())
}

fn main() {
    let nodes: usize = arg("--nodes").map_or(100, |v| v.parse().expect("--nodes N"));
    let criteria = arg("--criteria").unwrap_or_else(|| "ACT,ENERGY".to_string());
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/standard.toml");
    let sys = load_system(&model).expect("standard model");
    let reference =
        pedalopt::outputs::load_reference(None, sys.model.crank_length).expect("reference data");
    println!(
        "KKT fill of the pedaling NLP, Hermite–Simpson N = {nodes}, faer symbolic LDLᵀ with AMD \
         (simplicial); flops = Σ_j (nonzeros of column j of L)²"
    );
    println!(
        "(lowest / median over {PERMUTATIONS} AMD orderings of symmetric permutations of each matrix)"
    );
    println!(
        "{:<10} {:<22} {:>7} {:>9} {:>19} {:>15} {:>17}",
        "criterion", "formulation", "order", "nnz(KKT)", "nnz(L) [M]", "Gflop", "Gflop vs full"
    );
    for name in criteria.split(',') {
        let exponent = matches!(name, "ACT" | "STRESS").then_some(10.0);
        let settings = SolveSettings {
            criterion: CriterionConfig::preset(name, exponent).expect("criterion"),
            intervals: nodes,
            scheme: Scheme::HermiteSimpson,
            guess: GuessSource::Default,
            ipopt: pedalopt::commands::solve::default_ipopt(1e-8, 1),
            mesh_sequence: Vec::new(),
        };
        let (nlp, _) = build_nlp(&sys, &settings, &reference).expect("NLP");
        let t = &nlp.transcription;
        let layout = t.dae.layout;
        let full = Structure::of(&nlp);
        // τ: variable layout.tau + j at point p, defined by path row TORQUE + j at point p.
        let mut no_tau = full.clone();
        for p in 0..t.n_points {
            for j in 0..6 {
                no_tau.eliminate(
                    p * t.n_vars + layout.tau + j,
                    p * t.n_path + rows::TORQUE + j,
                );
            }
        }
        // Midpoint excitations: the rows whose columns are exactly {u(m), u(k), u(k+1)} of one
        // excitation (Hermite–Simpson's control interpolation rows).
        let is_excitation = |col: usize| {
            let local = col % t.n_vars;
            local >= layout.excitation && local < layout.excitation + layout.n_muscles
        };
        let mut midpoint_rows = Vec::new();
        for (r, row) in full.rows.iter().enumerate() {
            if row.len() == 3 && row.iter().all(|&c| is_excitation(c)) {
                let mid = row
                    .iter()
                    .copied()
                    .find(|&c| (c / t.n_vars) % 2 == 1)
                    .expect("a midpoint excitation in the interpolation row");
                midpoint_rows.push((mid, r));
            }
        }
        assert_eq!(
            midpoint_rows.len(),
            t.n_intervals * layout.n_muscles,
            "one interpolation row per interval and excitation"
        );
        let mut no_mid = full.clone();
        let mut no_both = no_tau.clone();
        for &(c, r) in &midpoint_rows {
            no_mid.eliminate(c, r);
            no_both.eliminate(c, r);
        }
        let base = full.fill();
        for (label, s) in [
            ("as solved", &full),
            ("without τ", &no_tau),
            ("without midpoint u", &no_mid),
            ("without τ and mid. u", &no_both),
        ] {
            let f = if label == "as solved" { base } else { s.fill() };
            println!(
                "{:<10} {:<22} {:>7} {:>9} {:>9.3} / {:>7.3} {:>6.3} / {:>6.3} {:>6.1} / {:>6.1} %",
                name,
                label,
                f.0,
                f.1,
                f.2[0] / 1e6,
                f.2[1] / 1e6,
                f.3[0] / 1e9,
                f.3[1] / 1e9,
                100.0 * f.3[0] / base.3[0],
                100.0 * f.3[1] / base.3[1]
            );
        }
    }
}
