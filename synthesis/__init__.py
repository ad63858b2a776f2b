"""swg synthesis stage: exact strain wave gear kinematics, S-profile designs, planar meshing analysis."""
