"""Independent references for the tests: UR's published DH tables, multiplied out by hand.

A copy of the numbers in ../shared/reference/ur-dh.md, kept apart from kinematics.ur on
purpose: a test that checked framekin against its own table would prove nothing.
"""

import numpy as np

# UR's article: d1, a2, a3, d4, d5, d6 (copied in shared/reference/ur-dh.md)
PUBLISHED = {
    "ur3": (0.1519, -0.24365, -0.21325, 0.11235, 0.08535, 0.0819),
    "ur5": (0.089159, -0.425, -0.39225, 0.10915, 0.09465, 0.0823),
    "ur10": (0.1273, -0.612, -0.5723, 0.163941, 0.1157, 0.0922),
    "ur3e": (0.15185, -0.24355, -0.2132, 0.13105, 0.08535, 0.0921),
    "ur5e": (0.1625, -0.425, -0.3922, 0.1333, 0.0997, 0.0996),
    "ur10e": (0.1807, -0.6127, -0.57155, 0.17415, 0.11985, 0.11655),
    "ur16e": (0.1807, -0.4784, -0.36, 0.17415, 0.11985, 0.11655),
    "ur20": (0.2363, -0.862, -0.7287, 0.201, 0.1593, 0.1543),
    "ur30": (0.2363, -0.637, -0.5037, 0.201, 0.1593, 0.1543),
}
ALPHA = (np.pi / 2, 0, 0, np.pi / 2, -np.pi / 2, 0)


def dh_std(d, a, alpha, theta):
    # Rz(θ)·Tz(d)·Tx(a)·Rx(α) multiplied out by hand.
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]])


def reference_fk(name, q):
    d1, a2, a3, d4, d5, d6 = PUBLISHED[name]
    rows = [(d1, 0), (0, a2), (0, a3), (d4, 0), (d5, 0), (d6, 0)]
    T = np.eye(4)
    for (d, a), al, th in zip(rows, ALPHA, q):
        T = T @ dh_std(d, a, al, th)
    return T
