# Ground reaction at one contact point (Appendix B, Eqs. 29-31), N.
float64 horizontal   # F_gx, forward +
float64 vertical     # F_gy, up +
