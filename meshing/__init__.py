"""swg meshing stage: gmsh geometry and second-order mesh of the flexspline and circular spline rings."""
