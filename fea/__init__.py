"""swg FE stage: linear and total-Lagrangian elasticity on scikit-fem, penalty contact, verification.

- ``fea.core``: the solver core (materials, forms, assembly, facets and contact, Newton, linear solvers).
- ``fea.gear``: the gear model (rings, wave generator, mounting, load path, band submodels, stresses).
- ``fea.verification``: the closed-form verification problems of ``swg verify`` and their meshes.
- ``fea.calculix``: the CalculiX cross-check (input decks, the reduced sector model).
"""
