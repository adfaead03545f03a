// The second-order structure of the TRMS linearisation, tested in one place
// for the Lyapunov solver (care_impl.h) and the steady-state matrix
// (steady_state.cc): the first two rows of A are exactly e_2', e_3' (the
// positions' derivatives are the rates; a closed loop A - B K keeps them,
// since B has no input there).
#pragma once

namespace trms {

template <class Matrix>
bool HasPositionRows(const Matrix& A) {
  if (A.rows() < 4) return false;
  for (int j = 0; j < A.cols(); ++j) {
    if (A(0, j) != (j == 2 ? 1.0 : 0.0) || A(1, j) != (j == 3 ? 1.0 : 0.0)) return false;
  }
  return true;
}

}  // namespace trms
