#!/usr/bin/env python3
"""The amplitude a(t) of a standing wave released from rest, viscous linear theory.

Prosperetti (1976, Phys. Fluids 19, 195; 1981, Phys. Fluids 24, 1217) solved the
initial-value problem of a small-amplitude wave a(0) = a0, a'(0) = 0 on a viscous
liquid under a clean free surface (one fluid, no surface tension here):

    a(t) / a0 = 4 nu^2 k^4 / (8 nu^2 k^4 + w0^2) erfc(sqrt(nu k^2 t))
              + sum_i z_i / Z_i  w0^2 / (z_i^2 - nu k^2)
                      exp((z_i^2 - nu k^2) t) erfc(z_i sqrt(t)),

z_i the four roots of z^4 + 2 nu k^2 z^2 + 4 (nu k^2)^(3/2) z + nu^2 k^4 + w0^2,
Z_i = prod_(j != i) (z_j - z_i), w0^2 = g k tanh(k h) (the depth enters through
w0 only; the tank's bottom is free-slip, kh = pi here). For long times a(t)
decays with the normal mode of linear_theory.py. This is the reference of
Basilisk's and Gerris's capillary-wave tests (there with surface tension).

Needs mpmath (python3-mpmath) for erfc of complex arguments.
"""
import math

import mpmath


def amplitude(times, g=1.0, k=math.pi, h=1.0, nu=0.005, a0=1.0):
    w0sq = g * k * math.tanh(k * h)
    nk = nu * k * k
    roots = mpmath.polyroots([1, 0, 2 * nk, 4 * nk ** 1.5, nk * nk + w0sq],
                             maxsteps=200, extraprec=60)
    result = []
    for t in times:
        a = 4 * nk * nk / (8 * nk * nk + w0sq) * mpmath.erfc(mpmath.sqrt(nk * t))
        for i, z in enumerate(roots):
            Z = 1
            for j, y in enumerate(roots):
                if j != i:
                    Z *= (y - z)
            a += (z / Z * w0sq / (z * z - nk) * mpmath.exp((z * z - nk) * t)
                  * mpmath.erfc(z * mpmath.sqrt(t)))
        result.append(a0 * float(mpmath.re(a)))
    return result


if __name__ == "__main__":
    ts = [0.0, 0.5, 1.0, 1.7875, 3.5748, 7.15, 14.3]
    for nu in (1e-8, 0.005):
        a = amplitude(ts, nu=nu)
        print("nu = %g: " % nu + ", ".join("a(%g) = %.5f" % (t, x) for t, x in zip(ts, a)))
    w0 = math.sqrt(math.pi * math.tanh(math.pi))
    print("inviscid cos(w0 t): " + ", ".join("%.5f" % math.cos(w0 * t) for t in ts))
