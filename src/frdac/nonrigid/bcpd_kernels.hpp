#pragma once
/// @file bcpd_kernels.hpp
/// The per-iteration dense kernels of BCPD (bcpd.cpp), each with a portable and an AVX2 + FMA path
/// picked at run time (core/simd.hpp). Why: they are most of BCPD's time, and Eigen's own SIMD is
/// fixed at compile time, so a build without `-march` would run them at SSE2 speed.
///
/// Layout: column-major, no padding (Eigen's default). Sizes are element counts.
/// Both paths compute the same formulas; they differ by rounding only (FMA, summation order, the
/// AVX2 exp below), i.e. a relative difference of a few 1e-16 per entry. BCPD on either path
/// converges to the same result within its tolerance (tests/nonrigid, "BothKernelPathsAgree").
#include <cstddef>

namespace frdac::nonrigid::kernels {

/// A = Q^T diag(w) Q: Q is M x K, w has M entries, A is K x K (both triangles written).
void weighted_gram(const double* Q, std::size_t M, std::size_t K, const double* w, double* A);

/// sig[m] = |L^{-1} q_m|^2 for every row q_m of Q (M x K), L the K x K lower-triangular Cholesky
/// factor (column-major, ld = K, non-zero diagonal): the diagonal of Q (L L^T)^{-1} Q^T.
void inverse_quadratic_diagonal(const double* L, const double* Q, std::size_t M, std::size_t K, double* sig);

/// Gaussian field at the point q: out[d] = sum_l exp(-inv_2b2 |q - n_l|^2) w_l[d], with the L
/// nodes n and weights w given as coordinate arrays (nx, ny, nz, wx, wy, wz).
void gaussian_field(const double* nx, const double* ny, const double* nz, const double* wx, const double* wy,
                    const double* wz, std::size_t L, const double q[3], double inv_2b2, double out[3]);

/// exp(x) for n values (the AVX2 path: Cody-Waite reduction and a degree-13 polynomial, within
/// 2 ulp of std::exp for x >= -708; 0 below, +inf above 709; NaN stays NaN).
void exp_inplace(double* x, std::size_t n);

}  // namespace frdac::nonrigid::kernels
