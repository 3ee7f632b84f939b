//! A linear operator made of independent block-tridiagonal chains, and the
//! O(n) factorisation of I − c·L it needs for implicit stages.
//!
//! A chain couples a few components of each station of a 1-D grid to those of
//! its two neighbouring stations: block k holds `b` state components (their
//! indices in `index`), and row block k of L is
//! `lower[k]·y[k−1] + diag[k]·y[k] + upper[k]·y[k+1]`. Components that no
//! chain holds have zero rows and columns in L (they are purely explicit).
//! An index of [`ABSENT`] marks a slot that is not a state component (e.g. the
//! element part of the last station); its rows and columns must be zero.
//!
//! A per-step diagonal on the last block of a chain (the *tail*) can be added
//! to L cheaply: the block Thomas sweep meets that block last, so only its
//! LU is redone ([`ChainOperator::set_tail`], [`ChainOperator::refresh_tail`]).
//! It holds stiff terms at a chain's end that change during a run, such as
//! the bit's regularised torque law.
//!
//! The factorisation is block LU without pivoting between blocks (block
//! Thomas algorithm); each diagonal block is inverted explicitly (LU with
//! partial pivoting), so that a solve is only small fixed-size matrix–vector
//! products (blocks of 1 to 4 components, monomorphised), and the
//! structural zeros of the off-diagonal blocks are not stored ([`Coupling`]).
//! Products and solves sweep along the stations once, advancing every chain
//! at each station, on one thread: measured on the Table 2 string this is as
//! fast as solving the chains on separate threads (the work is bound by
//! memory traffic, and the chains' components share cache lines), and
//! simpler. Factorisations run the chains in parallel.
//! That is stable here because I − cL, c > 0, has a positive-definite
//! symmetric part in the energy norm of a damped, conservative L.

use rayon::prelude::*;

/// Slot of a chain block that is not a state component.
pub const ABSENT: usize = usize::MAX;

/// One block-tridiagonal chain; blocks are row-major b×b.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// Components per block.
    pub b: usize,
    /// State index of each slot, `n_blocks · b` entries (or [`ABSENT`]).
    pub index: Vec<usize>,
    pub lower: Vec<f64>,
    pub diag: Vec<f64>,
    pub upper: Vec<f64>,
}

impl Chain {
    /// A chain of `n_blocks` zero blocks of size `b` over the given indices.
    pub fn zeros(b: usize, index: Vec<usize>) -> Chain {
        let n = index.len() / b;
        assert_eq!(n * b, index.len(), "one index per slot");
        let z = vec![0.0; n * b * b];
        Chain { b, index, lower: z.clone(), diag: z.clone(), upper: z }
    }
    pub fn n_blocks(&self) -> usize {
        self.index.len() / self.b
    }
    /// Entry (r, c) of block k, mutable: `part` 0 lower, 1 diagonal, 2 upper.
    pub fn entry(&mut self, part: usize, k: usize, r: usize, c: usize) -> &mut f64 {
        let at = (k * self.b + r) * self.b + c;
        match part {
            0 => &mut self.lower[at],
            1 => &mut self.diag[at],
            _ => &mut self.upper[at],
        }
    }
}

/// L as a set of independent chains over disjoint state components.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainOperator {
    pub dim: usize,
    pub chains: Vec<Chain>,
    /// The state indices the operator acts on: all of them, or a window's
    /// ([`ChainOperator::window`]); `apply` zeroes only these.
    pub span: std::ops::Range<usize>,
    /// Extra diagonal of each chain's last block (b entries per chain).
    tails: Vec<Vec<f64>>,
    /// Per chain: its coupling blocks without their structural zeros.
    couplings: Vec<Coupling>,
    /// Per chain: the forward sweep of a solve.
    scratch: Vec<Vec<f64>>,
}

/// The off-diagonal blocks of a chain, stored compactly. In a chain whose
/// first h of b slots are node unknowns and the rest element unknowns
/// (as in the Timoshenko chains), an element's rates depend only on its own
/// two nodes and a node's on its two elements, so only the first h rows of
/// `lower` and the first h columns of `upper` can be non-zero: `lower` is
/// kept as h×b blocks and `upper` as b×h. Other chains have h = b (dense).
/// Skipping the zeros makes products and sweeps a third cheaper in memory
/// traffic and arithmetic, with bit-identical results.
#[derive(Debug, Clone, PartialEq)]
struct Coupling {
    h: usize,
    lower: Vec<f64>,
    upper: Vec<f64>,
    /// Leading blocks whose slots are `first[j] + k·step` (all of them but the
    /// last, with its absent slots, in the Timoshenko chains): their
    /// components are addressed without reading `index`, which would cost as
    /// much memory traffic as the components themselves.
    stride: Stride,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Stride {
    step: usize,
    first: [usize; 4],
    blocks: usize,
}

impl Stride {
    fn of(ch: &Chain) -> Stride {
        let (b, n) = (ch.b, ch.n_blocks());
        let mut first = [0; 4];
        first[..b].copy_from_slice(&ch.index[..b]);
        let step = if n > 1 { ch.index[b].wrapping_sub(ch.index[0]) } else { 0 };
        let regular = |k: usize| (0..b).all(|j| ch.index[k * b + j] == first[j].wrapping_add(k.wrapping_mul(step)));
        let blocks = if first[..b].contains(&ABSENT) { 0 } else { (0..n).take_while(|&k| regular(k)).count() };
        Stride { step, first, blocks }
    }
}

impl Coupling {
    fn of(ch: &Chain) -> Coupling {
        let (b, n) = (ch.b, ch.n_blocks());
        let h = b / 2;
        let sparse = b % 2 == 0
            && (0..n).all(|k| {
                (0..b).all(|r| {
                    (0..b).all(|c| {
                        (r < h || ch.lower[(k * b + r) * b + c] == 0.0)
                            && (c < h || ch.upper[(k * b + r) * b + c] == 0.0)
                    })
                })
            });
        let h = if sparse { h } else { b };
        let mut lower = Vec::with_capacity(n * h * b);
        let mut upper = Vec::with_capacity(n * b * h);
        for k in 0..n {
            for r in 0..h {
                lower.extend_from_slice(&ch.lower[(k * b + r) * b..(k * b + r + 1) * b]);
            }
            for r in 0..b {
                upper.extend_from_slice(&ch.upper[(k * b + r) * b..(k * b + r) * b + h]);
            }
        }
        Coupling { h, lower, upper, stride: Stride::of(ch) }
    }
}

/// Calls `$f::<B, H>($args)` for the chain's block size B and node-slot count H.
macro_rules! by_shape {
    ($b:expr, $h:expr, $f:ident ( $($arg:expr),* )) => {
        match ($b, $h) {
            (1, _) => $f::<1, 1>($($arg),*),
            (2, 1) => $f::<2, 1>($($arg),*),
            (2, _) => $f::<2, 2>($($arg),*),
            (3, _) => $f::<3, 3>($($arg),*),
            (4, 2) => $f::<4, 2>($($arg),*),
            _ => $f::<4, 4>($($arg),*),
        }
    };
}

/// LU factors of I − c·L, chain by chain (see [`ChainOperator::factor_into`]).
#[derive(Debug, Clone)]
pub struct Factorization {
    /// The c of I − c·L (s, for L in 1/s).
    pub c: f64,
    chains: Vec<ChainFactor>,
}

#[derive(Debug, Clone)]
struct ChainFactor {
    /// Inverses of the Schur-complement diagonal blocks D'_k (row-major).
    dinv: Vec<f64>,
    /// D'_k⁻¹ · (−c·upper_k), b×h blocks (see [`Coupling`]).
    upper_solved: Vec<f64>,
    /// The last block's D' before its tail term and LU.
    tail_schur: Vec<f64>,
}

/// Factorisations of I − c·L for a few values of c (the step-size rungs a
/// stepper uses), the least recently used one remade for a new c.
#[derive(Debug, Clone)]
pub struct FactorCache {
    slots: Vec<Factorization>,
    last_use: Vec<u64>,
    uses: u64,
}

impl FactorCache {
    /// `n` empty slots for factorisations of `op`.
    pub fn new(op: &ChainOperator, n: usize) -> FactorCache {
        FactorCache { slots: (0..n).map(|_| op.new_factorization()).collect(), last_use: vec![0; n], uses: 0 }
    }

    /// The slot holding I − c·L of `op` (c in s), factorised now if none
    /// does (counted in `made`). Err on a singular block (the slot is then
    /// unusable until remade).
    pub fn get(&mut self, op: &ChainOperator, c: f64, made: &mut u64) -> Result<usize, SingularBlock> {
        self.uses += 1;
        if let Some(s) = self.slots.iter().position(|f| f.c == c) {
            self.last_use[s] = self.uses;
            return Ok(s);
        }
        let s = (0..self.slots.len()).min_by_key(|&s| self.last_use[s]).unwrap();
        *made += 1;
        self.last_use[s] = self.uses;
        op.factor_into(c, &mut self.slots[s])?;
        Ok(s)
    }

    pub fn slot(&self, s: usize) -> &Factorization {
        &self.slots[s]
    }

    pub fn slot_mut(&mut self, s: usize) -> &mut Factorization {
        &mut self.slots[s]
    }
}

/// Why a factorisation failed: a singular diagonal block.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingularBlock {
    pub chain: usize,
    pub block: usize,
}

impl ChainOperator {
    /// Checks the chains (disjoint, in-range indices; zero rows and columns at
    /// absent slots) and builds the operator for a state of length `dim`.
    pub fn new(dim: usize, chains: Vec<Chain>) -> ChainOperator {
        let mut seen = vec![false; dim];
        for ch in &chains {
            let b = ch.b;
            for (s, &i) in ch.index.iter().enumerate() {
                if i == ABSENT {
                    let (k, r) = (s / b, s % b);
                    for part in [&ch.lower, &ch.diag, &ch.upper] {
                        assert!((0..b).all(|c| part[(k * b + r) * b + c] == 0.0), "row of an absent slot");
                    }
                    for (kk, part) in [(k + 1, &ch.lower), (k, &ch.diag), (k.wrapping_sub(1), &ch.upper)] {
                        if kk < ch.n_blocks() {
                            assert!((0..b).all(|rr| part[(kk * b + rr) * b + r] == 0.0), "column of an absent slot");
                        }
                    }
                    continue;
                }
                assert!(i < dim && !seen[i], "chain indices must be distinct and inside the state");
                seen[i] = true;
            }
        }
        assert!(chains.iter().all(|c| (1..=4).contains(&c.b)), "blocks of 1 to 4 components");
        let scratch: Vec<Vec<f64>> = chains.iter().map(|c| vec![0.0; c.index.len()]).collect();
        let tails = chains.iter().map(|c| vec![0.0; c.b]).collect();
        let couplings = chains.iter().map(Coupling::of).collect();
        ChainOperator { dim, chains, tails, couplings, scratch, span: 0..dim }
    }

    /// The operator of a window of blocks (stations) `blocks` of every chain,
    /// acting on the state indices `span` (which must hold the window's chain
    /// slots): L_WW, the couplings to the blocks either side dropped (for
    /// multirate stepping they are explicit, from the neighbours' given
    /// values). Tails start at zero; a window that ends at a chain's last
    /// block takes that chain's tail through [`Self::set_tail`].
    pub fn window(&self, blocks: std::ops::Range<usize>, span: std::ops::Range<usize>) -> ChainOperator {
        let chains: Vec<Chain> = self
            .chains
            .iter()
            .map(|ch| {
                let b = ch.b;
                let (lo, hi) = (blocks.start.min(ch.n_blocks()), blocks.end.min(ch.n_blocks()));
                let part = |v: &[f64]| v[lo * b * b..hi * b * b].to_vec();
                let mut w = Chain {
                    b,
                    index: ch.index[lo * b..hi * b].to_vec(),
                    lower: part(&ch.lower),
                    diag: part(&ch.diag),
                    upper: part(&ch.upper),
                };
                // The couplings out of the window.
                let n = w.lower.len();
                w.lower[..(b * b).min(n)].fill(0.0);
                w.upper[n.saturating_sub(b * b)..].fill(0.0);
                w
            })
            .collect();
        for ch in &chains {
            assert!(ch.index.iter().all(|&i| i == ABSENT || span.contains(&i)), "window slots outside its span");
        }
        let mut op = ChainOperator::new(self.dim, chains);
        op.span = span;
        op
    }

    /// out += scale · (the couplings of window `blocks` to the blocks either
    /// side of it)·y: row block `blocks.start` gets lower·y[start − 1] and
    /// row block `blocks.end − 1` upper·y\[end\] (where those blocks exist).
    /// With [`Self::window`]'s L_WW it makes this operator's rows of the
    /// window: for multirate stepping, the neighbours' given values taken
    /// into a window's implicit stages as a forcing.
    pub fn add_window_couplings(&self, blocks: std::ops::Range<usize>, y: &[f64], scale: f64, out: &mut [f64]) {
        for ch in &self.chains {
            let (b, n) = (ch.b, ch.n_blocks());
            let mut add = |row: usize, col: usize, part: &[f64]| {
                for r in 0..b {
                    let i = ch.index[row * b + r];
                    if i == ABSENT {
                        continue;
                    }
                    let mut acc = 0.0;
                    for c in 0..b {
                        let j = ch.index[col * b + c];
                        if j != ABSENT {
                            acc += part[(row * b + r) * b + c] * y[j];
                        }
                    }
                    out[i] += scale * acc;
                }
            };
            if blocks.start > 0 && blocks.start < n {
                add(blocks.start, blocks.start - 1, &ch.lower);
            }
            if blocks.end < n && blocks.end > 0 {
                add(blocks.end - 1, blocks.end, &ch.upper);
            }
        }
    }

    /// Sets the tail diagonal: zero everywhere except the given (state index,
    /// value) pairs, each of which must lie in the last block of a chain
    /// (returns false, and sets nothing, for one that does not).
    pub fn set_tail(&mut self, entries: &[(usize, f64)]) -> bool {
        for t in self.tails.iter_mut() {
            t.fill(0.0);
        }
        for &(i, value) in entries {
            let found = self.chains.iter().enumerate().find_map(|(c, ch)| {
                let last = ch.index.len() - ch.b;
                ch.index[last..].iter().position(|&k| k == i).map(|r| (c, r))
            });
            match found {
                Some((c, r)) => self.tails[c][r] = value,
                None => {
                    for t in self.tails.iter_mut() {
                        t.fill(0.0);
                    }
                    return false;
                }
            }
        }
        true
    }

    /// Redoes the last blocks of `f` for the current tail (O(Σ b³)).
    pub fn refresh_tail(&self, f: &mut Factorization) -> Result<(), SingularBlock> {
        let c = f.c;
        for (k, ((cf, ch), tail)) in f.chains.iter_mut().zip(&self.chains).zip(&self.tails).enumerate() {
            let (b, n) = (ch.b, ch.n_blocks());
            let bb = b * b;
            let mut d = [0.0; 16];
            d[..bb].copy_from_slice(&cf.tail_schur);
            for r in 0..b {
                d[r * b + r] -= c * tail[r];
            }
            invert_block(&mut d[..bb], &mut cf.dinv[(n - 1) * bb..n * bb], b)
                .map_err(|_| SingularBlock { chain: k, block: n - 1 })?;
        }
        Ok(())
    }

    /// out = L·y over the operator's span (components of it outside every
    /// chain get 0; the rest of `out` is left alone).
    ///
    /// Like the solves, one pass along the stations that advances every
    /// chain at each block: the chains' components interleave within a
    /// station, so this reads and writes each cache line of the state once.
    pub fn apply(&mut self, y: &[f64], out: &mut [f64]) {
        assert!(y.len() == self.dim && out.len() == self.dim, "vectors of the operator's dimension");
        out[self.span.clone()].fill(0.0);
        for k in 0..self.max_blocks() {
            for ((ch, cp), tail) in self.chains.iter().zip(&self.couplings).zip(&self.tails) {
                if k < ch.n_blocks() {
                    by_shape!(ch.b, cp.h, apply_block(ch, cp, tail, k, y, out));
                }
            }
        }
    }

    fn max_blocks(&self) -> usize {
        self.chains.iter().map(Chain::n_blocks).max().unwrap_or(0)
    }

    /// Buffers for a factorisation of this operator (filled by [`Self::factor_into`]).
    pub fn new_factorization(&self) -> Factorization {
        let chains = self
            .chains
            .iter()
            .zip(&self.couplings)
            .map(|(ch, cp)| {
                let (b, n) = (ch.b, ch.n_blocks());
                ChainFactor {
                    dinv: vec![0.0; n * b * b],
                    upper_solved: vec![0.0; n * b * cp.h],
                    tail_schur: vec![0.0; b * b],
                }
            })
            .collect();
        Factorization { c: f64::NAN, chains }
    }

    /// Factorises I − c·L, c > 0 (s), into `f` (no allocation). O(Σ n_blocks · b³),
    /// chains in parallel. On a singular block `f` is left unusable (c = NaN).
    pub fn factor_into(&self, c: f64, f: &mut Factorization) -> Result<(), SingularBlock> {
        f.c = f64::NAN;
        // The failure reported is the one in the lowest chain, whatever the thread count.
        let failed = f
            .chains
            .par_iter_mut()
            .zip(self.chains.par_iter())
            .enumerate()
            .filter_map(|(k, (cf, ch))| {
                let (cp, tail) = (&self.couplings[k], &self.tails[k]);
                by_shape!(ch.b, cp.h, factor_chain(ch, cp, tail, c, cf))
                    .err()
                    .map(|block| SingularBlock { chain: k, block })
            })
            .min_by_key(|s| s.chain);
        match failed {
            Some(s) => Err(s),
            None => {
                f.c = c;
                Ok(())
            }
        }
    }

    /// Solves (I − c·L) x = r with a factorisation of this operator. `x` and
    /// `r` may not alias; components outside the chains get x = r.
    pub fn solve(&mut self, f: &Factorization, r: &[f64], x: &mut [f64]) {
        x.copy_from_slice(r);
        self.solve_in_place(f, x);
    }

    /// Solves (I − c·L) x = r in place (x holds r on entry): a forward and a
    /// backward sweep along the stations, every chain advanced one block per
    /// station (see [`Self::apply`] for why).
    pub fn solve_in_place(&mut self, f: &Factorization, x: &mut [f64]) {
        assert!(f.c.is_finite(), "solve with a failed factorisation");
        assert_eq!(x.len(), self.dim, "vector of the operator's dimension");
        let n_max = self.max_blocks();
        // Segments of SEGMENT stations, every chain swept over a segment in
        // turn: the inner loops are monomorphic (no per-block dispatch) and a
        // segment's stations stay in cache for all chains. The chains are
        // independent, so the order does not change any result.
        for k0 in (0..n_max).step_by(SEGMENT) {
            for ((ch, cp), (cf, z)) in
                self.chains.iter().zip(&self.couplings).zip(f.chains.iter().zip(&mut self.scratch))
            {
                let k1 = (k0 + SEGMENT).min(ch.n_blocks());
                if k0 < k1 {
                    by_shape!(ch.b, cp.h, forward_segment(ch, cp, cf, f.c, k0..k1, x, z));
                }
            }
        }
        for k0 in (0..n_max).step_by(SEGMENT).rev() {
            for ((ch, cp), (cf, z)) in
                self.chains.iter().zip(&self.couplings).zip(f.chains.iter().zip(&mut self.scratch))
            {
                let k1 = (k0 + SEGMENT).min(ch.n_blocks());
                if k0 < k1 {
                    by_shape!(ch.b, cp.h, backward_segment(ch, cp, cf, k0..k1, z, x));
                }
            }
        }
    }
}

/// Block k of a chain's components of y (0 at absent slots).
#[inline(always)]
fn block_of<const B: usize>(ch: &Chain, cp: &Coupling, k: usize, y: &[f64]) -> [f64; B] {
    let mut v = [0.0; B];
    let st = &cp.stride;
    if k < st.blocks {
        for j in 0..B {
            v[j] = y[st.first[j] + k * st.step];
        }
        return v;
    }
    for (j, &i) in ch.index[k * B..(k + 1) * B].iter().enumerate() {
        if i != ABSENT {
            v[j] = y[i];
        }
    }
    v
}

/// Writes block k of a chain's components into x (nothing at absent slots).
#[inline(always)]
fn set_block<const B: usize>(ch: &Chain, cp: &Coupling, k: usize, v: &[f64; B], x: &mut [f64]) {
    let st = &cp.stride;
    if k < st.blocks {
        for j in 0..B {
            x[st.first[j] + k * st.step] = v[j];
        }
        return;
    }
    for (j, &i) in ch.index[k * B..(k + 1) * B].iter().enumerate() {
        if i != ABSENT {
            x[i] = v[j];
        }
    }
}

/// acc[..R] += scale · m·x for a row-major R×C block m.
#[inline(always)]
fn mul_add<const R: usize, const C: usize>(acc: &mut [f64], m: &[f64], x: &[f64], scale: f64) {
    let (m, x, acc) = (&m[..R * C], &x[..C], &mut acc[..R]);
    for r in 0..R {
        let mut s = 0.0;
        for c in 0..C {
            s += m[r * C + c] * x[c];
        }
        acc[r] += scale * s;
    }
}

/// Row block k of L·y for one chain, written into out.
#[inline(always)]
fn apply_block<const B: usize, const H: usize>(
    ch: &Chain,
    cp: &Coupling,
    tail: &[f64],
    k: usize,
    y: &[f64],
    out: &mut [f64],
) {
    let n = ch.n_blocks();
    let yk = block_of::<B>(ch, cp, k, y);
    let mut acc = [0.0; B];
    mul_add::<B, B>(&mut acc, &ch.diag[k * B * B..], &yk, 1.0);
    if k > 0 {
        mul_add::<H, B>(&mut acc, &cp.lower[k * H * B..], &block_of::<B>(ch, cp, k - 1, y), 1.0);
    }
    if k + 1 < n {
        mul_add::<B, H>(&mut acc, &cp.upper[k * B * H..], &block_of::<B>(ch, cp, k + 1, y), 1.0);
    } else {
        for r in 0..B {
            acc[r] += tail[r] * yk[r];
        }
    }
    set_block::<B>(ch, cp, k, &acc, out);
}

/// LU with partial pivoting of a b×b row-major block, in place. Err if singular.
fn lu_block(a: &mut [f64], perm: &mut [u8], b: usize) -> Result<(), ()> {
    for (r, p) in perm.iter_mut().enumerate().take(b) {
        *p = r as u8;
    }
    for k in 0..b {
        let mut piv = k;
        for r in k + 1..b {
            if a[r * b + k].abs() > a[piv * b + k].abs() {
                piv = r;
            }
        }
        if a[piv * b + k] == 0.0 || !a[piv * b + k].is_finite() {
            return Err(());
        }
        if piv != k {
            for c in 0..b {
                a.swap(k * b + c, piv * b + c);
            }
            perm.swap(k, piv);
        }
        let inv = 1.0 / a[k * b + k];
        for r in k + 1..b {
            let m = a[r * b + k] * inv;
            a[r * b + k] = m;
            for c in k + 1..b {
                a[r * b + c] -= m * a[k * b + c];
            }
        }
    }
    Ok(())
}

/// Solves (LU) x = P v for one block, in place on v (length b).
fn lu_solve_block(lu: &[f64], perm: &[u8], b: usize, v: &mut [f64]) {
    let mut t = [0.0; 8];
    for r in 0..b {
        t[r] = v[perm[r] as usize];
    }
    for r in 0..b {
        let mut acc = t[r];
        for c in 0..r {
            acc -= lu[r * b + c] * t[c];
        }
        t[r] = acc;
    }
    for r in (0..b).rev() {
        let mut acc = t[r];
        for c in r + 1..b {
            acc -= lu[r * b + c] * t[c];
        }
        t[r] = acc / lu[r * b + r];
    }
    v[..b].copy_from_slice(&t[..b]);
}

/// inv = a⁻¹ for a b×b row-major block (a is overwritten by its LU). Err if singular.
fn invert_block(a: &mut [f64], inv: &mut [f64], b: usize) -> Result<(), ()> {
    let mut perm = [0u8; 4];
    lu_block(a, &mut perm[..b], b)?;
    for col in 0..b {
        let mut e = [0.0; 4];
        e[col] = 1.0;
        lu_solve_block(a, &perm[..b], b, &mut e[..b]);
        for r in 0..b {
            inv[r * b + col] = e[r];
        }
    }
    Ok(())
}

/// Block Thomas factorisation of I − c·L for one chain into `f`. Err(block) if singular.
fn factor_chain<const B: usize, const H: usize>(
    ch: &Chain,
    cp: &Coupling,
    tail: &[f64],
    c: f64,
    f: &mut ChainFactor,
) -> Result<(), usize> {
    let n = ch.n_blocks();
    let bb = B * B;
    let ChainFactor { dinv, upper_solved, tail_schur, .. } = f;
    for k in 0..n {
        // D'_k = I − c·diag_k − (−c·lower_k) · U'_{k−1}; lower_k·U'_{k−1} lives in the leading H×H.
        let mut d = [0.0; 16];
        for r in 0..B {
            for col in 0..B {
                d[r * B + col] = if r == col { 1.0 } else { 0.0 } - c * ch.diag[k * bb + r * B + col];
            }
        }
        if k > 0 {
            let (low, u) = (&cp.lower[k * H * B..(k + 1) * H * B], &upper_solved[(k - 1) * B * H..k * B * H]);
            for r in 0..H {
                for col in 0..H {
                    let mut acc = 0.0;
                    for m in 0..B {
                        acc += low[r * B + m] * u[m * H + col];
                    }
                    d[r * B + col] += c * acc;
                }
            }
        }
        if k + 1 == n {
            tail_schur.copy_from_slice(&d[..bb]);
            for r in 0..B {
                d[r * B + r] -= c * tail[r];
            }
        }
        let inv = &mut dinv[k * bb..(k + 1) * bb];
        invert_block(&mut d[..bb], inv, B).map_err(|_| k)?;
        if k + 1 < n {
            // U'_k = D'_k⁻¹ (−c·upper_k), B×H.
            let up = &cp.upper[k * B * H..(k + 1) * B * H];
            for r in 0..B {
                for col in 0..H {
                    let mut acc = 0.0;
                    for m in 0..B {
                        acc += inv[r * B + m] * up[m * H + col];
                    }
                    upper_solved[k * B * H + r * H + col] = -c * acc;
                }
            }
        }
    }
    Ok(())
}

/// Forward sweep, block k: z_k = D'_k⁻¹ (r_k + c·lower_k z_{k−1}), r_k read from x.
#[inline(always)]
fn forward_block<const B: usize, const H: usize>(
    ch: &Chain,
    cp: &Coupling,
    f: &ChainFactor,
    c: f64,
    k: usize,
    x: &[f64],
    z: &mut [f64],
) {
    let mut r = block_of::<B>(ch, cp, k, x);
    if k > 0 {
        mul_add::<H, B>(&mut r, &cp.lower[k * H * B..], &z[(k - 1) * B..], c);
    }
    let mut zk = [0.0; B];
    mul_add::<B, B>(&mut zk, &f.dinv[k * B * B..], &r, 1.0);
    z[k * B..(k + 1) * B].copy_from_slice(&zk);
}

/// Stations per segment of a solve's sweeps (see [`ChainOperator::solve_in_place`]).
const SEGMENT: usize = 32;

/// Forward sweep over blocks `ks` in increasing order.
fn forward_segment<const B: usize, const H: usize>(
    ch: &Chain,
    cp: &Coupling,
    f: &ChainFactor,
    c: f64,
    ks: std::ops::Range<usize>,
    x: &[f64],
    z: &mut [f64],
) {
    for k in ks {
        forward_block::<B, H>(ch, cp, f, c, k, x, z);
    }
}

/// Backward sweep over blocks `ks` in decreasing order.
fn backward_segment<const B: usize, const H: usize>(
    ch: &Chain,
    cp: &Coupling,
    f: &ChainFactor,
    ks: std::ops::Range<usize>,
    z: &mut [f64],
    x: &mut [f64],
) {
    for k in ks.rev() {
        backward_block::<B, H>(ch, cp, f, k, z, x);
    }
}

/// Backward sweep, block k: x_k = z_k − U'_k x_{k+1}; z then holds x_k for
/// block k − 1, and x_k is written into x.
#[inline(always)]
fn backward_block<const B: usize, const H: usize>(
    ch: &Chain,
    cp: &Coupling,
    f: &ChainFactor,
    k: usize,
    z: &mut [f64],
    x: &mut [f64],
) {
    let mut xk = [0.0; B];
    xk.copy_from_slice(&z[k * B..(k + 1) * B]);
    if k + 1 < ch.n_blocks() {
        mul_add::<B, H>(&mut xk, &f.upper_solved[k * B * H..], &z[(k + 1) * B..], -1.0);
    }
    z[k * B..(k + 1) * B].copy_from_slice(&xk);
    set_block::<B>(ch, cp, k, &xk, x);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chain of random blocks (uniform in ±0.5) over `index`, with a
    /// dominant damped diagonal (−3 added) so that I − cL is well conditioned;
    /// if `structural_zeros`, only the first b/2 rows of `lower` and columns
    /// of `upper` are filled, as in the Timoshenko chains.
    fn random_chain(b: usize, n: usize, index: Vec<usize>, structural_zeros: bool) -> Chain {
        let mut ch = Chain::zeros(b, index);
        let mut seed = 1u64 + b as u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let h = if structural_zeros { b / 2 } else { b };
        for k in 0..n {
            for r in 0..b {
                for c in 0..b {
                    *ch.entry(1, k, r, c) = rnd() - if r == c { 3.0 } else { 0.0 };
                    if k > 0 && r < h {
                        *ch.entry(0, k, r, c) = rnd();
                    }
                    if k + 1 < n && c < h {
                        *ch.entry(2, k, r, c) = rnd();
                    }
                }
            }
        }
        ch
    }

    /// Solves (I − cL) x = x_true − c·L·x_true (`lx` = L·x_true) with a fresh
    /// factorisation and asserts x = x_true to 1e-12 (round-off of a
    /// well-conditioned system); returns x, r and the factorisation.
    fn assert_solve_inverts(
        op: &mut ChainOperator,
        c: f64,
        x_true: &[f64],
        lx: &[f64],
    ) -> (Vec<f64>, Vec<f64>, Factorization) {
        let r: Vec<f64> = x_true.iter().zip(lx).map(|(x, l)| x - c * l).collect();
        let mut f = op.new_factorization();
        op.factor_into(c, &mut f).unwrap();
        let mut x = vec![0.0; x_true.len()];
        op.solve(&f, &r, &mut x);
        for i in 0..x.len() {
            assert!((x[i] - x_true[i]).abs() < 1e-12, "component {i}: {} vs {}", x[i], x_true[i]);
        }
        (x, r, f)
    }

    /// A random-ish chain with a dominant damped diagonal: the block solve must
    /// invert I − cL to round-off (residual ≤ 1e-12 relative), and components
    /// outside the chain pass through unchanged.
    #[test]
    fn factor_and_solve_invert_the_operator() {
        let (b, n) = (3, 7);
        let dim = b * n + 2;
        let ch = random_chain(b, n, (0..b * n).map(|s| s + 1).collect(), false);
        let mut op = ChainOperator::new(dim, vec![ch]);
        let x_true: Vec<f64> = (0..dim).map(|i| (i as f64 * 0.7).sin()).collect();
        let c = 0.8;
        let mut lx = vec![0.0; dim];
        op.apply(&x_true, &mut lx);
        let (mut x, r, mut f) = assert_solve_inverts(&mut op, c, &x_true, &lx);
        assert_eq!(x[0], r[0]);
        assert_eq!(x[dim - 1], r[dim - 1]);

        // A tail term on the last block: apply and solve still agree after
        // only the last block is refactorised.
        assert!(op.set_tail(&[(b * n, -5.0)]));
        assert!(!op.set_tail(&[(1, -5.0)]), "index 1 is not in the last block");
        assert!(op.set_tail(&[(b * n, -5.0)]));
        op.apply(&x_true, &mut lx);
        let r: Vec<f64> = x_true.iter().zip(&lx).map(|(x, l)| x - c * l).collect();
        op.refresh_tail(&mut f).unwrap();
        op.solve(&f, &r, &mut x);
        for i in 0..dim {
            assert!((x[i] - x_true[i]).abs() < 1e-12, "with tail, component {i}: {} vs {}", x[i], x_true[i]);
        }
    }

    /// A chain with the Timoshenko chains' structural zeros (rows of element
    /// slots zero in `lower`, columns of element slots zero in `upper`) takes
    /// the compact path; its product must equal the dense block product
    /// (written out here) and its solve invert I − cL to round-off.
    #[test]
    fn compact_couplings_match_the_dense_operator() {
        let (b, n) = (4, 9);
        let dim = b * n;
        let ch = random_chain(b, n, (0..dim).collect(), true);
        let dense = ch.clone();
        let mut op = ChainOperator::new(dim, vec![ch]);
        assert_eq!(op.couplings[0].h, 2, "structural zeros detected");
        let x_true: Vec<f64> = (0..dim).map(|i| (i as f64 * 0.37).cos()).collect();
        let mut lx = vec![0.0; dim];
        op.apply(&x_true, &mut lx);
        for k in 0..n {
            for r in 0..b {
                let mut want = 0.0;
                for c in 0..b {
                    want += dense.diag[(k * b + r) * b + c] * x_true[k * b + c];
                    if k > 0 {
                        want += dense.lower[(k * b + r) * b + c] * x_true[(k - 1) * b + c];
                    }
                    if k + 1 < n {
                        want += dense.upper[(k * b + r) * b + c] * x_true[(k + 1) * b + c];
                    }
                }
                assert!((lx[k * b + r] - want).abs() < 1e-13, "row {k},{r}: {} vs {want}", lx[k * b + r]);
            }
        }
        assert_solve_inverts(&mut op, 0.6, &x_true, &lx);
    }

    /// A window of blocks [2, 6) of a 9-block chain: its operator L_WW plus
    /// the couplings to blocks 1 and 6 (`add_window_couplings`) gives the
    /// whole operator's rows of the window (to round-off, 1e-13: the same
    /// products summed in another order), leaves every other component of
    /// `out` alone, and its solve inverts I − c·L_WW (1e-12).
    #[test]
    fn window_operator_and_couplings_make_the_window_rows() {
        let (b, n) = (4, 9);
        let dim = b * n;
        let ch = random_chain(b, n, (0..dim).collect(), true);
        let mut full = ChainOperator::new(dim, vec![ch]);
        let blocks = 2..6;
        let span = 2 * b..6 * b;
        let mut win = full.window(blocks.clone(), span.clone());
        let y: Vec<f64> = (0..dim).map(|i| (i as f64 * 0.61).sin()).collect();
        let mut want = vec![0.0; dim];
        full.apply(&y, &mut want);
        let mut got = vec![f64::NAN; dim];
        win.apply(&y, &mut got);
        full.add_window_couplings(blocks, &y, 1.0, &mut got);
        for i in 0..dim {
            if span.contains(&i) {
                assert!((got[i] - want[i]).abs() < 1e-13, "row {i}: {} vs {}", got[i], want[i]);
            } else {
                assert!(got[i].is_nan(), "component {i} outside the window written");
            }
        }
        // The solve of the window alone: x_true on the window, zero outside.
        let x_true: Vec<f64> =
            (0..dim).map(|i| if span.contains(&i) { (i as f64 * 0.37).cos() } else { 0.0 }).collect();
        let mut lx = vec![0.0; dim];
        win.apply(&x_true, &mut lx);
        assert_solve_inverts(&mut win, 0.6, &x_true, &lx);
    }
}
