"""swg FE stage: linear and total-Lagrangian elasticity on scikit-fem, penalty contact, verification."""
