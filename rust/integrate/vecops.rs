//! Vector kernels of the Runge–Kutta stages, parallel over fixed-size chunks
//! so results are identical whatever the thread count.

use rayon::prelude::*;

/// Elements per parallel task; vectors shorter than this run serially.
pub const CHUNK: usize = 4096;

/// out = y + h Σ_m a_m k_m, in parallel over fixed chunks.
pub fn stage<const M: usize>(out: &mut [f64], y: &[f64], h: f64, a: [f64; M], k: [&[f64]; M]) {
    let n = out.len();
    assert!(y.len() == n && k.iter().all(|k| k.len() == n));
    out.par_chunks_mut(CHUNK).enumerate().for_each(|(c, o)| {
        let base = c * CHUNK;
        let len = o.len();
        let yc = &y[base..base + len];
        let kc: [&[f64]; M] = std::array::from_fn(|m| &k[m][base..base + len]);
        for i in 0..len {
            let mut acc = 0.0;
            for m in 0..M {
                acc += a[m] * kc[m][i];
            }
            o[i] = yc[i] + h * acc;
        }
    });
}

/// Partial result of [`error_norm`] for one chunk: (sum of squares, worst, where).
pub type ErrorPart = (f64, f64, usize);

/// Number of chunks (and `ErrorPart`s) for a vector of length `n`.
pub fn n_chunks(n: usize) -> usize {
    n.div_ceil(CHUNK)
}

/// RMS norm of h Σ e_k k_k scaled by atol_i + rtol max(|y0_i|, |y1_i|)
/// (Hairer's error measure), and the index of the largest scaled entry (a
/// NaN counts as largest). Partial sums per fixed chunk go to `parts`
/// (length [`n_chunks`]) and are summed in order: deterministic, no allocation.
#[allow(clippy::too_many_arguments)]
pub fn error_norm<const M: usize>(
    h: f64,
    e: [f64; M],
    k: [&[f64]; M],
    y0: &[f64],
    y1: &[f64],
    atol: &[f64],
    rtol: f64,
    parts: &mut [ErrorPart],
) -> (f64, usize) {
    parts.par_iter_mut().enumerate().for_each(|(c, part)| {
        let base = c * CHUNK;
        let end = (base + CHUNK).min(y0.len());
        let (mut sum, mut worst, mut at) = (0.0, -1.0, base);
        let kc: [&[f64]; M] = std::array::from_fn(|m| &k[m][base..end]);
        let (y0c, y1c, ac) = (&y0[base..end], &y1[base..end], &atol[base..end]);
        for l in 0..end - base {
            let mut err = 0.0;
            for m in 0..M {
                err += e[m] * kc[m][l];
            }
            let sk = ac[l] + rtol * y0c[l].abs().max(y1c[l].abs());
            let r = h * err / sk;
            let i = base + l;
            let r2 = if r.is_finite() { r * r } else { f64::INFINITY };
            sum += r2;
            if r2 > worst {
                worst = r2;
                at = i;
            }
        }
        *part = (sum, worst, at);
    });
    let mut sum = 0.0;
    let (mut worst, mut at) = (-1.0, 0);
    for &(s, w, a) in parts.iter() {
        sum += s;
        if w > worst {
            worst = w;
            at = a;
        }
    }
    ((sum / y0.len() as f64).sqrt(), at)
}

/// RMS norm of v scaled by atol_i + rtol |y_i| (for the initial step guess).
pub fn scaled_rms(v: &[f64], y: &[f64], atol: &[f64], rtol: f64) -> f64 {
    let s: f64 = v
        .iter()
        .zip(y)
        .zip(atol)
        .map(|((v, y), a)| {
            let r = v / (a + rtol * y.abs());
            r * r
        })
        .sum();
    (s / v.len() as f64).sqrt()
}

/// Index of the first non-finite entry, if any.
/// Largest scaled error |e_i|/(atol_i + rtol·max(|y0_i|, |y1_i|)) over the
/// indices `at`: the components of a steep switch are held to their own
/// tolerance, not diluted in the RMS over the whole state.
pub fn max_scaled_error(at: &[usize], e: &[f64], y0: &[f64], y1: &[f64], atol: &[f64], rtol: f64) -> f64 {
    at.iter().map(|&i| e[i].abs() / (atol[i] + rtol * y0[i].abs().max(y1[i].abs()))).fold(0.0, f64::max)
}

pub fn first_nonfinite(v: &[f64]) -> Option<usize> {
    v.iter().position(|x| !x.is_finite())
}
