"""Analytic inverse dynamics of the 6-UPU platform (virtual work). numpy/scipy only."""
