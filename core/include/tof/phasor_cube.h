#pragma once
// The phasor cube: for every macro-pixel the vector of Fourier coefficients
// X_l, one per harmonic of the frequency plan (paper eq. 12), in plan order.
// Convention: X_l = (m_l(0) - m_l(pi)) + j (m_l(3pi/2) - m_l(pi/2)), which is
// proportional to sum_k a_k exp(-j l w0 t_k).
//
// Storage: an N x (rows * cols) complex matrix, one column per macro-pixel in
// row-major macro-pixel order, so a per-frame linear operator (IRF gains,
// self-compensation) is one matrix product over the whole frame.

#include <Eigen/Core>
#include <complex>

namespace tof {

using Complex = std::complex<double>;
using PhasorMatrix = Eigen::Matrix<Complex, Eigen::Dynamic, Eigen::Dynamic>;
using PhasorVector = Eigen::Matrix<Complex, Eigen::Dynamic, 1>;

struct PhasorCube {
  int rows = 0;       // macro-pixel rows
  int cols = 0;       // macro-pixel columns
  PhasorMatrix data;  // frequencies x (rows * cols)

  int pixel_count() const { return rows * cols; }
  int frequency_count() const { return static_cast<int>(data.rows()); }
  auto pixel(int r, int c) { return data.col(r * cols + c); }
  auto pixel(int r, int c) const { return data.col(r * cols + c); }
};

}  // namespace tof
