// The few LAPACK routines trms calls, declared through the Fortran interface
// (Debian's liblapack3; no LAPACKE). Conventions of gfortran: every argument
// by pointer, column-major arrays, LOGICAL is a 4-byte int, and each
// CHARACTER argument adds a hidden length argument (size_t) at the end.
// Private to trms_control.
#pragma once

#include <cstddef>

extern "C" {

// Selection callback of DGGES: the generalized eigenvalue (ar + i ai) / beta.
using LapackSelect3 = int (*)(const double* alphar, const double* alphai, const double* beta);
// Selection callback of DGEES: the eigenvalue wr + i wi.
using LapackSelect2 = int (*)(const double* wr, const double* wi);

// Balancing of a general matrix (JOB = 'S': scaling only, A := D^-1 A D).
void dgebal_(const char* job, const int* n, double* a, const int* lda, int* ilo, int* ihi,
             double* scale, int* info, std::size_t job_len);

// QR factorisation A = Q R (Householder), and the explicit Q.
void dgeqrf_(const int* m, const int* n, double* a, const int* lda, double* tau, double* work,
             const int* lwork, int* info);
void dorgqr_(const int* m, const int* n, const int* k, double* a, const int* lda,
             const double* tau, double* work, const int* lwork, int* info);

// Generalized real Schur form (QZ) of (A, B) with the selected eigenvalues
// moved to the leading block: A = Q S Z', B = Q T Z'.
void dgges_(const char* jobvsl, const char* jobvsr, const char* sort, LapackSelect3 selctg,
            const int* n, double* a, const int* lda, double* b, const int* ldb, int* sdim,
            double* alphar, double* alphai, double* beta, double* vsl, const int* ldvsl,
            double* vsr, const int* ldvsr, double* work, const int* lwork, int* bwork, int* info,
            std::size_t jobvsl_len, std::size_t jobvsr_len, std::size_t sort_len);

// Real Schur form A = U T U' (T upper quasi-triangular, standard 2x2 blocks).
void dgees_(const char* jobvs, const char* sort, LapackSelect2 select, const int* n, double* a,
            const int* lda, int* sdim, double* wr, double* wi, double* vs, const int* ldvs,
            double* work, const int* lwork, int* bwork, int* info, std::size_t jobvs_len,
            std::size_t sort_len);

// Sylvester equation op(A) X + isgn X op(B) = scale C with A, B quasi-triangular.
void dtrsyl_(const char* trana, const char* tranb, const int* isgn, const int* m, const int* n,
             const double* a, const int* lda, const double* b, const int* ldb, double* c,
             const int* ldc, double* scale, int* info, std::size_t trana_len,
             std::size_t tranb_len);

// Eigenvalues (JOBZ = 'N') of a symmetric matrix, ascending.
void dsyev_(const char* jobz, const char* uplo, const int* n, double* a, const int* lda, double* w,
            double* work, const int* lwork, int* info, std::size_t jobz_len, std::size_t uplo_len);

// Singular values (JOBU = JOBVT = 'N') of a general m x n matrix, descending.
void dgesvd_(const char* jobu, const char* jobvt, const int* m, const int* n, double* a,
             const int* lda, double* s, double* u, const int* ldu, double* vt, const int* ldvt,
             double* work, const int* lwork, int* info, std::size_t jobu_len,
             std::size_t jobvt_len);

}  // extern "C"
