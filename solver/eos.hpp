// Tait equation of state for a weakly compressible liquid:
//   p = p_bg + B [ (rho/rho0)^gamma - 1 ],   B = rho0 c0^2 / gamma,
//   c^2 = dp/drho = c0^2 (rho/rho0)^(gamma-1).
// gamma = 7 (Batchelor/Monaghan's water value) is evaluated by multiplication, not pow():
// pow() was 20 % of the run time in the reference implementation. TaitEval (below) is the same law
// for inner loops: B and 1/rho0 formed once, p and c of a density together, and for gamma = 7
// c = c0 x^3 with x = rho/rho0 instead of the square root of x^6 (equal up to round-off).
#pragma once

#include <cmath>

#include "solver/double2.hpp"

namespace fvpm {

struct Tait {
  double rho0 = 1.0;
  double c0 = 10.0;
  int gamma = 7;
  double p_background = 0.0;

  double B() const { return rho0 * c0 * c0 / gamma; }

  template <class T>
  static T ipow(T x, int n) {
    T r = 1.0;
    for (; n > 0; n >>= 1, x *= x)
      if (n & 1) r *= x;
    return r;
  }
  double pressure(double rho) const { return p_background + B() * (ipow(rho / rho0, gamma) - 1.0); }
  double sound_speed(double rho) const { return c0 * std::sqrt(ipow(rho / rho0, gamma - 1)); }
  // Inverse, used for initialisation: rho = rho0 (1 + (p - p_bg)/B)^(1/gamma).
  double density(double p) const { return rho0 * std::pow(1.0 + (p - p_background) / B(), 1.0 / gamma); }
};

// The Tait law prepared for a loop over many densities (pair fluxes, primitives); state() also for
// two densities at a time (Double2, the same operations per lane).
class TaitEval {
 public:
  explicit TaitEval(const Tait& t)
      : inv_rho0_(1.0 / t.rho0), B_(t.B()), c0_(t.c0), p_bg_(t.p_background), gamma_(t.gamma) {}
  template <class T>
  void state(T rho, T& p, T& c) const {
    const T x = rho * inv_rho0_;
    if (gamma_ == 7) {
      const T x3 = x * x * x;
      p = p_bg_ + B_ * (x3 * x3 * x - 1.0);
      c = c0_ * x3;
    } else {
      p = p_bg_ + B_ * (Tait::ipow(x, gamma_) - 1.0);
      c = c0_ * sqrt_of(Tait::ipow(x, gamma_ - 1));
    }
  }

 private:
  double inv_rho0_, B_, c0_, p_bg_;
  int gamma_;
};

}  // namespace fvpm
