#!/usr/bin/env python3
"""Linear theory of a free standing wave in a viscous liquid (issue 20, item 4).

The normal modes exp(i k x + s t) of a viscous liquid under a clean free surface
(Lamb 1932, Hydrodynamics, art. 349; Prosperetti 1981, Phys. Fluids 24, 1217)
satisfy

    (s + 2 nu k^2)^2 + g k tanh(k h) = 4 nu^2 k^4 sqrt(1 + s / (nu k^2)),

with the branch of the root whose real part is positive. It is solved here by
Newton's method from the small-viscosity estimate s = -2 nu k^2 + i omega_0,
omega_0^2 = g k tanh(k h). The depth enters through omega_0 only (the bottom's
free-slip condition adds a correction of order exp(-2 k h)). For small
nu k^2 / omega_0 the amplitude decays at 2 nu k^2 minus a boundary-layer term
sqrt(2) k^3 nu^(3/2) / sqrt(omega_0); at Re = 200 that term is 12 % of the rate.

Usage: linear_theory.py [g k h nu]   (default: the tank of
tests/sloshing_free_viscous_2d: g = 1, k = pi, h = 1, nu = 0.005)
"""
import cmath
import math
import sys


def normal_mode(g, k, h, nu):
    """The growth rate s (complex) of the least damped oscillating mode."""
    gk = g * k * math.tanh(k * h)
    if nu == 0:
        return complex(0, math.sqrt(gk))

    def residual(s):
        return ((s + 2 * nu * k * k) ** 2 + gk
                - 4 * nu ** 2 * k ** 4 * cmath.sqrt(1 + s / (nu * k * k)))

    s = complex(-2 * nu * k * k, math.sqrt(gk))
    for _ in range(100):
        step = 1e-8 * (1 + abs(s))
        derivative = (residual(s + step) - residual(s)) / step
        update = residual(s) / derivative
        s -= update
        if abs(update) < 1e-14 * abs(s):
            break
    if abs(residual(s)) > 1e-10 * abs(s) ** 2:
        raise RuntimeError("Newton's method did not converge")
    return s


def main():
    g, k, h, nu = (map(float, sys.argv[1:5]) if len(sys.argv) >= 5
                   else (1.0, math.pi, 1.0, 0.005))
    s = normal_mode(g, k, h, nu)
    omega0 = math.sqrt(g * k * math.tanh(k * h))
    print("g = %g, k = %g, h = %g, nu = %g" % (g, k, h, nu))
    print("exact linear theory: amplitude decay rate %.6g /s, period %.6g s"
          % (-s.real, 2 * math.pi / s.imag))
    print("small-viscosity limit: 2 nu k^2 = %.6g /s, inviscid period %.6g s"
          % (2 * nu * k * k, 2 * math.pi / omega0))
    print("amplitude after one period: %.4f (normal mode), %.4f (2 nu k^2, inviscid T)"
          % (math.exp(s.real * 2 * math.pi / s.imag),
             math.exp(-2 * nu * k * k * 2 * math.pi / omega0)))


if __name__ == "__main__":
    main()
