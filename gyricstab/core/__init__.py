"""The numerical core: plain arrays in, arrays out, batched (numpy and scipy only).

Nothing here knows about files, reports or charts; every layer above calls into it.

===========================  ==============================================================
:mod:`~.arrays`              SystemArrays (a system's numbers, batched), system_inertia
:mod:`~.exact`               error-free sums and products (double-double arithmetic)
:mod:`~.kinematics`          skew, cross, dot, dcm_123 and its inverse, Euler rates (both
                             ways), Kepler
:mod:`~.tethers`             the tension law (once), tether forces, stiffness and damping,
                             the stretch resolved at any strain
:mod:`~.dynamics`            the equations of motion (Eqs. 24–39), the mass solve (once)
:mod:`~.eq53`                the equilibrium: balance, Newton solve, residual torque,
                             principal-axes check, design of tether lengths; relative
                             equilibria at any attitude (tilted), principal-axis assignment
:mod:`~.eq54`                the linearization: its matrices (about any attitude, in
                             relative coordinates), mass inverse, state matrix (once),
                             coordinate and state names
:mod:`~.variational`         Phi' = J(t) Phi over a period: trigonometric interpolant,
                             batched expm, balancing, the Magnus monodromy
===========================  ==============================================================
"""
